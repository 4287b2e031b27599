"""What a stage returns: named arrays, figures for the summary, and user-facing files."""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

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
        run's output folder. ``bytes`` when made by a stage, ``Path`` once cached.
    """

    arrays: Mapping[str, np.ndarray] = field(default_factory=dict)
    figures: Mapping[str, Any] = field(default_factory=dict)
    files: Mapping[str, bytes | Path] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in self.arrays:
            check_name(name, "array")
        for name in self.files:
            check_name(name, "file")

    def read_file(self, name: str) -> bytes:
        data = self.files[name]
        return data.read_bytes() if isinstance(data, Path) else data
