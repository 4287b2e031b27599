"""What a stage returns: named arrays, figures for the summary, and user-facing files."""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


def _figure(value: Any, name: str) -> Any:
    """A figure as plain JSON: numpy scalars and arrays become numbers and lists."""
    if isinstance(value, np.ndarray | np.generic):
        value = value.tolist()
    if isinstance(value, tuple | list):
        return [_figure(v, name) for v in value]
    if isinstance(value, dict):
        return {str(k): _figure(v, f"{name}.{k}") for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"figure {name!r} is {value}; report None where it is undefined")
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise TypeError(f"figure {name!r} is a {type(value).__name__}, not a JSON value")


_SAFE_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$")


def check_name(name: str, what: str) -> str:
    if not _SAFE_NAME.match(name):
        raise ValueError(f"{what} name {name!r} must be a plain file name ([A-Za-z0-9_.-])")
    return name


@dataclass(frozen=True)
class Artefact:
    """The output of one stage.

    Attributes
    ----------
    arrays : mapping of str to ndarray
        Data passed to later stages; stored as ``.npy`` (loaded memory-mapped, read-only).
    figures : mapping of str to JSON values
        Numbers a study reports; they go into ``summary.json`` when the stage is an
        output of the scene. Must not contain timings, so that a rerun writes the
        same summary.
    files : mapping of str to bytes or Path
        Files for people and other tools (PNG plots, VTU/PVD for ParaView), copied to the
        run's output folder. ``bytes``, or a ``Path`` (large files: write them under
        :func:`pipelines.scratch.scratch_dir`); always ``Path`` once cached.
    """

    arrays: Mapping[str, np.ndarray] = field(default_factory=dict)
    figures: Mapping[str, Any] = field(default_factory=dict)
    files: Mapping[str, bytes | Path] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in self.arrays:
            check_name(name, "array")
        for name in self.files:
            check_name(name, "file")
        object.__setattr__(self, "figures", {k: _figure(v, k) for k, v in self.figures.items()})

    def read_file(self, name: str) -> bytes:
        data = self.files[name]
        return data.read_bytes() if isinstance(data, Path) else data
