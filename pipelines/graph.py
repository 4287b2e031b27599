"""From a scene's requested outputs to the ordered stages that make them, with their keys.

The key of an artefact is the hash of (stage name, STAGE_VERSION, the canonical JSON of its
parameters with defaults filled and NOT_KEYED fields left out, the keys of its inputs).
Keys are known before anything runs, so a plan says what is cached without running.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Any

from .errors import MISSING, SceneError
from .registry import Params, Stage, all_stages
from .scene import Scene

__all__ = ["PlannedStage", "artefact_key", "plan"]


@dataclass(frozen=True)
class PlannedStage:
    """One stage of a plan: what runs, on what, and the key of what it makes."""

    stage: Stage
    params: Params
    inputs: tuple[tuple[str, str], ...]  # (stage name, key) of each input, in order
    key: str

    @property
    def name(self) -> str:
        return self.stage.name

    @property
    def id(self) -> tuple[str, str]:
        return (self.stage.name, self.key)


def canonical_json(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def artefact_key(stage: Stage, params: Params, inputs: tuple[tuple[str, str], ...]) -> str:
    """128-bit hex key of the artefact `stage` makes from `params` and its inputs."""
    payload = {
        "stage": stage.name,
        "version": stage.version,
        "params": stage.keyed_params(params),
        "inputs": [list(i) for i in inputs],  # in order: the order is part of the call
    }
    return hashlib.sha256(canonical_json(payload).encode()).hexdigest()[:32]


def plan(scene: Scene, *, until: str | None = None) -> list[PlannedStage]:
    """The stages `scene` needs, inputs before the stages that use them.

    Parameters
    ----------
    scene : Scene
    until : str, optional
        Stop at this stage: plan only it and what it needs.

    Raises
    ------
    SceneError
        For an unknown `until`, a missing required table, or a cycle between stages.
    """
    stages = all_stages()
    if until is not None:
        full = [p.name for p in plan(scene)]
        if until not in full:
            raise SceneError(
                scene.source, [("--until", until, f"not a stage of this plan ({', '.join(full)})")]
            )
    targets = [until] if until is not None else list(scene.meta.outputs)
    order: list[str] = []
    visiting: list[str] = []

    def visit(name: str) -> None:
        if name in order:
            return
        if name in visiting:
            cycle = " -> ".join([*visiting[visiting.index(name):], name])
            raise SceneError(scene.source, [("", MISSING, f"stages form a cycle: {cycle}")])
        if name not in stages:
            raise SceneError(scene.source, [(visiting[-1], name, "needs an unknown stage")])
        visiting.append(name)
        for dep in stages[name].input_names(scene):
            visit(dep)
        visiting.pop()
        order.append(name)

    for t in targets:
        visit(t)

    keys: dict[str, str] = {}
    planned = []
    for name in order:
        st = stages[name]
        params = scene.params(name)
        input_names = st.input_names(scene)
        inputs = tuple((n, keys[n]) for n in input_names)
        keys[name] = artefact_key(st, params, inputs)
        planned.append(PlannedStage(st, params, inputs, keys[name]))
    return planned


def downstream(planned: list[PlannedStage], names: set[str]) -> set[str]:
    """`names` and every planned stage that depends on one of them."""
    out = set(names)
    for p in planned:  # topological order: inputs come first
        if any(n in out for n, _ in p.inputs):
            out.add(p.name)
    return out
