"""A folder where the running stage may write large files before returning them.

Files a stage returns as ``Path`` are copied into its cache entry as a stream, never
through memory; the scratch folder sits in the cache (same file system) and is removed
after the entry is stored, or counted as a leftover of a killed run by ``cache info``.

Example (inside a stage)::

    out = scratch_dir() / "mesh.vtu"
    mesh.write(out)
    return Artefact(files={"mesh.vtu": out})
"""

from __future__ import annotations

import shutil
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["scratch_dir"]

_current = threading.local()


def scratch_dir() -> Path:
    """The current stage's scratch folder (a fresh temporary folder outside a stage)."""
    folder = getattr(_current, "folder", None)
    if folder is None:
        folder = Path(tempfile.mkdtemp(prefix="foamgeo-scratch-"))
    return folder


@contextmanager
def stage_scratch(parent: Path, key: str) -> Iterator[Path]:
    parent.mkdir(parents=True, exist_ok=True)
    folder = Path(tempfile.mkdtemp(prefix=f".tmp-{key}-scratch", dir=parent))
    _current.folder = folder
    try:
        yield folder
    finally:
        _current.folder = None
        shutil.rmtree(folder, ignore_errors=True)
