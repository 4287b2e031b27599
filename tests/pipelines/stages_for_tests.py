"""Small stages for the pipeline tests: a source, a transform, and a slow one that logs runs.

Imported by the tests (and by the subprocesses they start) to register them.
"""

from __future__ import annotations

import os
import time
from typing import Annotated

import numpy as np

from pipelines.artefact import Artefact
from pipelines.registry import NOT_KEYED, Params, stage
from pipelines.units import Length


class RampParams(Params):
    n: int = 1000
    length: Length = 1.0
    threads: Annotated[int, NOT_KEYED] = 1  # must not change the key


@stage("t_ramp", version=1, params=RampParams)
def t_ramp(params: RampParams) -> Artefact:
    """A linear ramp of n points over `length`."""
    x = np.linspace(0.0, params.length, params.n)
    return Artefact(arrays={"x": x, "n": np.array(params.n)}, figures={"n": params.n},
                    files={"ramp.txt": f"{params.n}\n".encode()})


class ScaleParams(Params):
    factor: float = 2.0


@stage("t_scale", version=1, params=ScaleParams, inputs=("t_ramp",))
def t_scale(params: ScaleParams, ramp: Artefact) -> Artefact:
    """The ramp times a factor, and its sum."""
    y = np.asarray(ramp.arrays["x"]) * params.factor
    return Artefact(arrays={"y": y}, figures={"sum": float(y.sum()), "factor": params.factor})


class SlowParams(Params):
    seconds: float = 0.5
    log: Annotated[str, NOT_KEYED] = ""


@stage("t_slow", version=1, params=SlowParams, inputs=("t_scale",))
def t_slow(params: SlowParams, scaled: Artefact) -> Artefact:
    """Sleeps, then writes the max; appends a line to `log` each time it really runs."""
    if params.log:
        with open(params.log, "a") as f:
            f.write(f"{os.getpid()}\n")
    time.sleep(params.seconds)
    big = np.full(300_000, float(np.max(scaled.arrays["y"])))  # > 1 MiB: memory-mapped on load
    return Artefact(arrays={"big": big}, figures={"max": float(big[0])})


def scene_dict(**tables) -> dict:
    """A scene asking for `outputs` (default t_scale), with the given tables."""
    outputs = tables.pop("outputs", ["t_scale"])
    return {"scene": {"name": "t", "outputs": outputs}, **tables}
