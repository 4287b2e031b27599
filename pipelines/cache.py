"""The artefact cache: content-addressed folders, atomic writes, checksums, locks.

Layout::

    <root>/<stage>/<key>/meta.json          versions, params, inputs, duration, host, checksums
    <root>/<stage>/<key>/arrays/<name>.npy  data for later stages
    <root>/<stage>/<key>/files/<name>       files for people and ParaView
    <root>/<stage>/<key>/figures.json       figures for summary.json
    <root>/<stage>/<key>.lock               held while the entry is checked or built

An entry is built in a temporary sibling folder and moved into place with one rename, so a
run killed midway leaves only a ``.tmp-*`` folder that nothing trusts (``cache clear``
removes them). An entry counts only if its meta.json parses and every file in it has the
size and SHA-256 recorded there; anything else is reported as corrupt and rebuilt. Two
processes (or threads) that want the same entry serialise on its lock file, so the second
finds the first one's result instead of building it again.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import platform
import shutil
import socket
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .artefact import Artefact
from .errors import CorruptArtefact

__all__ = ["Cache", "EntryInfo", "default_cache_dir"]

META = "meta.json"
FIGURES = "figures.json"
FORMAT = 1


def default_cache_dir() -> Path:
    """``$FOAMGEO_CACHE`` if set, else ``.foamcache`` in the working folder."""
    return Path(os.environ.get("FOAMGEO_CACHE", ".foamcache"))


@dataclass(frozen=True)
class EntryInfo:
    stage: str
    key: str
    bytes: int
    created: float


def _sha256(path: Path) -> str:
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


MMAP_MIN_BYTES = 1 << 20


def _load_array(path: Path) -> np.ndarray:
    """Read-only array; memory-mapped when large (numpy maps 0-d arrays as 1-d, so small
    ones are read whole)."""
    if path.stat().st_size >= MMAP_MIN_BYTES:
        return np.load(path, mmap_mode="r", allow_pickle=False)
    array = np.load(path, allow_pickle=False)
    array.flags.writeable = False
    return array


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_json(path: Path, value: Any) -> None:
    with open(path, "w", encoding="utf-8") as f:
        json.dump(value, f, indent=1, sort_keys=True, allow_nan=False)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())


def software_versions() -> dict[str, str]:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for dist in ("foamgeo", "numpy", "scipy", "numba"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            pass
    return out


class Cache:
    """Artefacts on disk under `root` (see the module docstring).

    Example
    -------
    >>> import tempfile
    >>> cache = Cache(tempfile.mkdtemp())
    >>> cache.store("demo", "0" * 32, Artefact(figures={"x": 1}), meta={})
    >>> cache.load("demo", "0" * 32).figures
    {'x': 1}
    """

    def __init__(self, root: str | Path):
        self.root = Path(root)

    def entry(self, stage: str, key: str) -> Path:
        return self.root / stage / key

    @contextlib.contextmanager
    def lock(self, stage: str, key: str) -> Iterator[None]:
        """Hold the lock of one entry (blocks while another process or thread holds it)."""
        folder = self.root / stage
        folder.mkdir(parents=True, exist_ok=True)
        with open(folder / f"{key}.lock", "a+b") as f:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(f.fileno(), fcntl.LOCK_UN)

    # -- reading ------------------------------------------------------------------------

    def meta(self, stage: str, key: str) -> dict[str, Any]:
        path = self.entry(stage, key) / META
        try:
            meta = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise
        except (OSError, ValueError) as exc:
            raise CorruptArtefact(f"{stage}/{key}: unreadable {META} ({exc})") from None
        if not isinstance(meta, dict) or meta.get("key") != key or "checksums" not in meta:
            raise CorruptArtefact(f"{stage}/{key}: {META} does not describe this entry")
        return meta

    def verify(self, stage: str, key: str) -> dict[str, Any]:
        """Check every file of an entry against its meta.json; return the meta.

        Raises
        ------
        FileNotFoundError
            When there is no entry.
        CorruptArtefact
            Naming the first file that is missing, of the wrong size or checksum.
        """
        folder = self.entry(stage, key)
        meta = self.meta(stage, key)
        for rel, expected in meta["checksums"].items():
            path = folder / rel
            if not path.is_file():
                raise CorruptArtefact(f"{stage}/{key}: {rel} is missing")
            if path.stat().st_size != expected["bytes"]:
                raise CorruptArtefact(
                    f"{stage}/{key}: {rel} has {path.stat().st_size} bytes, "
                    f"expected {expected['bytes']}"
                )
            if _sha256(path) != expected["sha256"]:
                raise CorruptArtefact(f"{stage}/{key}: checksum mismatch in {rel}")
        return meta

    def status(self, stage: str, key: str) -> tuple[str, str]:
        """``("cached", "")``, ``("missing", "")`` or ``("corrupt", reason)``."""
        try:
            self.verify(stage, key)
        except FileNotFoundError:
            return ("missing", "")
        except CorruptArtefact as exc:
            return ("corrupt", str(exc))
        return ("cached", "")

    def load(self, stage: str, key: str, *, verify: bool = True) -> Artefact:
        """The artefact of an entry; arrays are memory-mapped read-only."""
        meta = self.verify(stage, key) if verify else self.meta(stage, key)
        folder = self.entry(stage, key)
        arrays = {name: _load_array(folder / "arrays" / f"{name}.npy") for name in meta["arrays"]}
        files = {name: folder / "files" / name for name in meta["files"]}
        figures = json.loads((folder / FIGURES).read_text(encoding="utf-8"))
        return Artefact(arrays=arrays, figures=figures, files=files)

    # -- writing ------------------------------------------------------------------------

    def store(self, stage: str, key: str, artefact: Artefact, meta: dict[str, Any]) -> None:
        """Write an entry atomically. An existing entry is replaced (used by --force)."""
        parent = self.root / stage
        parent.mkdir(parents=True, exist_ok=True)
        tmp = parent / f".tmp-{key}-{uuid.uuid4().hex[:8]}"
        try:
            self._write(tmp, stage, key, artefact, meta)
            final = self.entry(stage, key)
            if final.exists():
                self._discard(final)
            os.rename(tmp, final)
            _fsync_dir(parent)
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)

    def _write(self, tmp: Path, stage: str, key: str, art: Artefact, meta: dict) -> None:
        (tmp / "arrays").mkdir(parents=True)
        (tmp / "files").mkdir()
        for name, array in art.arrays.items():
            arr = np.asarray(array)
            if arr.dtype.hasobject:
                raise TypeError(f"stage {stage}: array {name!r} has dtype object")
            with open(tmp / "arrays" / f"{name}.npy", "wb") as f:
                np.save(f, arr, allow_pickle=False)  # (ascontiguousarray would make 0-d 1-d)
                f.flush()
                os.fsync(f.fileno())
        for name in art.files:
            with open(tmp / "files" / name, "wb") as f:
                f.write(art.read_file(name))
                f.flush()
                os.fsync(f.fileno())
        _write_json(tmp / FIGURES, dict(art.figures))
        checksums = {}
        for path in sorted(tmp.rglob("*")):
            if path.is_file():
                rel = path.relative_to(tmp).as_posix()
                checksums[rel] = {"bytes": path.stat().st_size, "sha256": _sha256(path)}
        full_meta = {
            "format": FORMAT,
            "stage": stage,
            "key": key,
            **meta,
            "host": socket.gethostname(),
            "created": time.time(),
            "software": software_versions(),
            "arrays": sorted(art.arrays),
            "files": sorted(art.files),
            "checksums": checksums,
        }
        _write_json(tmp / META, full_meta)  # last: an entry without it is not an entry

    def _discard(self, folder: Path) -> None:
        trash = folder.with_name(f".trash-{folder.name}-{uuid.uuid4().hex[:8]}")
        os.rename(folder, trash)
        shutil.rmtree(trash, ignore_errors=True)

    def discard(self, stage: str, key: str) -> None:
        """Remove one entry (a corrupt one, before it is rebuilt)."""
        folder = self.entry(stage, key)
        if folder.exists():
            self._discard(folder)

    # -- housekeeping -------------------------------------------------------------------

    def entries(self) -> list[EntryInfo]:
        """Complete entries (those with a meta.json), not verified."""
        out = []
        if not self.root.is_dir():
            return out
        for stage_dir in sorted(p for p in self.root.iterdir() if p.is_dir()):
            for entry in sorted(p for p in stage_dir.iterdir() if p.is_dir()):
                if entry.name.startswith(".") or not (entry / META).is_file():
                    continue
                size = sum(f.stat().st_size for f in entry.rglob("*") if f.is_file())
                created = (entry / META).stat().st_mtime
                out.append(EntryInfo(stage_dir.name, entry.name, size, created))
        return out

    def leftovers(self) -> list[Path]:
        """Folders left by runs that were killed while writing (never trusted)."""
        if not self.root.is_dir():
            return []
        return sorted(
            p
            for stage_dir in self.root.iterdir()
            if stage_dir.is_dir()
            for p in stage_dir.iterdir()
            if p.is_dir() and (p.name.startswith(".tmp-") or p.name.startswith(".trash-"))
        )

    def clear(self, stage: str | None = None) -> int:
        """Remove every entry (of one stage, if given); return the bytes freed."""
        freed = 0
        targets = [self.root / stage] if stage else (
            [p for p in self.root.iterdir() if p.is_dir()] if self.root.is_dir() else []
        )
        for folder in targets:
            if folder.is_dir():
                freed += sum(f.stat().st_size for f in folder.rglob("*") if f.is_file())
                shutil.rmtree(folder)
        return freed
