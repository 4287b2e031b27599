"""Read and write µ-CT scans: TIFF stacks and files, NumPy, raw binary, NRRD, Scanco AIM.

Every reader returns a :class:`~foamgeo.ct.volume.CTVolume`: data indexed ``(z, y, x)``
in the dtype the file holds (never converted, never rescaled; a non-native byte order is
kept as a non-native dtype such as ``>u2``), ``spacing`` ``(dz, dy, dx)`` and ``origin``
``(z0, y0, x0)`` in metres, ``origin`` being the *corner* of voxel ``[0, 0, 0]``.
:func:`read_scan` picks the reader from what ``path`` is:

=====================  ===================  ===========================================
path                   reader               memory
=====================  ===================  ===========================================
a folder               :func:`read_tiff_stack`  one array of the volume's size
``.tif`` ``.tiff``     :func:`read_tiff`    memory map if uncompressed and contiguous
``.npy``               :func:`read_npy`     memory map
``.npz``               :func:`read_npz`     memory map if the member is stored (not deflated)
``.nrrd`` ``.nhdr``    :func:`read_nrrd`    memory map for ``raw`` encoding
``.aim`` (``.AIM;1``)  :func:`read_aim`     memory map
anything else          :func:`read_raw`     memory map
=====================  ===================  ===========================================

With ``mmap=True`` (default) the data are a read-only ``numpy.memmap`` of the file
wherever the format allows, so reading a 1 GB scan costs (almost) no memory until the
voxels are used; ``mmap=False`` reads them into one array of the file's size. Nothing
is ever held twice.

``spacing`` and ``origin`` given to a reader override what the file says; they are
required where the file says nothing. Damaged input raises ``ValueError`` naming the
file and the problem: a missing file, an empty folder, a truncated file, a size that
does not match the shape, a 2D image (a scan needs 3 axes), an unsupported dtype
(complex, bool, float16, 64-bit integers: see :data:`~foamgeo.ct.volume.SUPPORTED_DTYPES`),
a missing sidecar field.

Metadata conventions (decisions recorded here)
----------------------------------------------
*Raw sidecar* ``<file>.json`` (e.g. ``scan.raw.json``), written by :func:`write_raw`::

    {"shape": [nz, ny, nx],            required, ints; x varies fastest in the file
     "dtype": "uint16",                required, a numpy name (uint8 int8 uint16 int16
                                       uint32 int32 float32 float64)
     "byte_order": "little" | "big",   required when the dtype has more than one byte
     "spacing": [dz, dy, dx],          required, m
     "origin": [z0, y0, x0],           optional, m, corner of voxel [0, 0, 0]; default 0
     "header_bytes": 0}                optional, bytes skipped before the data; default 0

Unknown keys are refused (a typo must not be ignored). Arguments override the sidecar.
An ``.npy`` file may have the same kind of sidecar with ``spacing`` and ``origin`` only.

*NPZ*: key ``data`` (the (nz, ny, nx) array), optional ``spacing`` (3,) and ``origin``
(3,) float, m, (z, y, x).

*TIFF spacing*, first match wins: (1) foamgeo's own keys ``spacing_m`` / ``origin_m``
(m, (z, y, x)) in the tifffile JSON description (written by :func:`write_tiff` and
:func:`write_tiff_stack`); (2) ImageJ metadata: ``unit`` (micron, µm, um, nm, mm, cm, m,
inch) with XResolution/YResolution in pixels per unit and ``spacing`` for z; (3) the
XResolution/YResolution tags when ResolutionUnit is CENTIMETER, INCH, MILLIMETER or
MICROMETER -- except 72 and 96 pixels per inch, which are the placeholders image programs
write, and ResolutionUnit NONE, which carries no length. With (2) or (3) but no z spacing,
the voxels are taken as cubic (``dz = dx``, as µ-CT reconstructions are) when
``dx == dy``; otherwise ``spacing`` is required.

*NRRD*: axes are fastest-first ``(x, y, z)``, so ``sizes: nx ny nz`` is the C array
``(nz, ny, nx)`` and per-axis fields are reversed. Spacing from ``space directions``
(must be diagonal with positive entries: a CTVolume is axis-aligned, a rotated or
flipped file is refused rather than silently re-oriented) or ``spacings``; length unit
from ``space units`` / ``units`` (m, mm, um, µm, micron, nm), else mm (ITK and 3D Slicer
write mm). ``space origin`` is the centre of the first sample, so the corner is half a
voxel lower; with ``spacings``, ``axis mins`` is the corner for ``cell`` centering and
a sample centre otherwise. pynrrd (1.1.3) reads raw data with ``np.fromfile`` (no memory
map), so raw-encoded data are mapped here at the offset the header gives (``line skip``,
``byte skip``, detached ``data file`` honoured); other encodings go through ``nrrd.read``.

*Scanco AIM* (facts from the public ITK ``ITKIOScanco`` sources -- ``itkScancoImageIO.cxx``,
``itkAIMHeaderIO.cxx`` -- and Eric Nodwell's ``AimIO``; no code copied). Supported, read
and write: **AIM v020** (32-bit) and **AIM v030** (64-bit), uncompressed data of types
``0x00010001`` int8 (D1Tchar), ``0x00160001`` uint8, ``0x00020002`` int16 (D1Tshort),
``0x00170002`` uint16, ``0x00030004`` int32 and ``0x001a0004`` float32 (D1Tfloat); Scanco's
own software writes int8, int16 and float32, so prefer those for files it must read.
Layout, little-endian throughout:

- v020: pre-header of five int32 block lengths ``[20, 140, log, data, assoc]``; the
  140-byte image structure (35 int32 words: version 16 (octal 020), proc_log, data, id,
  ref, type, position[3], dim[3], offset[3], supdim[3], suppos[3], subdim[3],
  testoff[3], element size[3], associated-data descriptor[5]); the processing log text;
  the data (x fastest: ``dim = (nx, ny, nz)``). Element sizes are in mm as "Scanco
  floats" (VAX F-floats: the two 16-bit halves of an IEEE float32 swapped and the value
  4x larger), so a v020 spacing round-trips to float32 precision (~6e-8 relative).
- v030: the 16-byte string ``"AIMDATA_V030   \\0"``, then five int64 block lengths
  ``[40, 224, log, data, assoc]``; the 224-byte structure (int32 version 24, id, ref,
  type; int64 position, dim, offset, supdim, suppos, subdim, testoff, element size in
  nanometres; int32 associated descriptor[4]); log; data.
- ``origin = position * element size`` (the position is in whole voxels), so
  :func:`write_aim` refuses an origin that is not a whole number of voxels, and a v030
  spacing that is not a whole number of nanometres.

Not supported: compressed AIM types (``0x00150001`` run-length bits, ``0x00080002``
run-length char, ``0x00060001`` packed bits), vector types (``0x00120003``,
``0x00060003``), AIM v010/v011, associated data (ignored when reading, none written),
and ISQ/RSQ/RAD scanner files. The processing log's calibration (``Mu_Scaling``,
density slope and intercept) is *not* applied: the data stay the stored integers; the
log is not parsed. :func:`write_aim` writes a short log (creator, time, dimensions) and
zeros for the fields foamgeo has no value for (offset, supdim, suppos, subdim, testoff,
id, ref, associated data).

Example
-------
>>> import tempfile, numpy as np
>>> from foamgeo.ct import CTVolume
>>> vol = CTVolume(np.arange(24, dtype=np.uint16).reshape(2, 3, 4), spacing=(14.4e-6,) * 3)
>>> with tempfile.TemporaryDirectory() as tmp:
...     write_raw(f"{tmp}/scan.raw", vol)
...     back = read_scan(f"{tmp}/scan.raw")
...     (back.shape, back.dtype.name, bool(np.array_equal(back.data, vol.data)),
...      back.spacing.tolist() == vol.spacing.tolist())
((2, 3, 4), 'uint16', True, True)
"""

from __future__ import annotations

import json
import logging
import re
import struct
import sys
import time
import zipfile
from collections.abc import Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Literal

import numpy as np

from .volume import SUPPORTED_DTYPES, CTVolume

__all__ = [
    "read_aim", "read_npy", "read_npz", "read_nrrd", "read_raw", "read_scan", "read_tiff",
    "read_tiff_stack", "write_aim", "write_npy", "write_npz", "write_nrrd", "write_raw",
    "write_tiff", "write_tiff_stack",
]

ByteOrder = Literal["little", "big"]

_TIFF_SUFFIXES = (".tif", ".tiff")
_RAW_SIDECAR_KEYS = ("shape", "dtype", "byte_order", "spacing", "origin", "header_bytes")
_NPY_SIDECAR_KEYS = ("spacing", "origin")


# ---------------------------------------------------------------------------- shared helpers
def _fail(path, problem: str) -> ValueError:
    return ValueError(f"{path}: {problem}")


def _existing_file(path) -> Path:
    path = Path(path)
    if not path.exists():
        raise _fail(path, "no such file")
    if not path.is_file():
        raise _fail(path, "is not a file")
    return path


def _checked_dtype(dtype, path) -> np.dtype:
    """``dtype`` as a numpy dtype, refused unless a CTVolume may hold it."""
    try:
        dtype = np.dtype(dtype)
    except TypeError as err:
        raise _fail(path, f"dtype {dtype!r} is not a numpy dtype") from err
    if dtype.newbyteorder("=") not in SUPPORTED_DTYPES:
        names = ", ".join(d.name for d in SUPPORTED_DTYPES)
        raise _fail(path, f"unsupported dtype {dtype} (a scan holds one of {names})")
    return dtype


def _checked_shape(shape, path) -> tuple[int, int, int]:
    values = tuple(shape)
    if not all(isinstance(n, (int, np.integer)) and not isinstance(n, bool) for n in values):
        raise _fail(path, f"shape must be integers (nz, ny, nx), got {shape!r}")
    if len(values) == 2:
        raise _fail(path, f"shape {list(values)} is a 2D image: a CTVolume needs 3 axes (z, y, x)")
    if len(values) != 3 or min(values) < 1:
        raise _fail(path, f"shape must be 3 positive integers (nz, ny, nx), got {list(values)}")
    return tuple(int(n) for n in values)


def _volume(data: np.ndarray, spacing, origin, path) -> CTVolume:
    """The CTVolume, with any complaint about the data prefixed by the file name."""
    if data.ndim == 2:
        raise _fail(path, f"holds a 2D image of shape {data.shape}: a CTVolume needs 3 axes (z, y, x)")
    if spacing is None:
        raise _fail(path, "the file gives no voxel spacing: pass spacing=(dz, dy, dx) in m")
    try:
        return CTVolume(data, spacing, (0.0, 0.0, 0.0) if origin is None else origin)
    except ValueError as err:
        raise _fail(path, str(err)) from err


def _mapped(path: Path, dtype: np.dtype, shape, offset: int, *, mmap: bool, exact: bool,
            order: Literal["C", "F"] = "C") -> np.ndarray:
    """``shape`` voxels of ``dtype`` at byte ``offset`` of ``path``: memory-mapped or read.

    The file size is checked first: ``exact`` requires it to end with the data (raw
    files), otherwise it must merely hold them (a truncated file is refused).
    """
    need = offset + int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
    have = path.stat().st_size
    if have < need or (exact and have != need):
        what = "is truncated" if have < need else "does not match the shape"
        raise _fail(path, f"{what}: shape {list(shape)} of {dtype} after {offset} header bytes "
                          f"needs {need} bytes, the file has {have}")
    if mmap:
        return np.memmap(path, dtype=dtype, mode="r", offset=offset, shape=tuple(shape), order=order)
    data = np.fromfile(path, dtype=dtype, count=int(np.prod(shape, dtype=np.int64)), offset=offset)
    return data.reshape(shape, order=order)


def _write_array(fh, data: np.ndarray, dtype: np.dtype | None = None) -> None:
    """Write ``data`` in C order, one z-slab at a time (no copy of the whole volume)."""
    dtype = data.dtype if dtype is None else dtype
    for k in range(data.shape[0]):
        fh.write(np.ascontiguousarray(data[k], dtype=dtype).tobytes())


def _order_of(dtype: np.dtype) -> ByteOrder:
    if dtype.byteorder == "=":
        return sys.byteorder
    return "big" if dtype.byteorder == ">" else "little"


def _sidecar_path(path: Path) -> Path:
    return path.with_name(path.name + ".json")


def _read_sidecar(path: Path, allowed: Sequence[str]) -> dict:
    """The JSON sidecar ``<path>.json`` of a data file ({} when there is none)."""
    side = _sidecar_path(path)
    if not side.is_file():
        return {}
    try:
        fields = json.loads(side.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise _fail(side, f"is not valid JSON ({err})") from err
    if not isinstance(fields, dict):
        raise _fail(side, "must hold a JSON object")
    unknown = sorted(set(fields) - set(allowed))
    if unknown:
        raise _fail(side, f"unknown keys {unknown} (allowed: {list(allowed)})")
    return fields


def _write_sidecar(path: Path, fields: dict) -> None:
    _sidecar_path(path).write_text(json.dumps(fields, indent=2) + "\n")


def _triple_m(values) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=np.float64)]


# ---------------------------------------------------------------------------- dispatch
def _format_of(path: Path) -> str:
    suffix = re.sub(r";\d+$", "", path.suffix).lower()  # VMS version suffix: SCAN.AIM;1
    return {".tif": "tiff", ".tiff": "tiff", ".npy": "npy", ".npz": "npz", ".nrrd": "nrrd",
            ".nhdr": "nrrd", ".aim": "aim"}.get(suffix, "raw")


def read_scan(path, *, shape=None, dtype=None, byte_order: ByteOrder | None = None, spacing=None,
              origin=None, header_bytes: int | None = None, mmap: bool = True) -> CTVolume:
    """Read a scan, choosing the reader from what ``path`` is (see the module table).

    Parameters
    ----------
    path : str or Path
        A folder of TIFF slices, or a ``.tif``/``.tiff``, ``.npy``, ``.npz``,
        ``.nrrd``/``.nhdr`` or ``.aim`` file; any other file is raw binary.
    shape, dtype, byte_order, header_bytes
        Raw files only (see :func:`read_raw`); refused for the other formats.
    spacing : (3,) float, m, optional
        ``(dz, dy, dx)``; overrides the file's, required where it has none.
    origin : (3,) float, m, optional
        ``(z0, y0, x0)``, corner of voxel ``[0, 0, 0]``; overrides the file's (default 0).
    mmap : bool, default True
        Memory-map the data read-only where the format allows.

    Returns
    -------
    CTVolume
        Data ``(nz, ny, nx)`` in the file's dtype.

    Example
    -------
    >>> import tempfile, numpy as np
    >>> from foamgeo.ct import CTVolume
    >>> vol = CTVolume(np.ones((3, 4, 5), np.int16), spacing=(1e-5, 1e-5, 1e-5))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_npy(f"{tmp}/scan.npy", vol)
    ...     read_scan(f"{tmp}/scan.npy").shape
    (3, 4, 5)
    """
    path = Path(path)
    if not path.exists():
        raise _fail(path, "no such file or folder")
    kind = "stack" if path.is_dir() else _format_of(path)
    if kind != "raw":
        given = [name for name, value in (("shape", shape), ("dtype", dtype), ("byte_order", byte_order),
                                          ("header_bytes", header_bytes)) if value is not None]
        if given:
            raise _fail(path, f"{', '.join(given)} apply to raw files only, not to a {kind} scan")
    if kind == "stack":
        return read_tiff_stack(path, spacing=spacing, origin=origin)
    if kind == "raw":
        return read_raw(path, shape=shape, dtype=dtype, byte_order=byte_order, spacing=spacing,
                        origin=origin, header_bytes=header_bytes, mmap=mmap)
    reader = {"tiff": read_tiff, "npy": read_npy, "npz": read_npz, "nrrd": read_nrrd, "aim": read_aim}[kind]
    return reader(path, spacing=spacing, origin=origin, mmap=mmap)


# ---------------------------------------------------------------------------- raw
def _raw_dtype(dtype, byte_order, path, source: str) -> np.dtype:
    dtype = _checked_dtype(dtype, path)
    if byte_order is None:
        if dtype.itemsize > 1 and dtype.byteorder not in "<>":
            raise _fail(path, f"{source} give no byte_order for {dtype.name} data: say 'little' or 'big'")
        return dtype
    if byte_order not in ("little", "big"):
        raise _fail(path, f"byte_order must be 'little' or 'big', got {byte_order!r}")
    wanted = dtype.newbyteorder("<" if byte_order == "little" else ">")
    if dtype.byteorder in "<>" and dtype.itemsize > 1 and wanted != dtype:
        raise _fail(path, f"dtype {dtype.str} contradicts byte_order {byte_order!r}")
    return wanted


def read_raw(path, *, shape=None, dtype=None, byte_order: ByteOrder | None = None, spacing=None,
             origin=None, header_bytes: int | None = None, mmap: bool = True) -> CTVolume:
    """Read headerless binary voxels, described by arguments or a JSON sidecar.

    Parameters
    ----------
    path : str or Path
        The data file: ``header_bytes`` bytes, then ``nz * ny * nx`` voxels, x fastest.
        Its sidecar ``<path>.json`` (keys in the module docstring) is read when present.
    shape : (3,) int, optional
        ``(nz, ny, nx)``.
    dtype : numpy dtype or name, optional
        One of :data:`~foamgeo.ct.volume.SUPPORTED_DTYPES`.
    byte_order : {"little", "big"}, optional
        Required for multi-byte dtypes unless ``dtype`` carries it (``"<u2"``).
    spacing : (3,) float, m, optional
    origin : (3,) float, m, optional
    header_bytes : int, optional
        Bytes before the data (default: the sidecar's, else 0).
    mmap : bool, default True

    Every argument overrides the sidecar; shape, dtype and spacing must come from one.
    The file size must equal ``header_bytes + nz * ny * nx * itemsize`` exactly.

    Returns
    -------
    CTVolume

    Example
    -------
    >>> import tempfile, numpy as np
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     np.arange(8, dtype=">u2").tofile(f"{tmp}/s.bin")
    ...     vol = read_raw(f"{tmp}/s.bin", shape=(2, 2, 2), dtype="uint16", byte_order="big",
    ...                    spacing=(1e-5,) * 3, mmap=False)
    ...     int(vol.data[1, 1, 1]), vol.dtype.str
    (7, '>u2')
    """
    path = _existing_file(path)
    side = _read_sidecar(path, _RAW_SIDECAR_KEYS)
    source = f"neither the arguments nor the sidecar {_sidecar_path(path).name}"

    def field(name, value):
        return side.get(name) if value is None else value

    for name, value in (("shape", shape), ("dtype", dtype), ("spacing", spacing)):
        if field(name, value) is None:
            raise _fail(path, f"{source} give(s) {name!r}: a raw file needs shape, dtype and spacing")
    shape = _checked_shape(field("shape", shape), path)
    order_source = "the arguments and the sidecar" if side else "the arguments"
    dtype = _raw_dtype(field("dtype", dtype), field("byte_order", byte_order), path, order_source)
    offset = field("header_bytes", header_bytes)
    offset = 0 if offset is None else offset
    if not isinstance(offset, (int, np.integer)) or isinstance(offset, bool) or offset < 0:
        raise _fail(path, f"header_bytes must be an integer >= 0, got {offset!r}")
    data = _mapped(path, dtype, shape, int(offset), mmap=mmap, exact=True)
    return _volume(data, field("spacing", spacing), field("origin", origin), path)


def write_raw(path, volume: CTVolume, *, sidecar: bool = True) -> None:
    """Write the voxels as headerless binary (x fastest), in their dtype and byte order.

    Parameters
    ----------
    path : str or Path
        Data file, overwritten.
    volume : CTVolume
    sidecar : bool, default True
        Also write ``<path>.json`` with shape, dtype, byte_order, spacing, origin and
        header_bytes (module docstring), which :func:`read_raw` reads back.

    Example
    -------
    >>> import tempfile, numpy as np, json
    >>> from foamgeo.ct import CTVolume
    >>> vol = CTVolume(np.zeros((2, 2, 2), np.float32), spacing=(1e-5,) * 3)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_raw(f"{tmp}/s.raw", vol)
    ...     json.load(open(f"{tmp}/s.raw.json"))["shape"]
    [2, 2, 2]
    """
    path = Path(path)
    with open(path, "wb") as fh:
        _write_array(fh, volume.data)
    if sidecar:
        _write_sidecar(path, {"shape": list(volume.shape), "dtype": volume.dtype.name,
                              "byte_order": _order_of(volume.dtype), "spacing": _triple_m(volume.spacing),
                              "origin": _triple_m(volume.origin), "header_bytes": 0})


# ---------------------------------------------------------------------------- numpy
def read_npy(path, *, spacing=None, origin=None, mmap: bool = True) -> CTVolume:
    """Read a ``.npy`` array ``(nz, ny, nx)`` (memory-mapped with ``mmap_mode="r"``).

    Parameters
    ----------
    path : str or Path
        The ``.npy`` file; its sidecar ``<path>.json`` with ``spacing`` and optional
        ``origin`` (m, (z, y, x)) is read when present (:func:`write_npy` writes it).
    spacing, origin : (3,) float, m, optional
        Override the sidecar; ``spacing`` is required without one.
    mmap : bool, default True

    Returns
    -------
    CTVolume

    Example
    -------
    >>> import tempfile, numpy as np
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     np.save(f"{tmp}/a.npy", np.zeros((2, 3, 4), np.uint8))
    ...     read_npy(f"{tmp}/a.npy", spacing=(1e-5,) * 3).dtype.name
    'uint8'
    """
    path = _existing_file(path)
    side = _read_sidecar(path, _NPY_SIDECAR_KEYS)
    try:
        data = np.load(path, mmap_mode="r" if mmap else None, allow_pickle=False)
    except ValueError as err:
        raise _fail(path, f"is truncated or not a valid .npy file ({err})") from err
    _checked_dtype(data.dtype, path)
    return _volume(data, side.get("spacing") if spacing is None else spacing,
                   side.get("origin") if origin is None else origin, path)


def write_npy(path, volume: CTVolume, *, sidecar: bool = True) -> None:
    """Write the voxels as ``.npy`` (and ``<path>.json`` with spacing and origin, in m).

    Parameters
    ----------
    path : str or Path
        Must end in ``.npy``; overwritten.
    volume : CTVolume
    sidecar : bool, default True

    Example
    -------
    >>> import tempfile, numpy as np
    >>> from foamgeo.ct import CTVolume
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_npy(f"{tmp}/a.npy", CTVolume(np.zeros((1, 2, 2), np.int8), spacing=(1e-5,) * 3))
    ...     read_npy(f"{tmp}/a.npy").spacing.tolist()
    [1e-05, 1e-05, 1e-05]
    """
    path = Path(path)
    if path.suffix.lower() != ".npy":
        raise _fail(path, "path must end in .npy")
    np.save(path, volume.data, allow_pickle=False)
    if sidecar:
        _write_sidecar(path, {"spacing": _triple_m(volume.spacing), "origin": _triple_m(volume.origin)})


def _npz_stored_member(path: Path, zf: zipfile.ZipFile, name: str) -> np.ndarray | None:
    """A read-only memory map of an uncompressed ``.npy`` member of a zip, or None."""
    info = zf.getinfo(name)
    if info.compress_type != zipfile.ZIP_STORED:
        return None
    with open(path, "rb") as fh:
        fh.seek(info.header_offset)
        local = fh.read(30)
        if len(local) < 30 or local[:4] != b"PK\x03\x04":
            raise _fail(path, f"member {name} has a damaged local header")
        name_len, extra_len = struct.unpack("<HH", local[26:30])
        start = info.header_offset + 30 + name_len + extra_len
        fh.seek(start)
        version = np.lib.format.read_magic(fh)
        if version not in ((1, 0), (2, 0)):
            return None  # rare v3 headers: the ordinary loader reads them
        read_header = np.lib.format.read_array_header_1_0 if version == (1, 0) else \
            np.lib.format.read_array_header_2_0
        shape, fortran, dtype = read_header(fh)
        offset = fh.tell()
    if offset - start + int(np.prod(shape, dtype=np.int64)) * dtype.itemsize > info.file_size:
        raise _fail(path, f"member {name} is shorter than its header says (truncated)")
    if len(shape) != 3:
        return None  # let the ordinary loader and _volume report it
    _checked_dtype(dtype, path)
    return _mapped(path, dtype, shape, offset, mmap=True, exact=False, order="F" if fortran else "C")


def read_npz(path, *, spacing=None, origin=None, mmap: bool = True) -> CTVolume:
    """Read a ``.npz`` archive: key ``data`` (nz, ny, nx), optional ``spacing``, ``origin`` (m).

    Parameters
    ----------
    path : str or Path
    spacing, origin : (3,) float, m, optional
        Override the archive's; ``spacing`` is required if it has none.
    mmap : bool, default True
        Memory-map ``data`` when it is stored uncompressed (``np.savez``); a deflated
        member (``np.savez_compressed``) is read into memory.

    Returns
    -------
    CTVolume

    Example
    -------
    >>> import tempfile, numpy as np
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     np.savez(f"{tmp}/a.npz", data=np.zeros((2, 2, 2), np.uint16), spacing=[1e-5] * 3)
    ...     read_npz(f"{tmp}/a.npz").shape
    (2, 2, 2)
    """
    path = _existing_file(path)
    try:
        with zipfile.ZipFile(path) as zf, np.load(path, allow_pickle=False) as archive:
            if "data" not in archive.files:
                raise _fail(path, f"has no 'data' array (keys: {archive.files})")
            data = _npz_stored_member(path, zf, "data.npy") if mmap else None
            if data is None:
                try:
                    data = archive["data"]
                except Exception as err:  # zlib and others: a damaged compressed member
                    raise _fail(path, f"is truncated or damaged ({type(err).__name__}: {err})") from err
            _checked_dtype(data.dtype, path)
            if spacing is None and "spacing" in archive.files:
                spacing = archive["spacing"]
            if origin is None and "origin" in archive.files:
                origin = archive["origin"]
    except (zipfile.BadZipFile, EOFError, OSError) as err:
        raise _fail(path, f"is truncated or not a valid .npz archive ({err})") from err
    except ValueError as err:
        if str(err).startswith(str(path)):
            raise
        raise _fail(path, f"is truncated or damaged ({err})") from err
    return _volume(data, spacing, origin, path)


def write_npz(path, volume: CTVolume, *, compressed: bool = False) -> None:
    """Write ``data``, ``spacing`` and ``origin`` (m, (z, y, x)) into a ``.npz`` archive.

    Parameters
    ----------
    path : str or Path
        Must end in ``.npz``; overwritten.
    volume : CTVolume
    compressed : bool, default False
        Deflate the members (smaller, but then :func:`read_npz` cannot memory-map).

    Example
    -------
    >>> import tempfile, numpy as np
    >>> from foamgeo.ct import CTVolume
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_npz(f"{tmp}/a.npz", CTVolume(np.zeros((1, 2, 2), np.uint8), spacing=(2e-5,) * 3))
    ...     read_npz(f"{tmp}/a.npz").spacing.tolist()
    [2e-05, 2e-05, 2e-05]
    """
    path = Path(path)
    if path.suffix.lower() != ".npz":
        raise _fail(path, "path must end in .npz")
    save = np.savez_compressed if compressed else np.savez
    save(path, data=volume.data, spacing=np.asarray(volume.spacing), origin=np.asarray(volume.origin))


# ---------------------------------------------------------------------------- TIFF
_LENGTH_UNITS = {"m": 1.0, "meter": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "μm": 1e-6,
                 "\\u00b5m": 1e-6, "micron": 1e-6, "microns": 1e-6, "micrometer": 1e-6,
                 "nm": 1e-9, "inch": 0.0254, "in": 0.0254}
_RESUNIT_M = {2: 0.0254, 3: 1e-2, 4: 1e-3, 5: 1e-6}  # TIFF ResolutionUnit -> m (1 = NONE)
_PLACEHOLDER_DPI = (72.0, 96.0)


class _LogCatcher(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.ERROR)  # damage; warnings (odd tags) stay warnings
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


@contextmanager
def _tiff_file(path: Path):
    """An open ``tifffile.TiffFile``; an error tifffile logs while parsing is raised.

    tifffile logs (and then skips) damaged pages instead of raising, which would turn a
    truncated stack into a shorter one without a word.
    """
    import tifffile

    log = logging.getLogger("tifffile")
    catcher = _LogCatcher()
    log.addHandler(catcher)
    try:
        try:
            tif = tifffile.TiffFile(path)
        except (tifffile.TiffFileError, ValueError, OSError, struct.error) as err:
            raise _fail(path, f"is truncated or not a valid TIFF ({err})") from err
        with tif:
            try:
                _ = tif.series  # parse the pages now, with the catcher listening
            except Exception as err:  # tifffile may fail in many ways on damaged pages
                raise _fail(path, f"is truncated or damaged ({type(err).__name__}: {err})") from err
            if catcher.messages:
                raise _fail(path, f"is truncated or damaged ({catcher.messages[0]})")
            yield tif
    finally:
        log.removeHandler(catcher)


def _tiff_series(tif, path: Path):
    """The first series, checked to be a grayscale volume (or one 2D slice) of a scan dtype."""
    series = tif.series[0]
    shape = tuple(series.shape)
    if series.axes.endswith("S"):  # samples per pixel: RGB(A), not a grayscale volume
        raise _fail(path, f"holds a colour image (axes {series.axes!r}), not a grayscale volume")
    if len(shape) not in (2, 3):
        raise _fail(path, f"holds an image of shape {shape}, not a grayscale volume (z, y, x)")
    _checked_dtype(series.dtype, path)
    expected = tif.shaped_metadata[0].get("shape") if tif.shaped_metadata else None
    if expected is not None and tuple(expected) != shape:
        raise _fail(path, f"is truncated: its description says shape {list(expected)}, "
                          f"the pages hold {list(shape)}")
    return series


def _tiff_data_end(series) -> int:
    """The byte just past the last image byte of ``series`` (to spot truncation)."""
    if series.dataoffset is not None:
        return int(series.dataoffset) + int(series.nbytes)
    end = 0
    for page in series.pages:
        if page is None:
            continue
        for offset, count in zip(page.dataoffsets, page.databytecounts, strict=True):
            end = max(end, int(offset) + int(count))
    return end


def _tiff_spacing(tif) -> tuple[list[float] | None, list[float] | None]:
    """``(spacing, origin)`` in m, (z, y, x), from the TIFF metadata (module docstring)."""
    shaped = tif.shaped_metadata[0] if tif.shaped_metadata else {}
    if "spacing_m" in shaped:
        return [float(v) for v in shaped["spacing_m"]], shaped.get("origin_m")
    page = tif.pages[0]
    tags = page.tags
    if "XResolution" not in tags or "YResolution" not in tags:
        return None, None
    per_x, per_y = (tags[name].value for name in ("XResolution", "YResolution"))
    per_x, per_y = per_x[0] / per_x[1] if per_x[1] else 0.0, per_y[0] / per_y[1] if per_y[1] else 0.0
    if per_x <= 0 or per_y <= 0:
        return None, None
    imagej = tif.imagej_metadata or {}
    unit = str(imagej.get("unit", "")).strip().lower()
    dz = None
    if unit in _LENGTH_UNITS:
        metre = _LENGTH_UNITS[unit]
        if imagej.get("spacing") is not None:
            dz = float(imagej["spacing"]) * metre
    else:
        code = int(tags["ResolutionUnit"].value) if "ResolutionUnit" in tags else 2  # TIFF default: inch
        if code not in _RESUNIT_M or (code == 2 and (per_x in _PLACEHOLDER_DPI or per_y in _PLACEHOLDER_DPI)):
            return None, None
        metre = _RESUNIT_M[code]
    dx, dy = metre / per_x, metre / per_y
    if dz is None:
        if not np.isclose(dx, dy, rtol=1e-6, atol=0.0):
            return None, None
        dz = dx  # cubic voxels, as a µ-CT reconstruction has (module docstring)
    return [dz, dy, dx], None


def read_tiff(path, *, spacing=None, origin=None, mmap: bool = True) -> CTVolume:
    """Read a multi-page TIFF as a volume, one page per z-slice.

    Parameters
    ----------
    path : str or Path
    spacing, origin : (3,) float, m, optional
        Override the file's metadata (module docstring: which tags and units are
        trusted); ``spacing`` is required if the file has none.
    mmap : bool, default True
        Memory-map the pages when they are uncompressed and contiguous
        (``tifffile.memmap``); otherwise the pages are decoded into one array.

    Returns
    -------
    CTVolume

    Example
    -------
    >>> import tempfile, numpy as np
    >>> from foamgeo.ct import CTVolume
    >>> vol = CTVolume(np.zeros((3, 4, 5), np.uint16), spacing=(14.4e-6,) * 3)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_tiff(f"{tmp}/a.tif", vol)
    ...     back = read_tiff(f"{tmp}/a.tif")
    ...     back.shape, type(back.data).__name__
    ((3, 4, 5), 'memmap')
    """
    import tifffile

    path = _existing_file(path)
    with _tiff_file(path) as tif:
        series = _tiff_series(tif, path)
        if len(series.shape) == 2:
            raise _fail(path, f"holds a 2D image of shape {tuple(series.shape)} (one page): "
                              "a CTVolume needs 3 axes (z, y, x)")
        end, have = _tiff_data_end(series), path.stat().st_size
        if end > have:
            raise _fail(path, f"is truncated: the image data end at byte {end}, the file has {have}")
        file_spacing, file_origin = _tiff_spacing(tif)
        contiguous = series.dataoffset is not None
        data = None if (mmap and contiguous) else _decoded(series, path)
    if data is None:
        try:
            data = tifffile.memmap(path, mode="r")
        except ValueError:  # not mappable after all (e.g. tiled): decode instead
            with _tiff_file(path) as tif:
                data = _decoded(tif.series[0], path)
    return _volume(data, file_spacing if spacing is None else spacing,
                   file_origin if origin is None else origin, path)


def _decoded(series, path: Path) -> np.ndarray:
    try:
        return series.asarray()
    except Exception as err:  # tifffile raises many kinds on damaged data
        raise _fail(path, f"is truncated or damaged: its image data cannot be decoded ({err})") from err


def _natural_key(path: Path):
    """Sort key putting ``slice_2`` before ``slice_10``: digit runs compare as numbers."""
    parts = re.split(r"(\d+)", path.name)
    return tuple((0, int(p), "") if p.isdigit() else (1, 0, p.lower()) for p in parts if p)


def _slice_info(path: Path):
    """``(shape, dtype, spacing, origin)`` of one TIFF slice, checked to be one 2D page."""
    with _tiff_file(path) as tif:
        series = _tiff_series(tif, path)
        if len(series.shape) != 2:
            raise _fail(path, f"holds {tuple(series.shape)}: a stack folder needs one 2D image per file")
        spacing, origin = _tiff_spacing(tif)
        end, have = _tiff_data_end(series), path.stat().st_size
        if end > have:
            raise _fail(path, f"is truncated: the image data end at byte {end}, the file has {have}")
        return tuple(series.shape), series.dtype, spacing, origin


def read_tiff_stack(folder, *, spacing=None, origin=None) -> CTVolume:
    """Read a folder of 2D TIFF slices (``*.tif``, ``*.tiff``) as a volume.

    Slices are ordered naturally by the numbers in their names (``slice_2`` before
    ``slice_10``), slice ``k`` becoming ``data[k]``. All must share shape and dtype.
    The data are read into one array of the volume's size (a folder cannot be mapped
    as one array); peak memory is that array plus one slice.

    Parameters
    ----------
    folder : str or Path
    spacing, origin : (3,) float, m, optional
        Override the first slice's metadata (module docstring); ``spacing`` is
        required if it has none.

    Returns
    -------
    CTVolume

    Example
    -------
    >>> import tempfile, numpy as np
    >>> from foamgeo.ct import CTVolume
    >>> vol = CTVolume(np.arange(24, dtype=np.uint8).reshape(2, 3, 4), spacing=(1e-5,) * 3)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_tiff_stack(f"{tmp}/stack", vol)
    ...     int(read_tiff_stack(f"{tmp}/stack").data[1, 2, 3])
    23
    """
    import tifffile

    folder = Path(folder)
    if not folder.is_dir():
        raise _fail(folder, "no such folder")
    files = sorted((p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in _TIFF_SUFFIXES),
                   key=_natural_key)
    if not files:
        raise _fail(folder, "empty folder: no TIFF slices (*.tif, *.tiff)")
    shape, dtype, file_spacing, file_origin = _slice_info(files[0])
    for path in files[1:]:
        other_shape, other_dtype, _, _ = _slice_info(path)
        if other_shape != shape or other_dtype != dtype:
            raise _fail(folder, f"slice {path.name} has shape {other_shape} and dtype {other_dtype}, but "
                                f"{files[0].name} (the first) has shape {shape} and dtype {dtype}")
    data = np.empty((len(files), *shape), dtype=dtype)
    for k, path in enumerate(files):
        try:
            data[k] = tifffile.imread(path)
        except Exception as err:
            raise _fail(path, f"is truncated or damaged: its image data cannot be decoded ({err})") from err
    return _volume(data, file_spacing if spacing is None else spacing,
                   file_origin if origin is None else origin, folder)


def _tiff_options(volume: CTVolume, origin) -> dict:
    dz, dy, dx = volume.spacing
    return dict(photometric="minisblack", resolution=(1e-2 / dx, 1e-2 / dy), resolutionunit="CENTIMETER",
                metadata={"spacing_m": _triple_m(volume.spacing), "origin_m": _triple_m(origin)})


def write_tiff(path, volume: CTVolume) -> None:
    """Write the volume as one uncompressed, contiguous multi-page TIFF (memory-mappable).

    Pages are z-slices; XResolution/YResolution are pixels per cm, and the tifffile JSON
    description holds ``spacing_m`` and ``origin_m`` (m, (z, y, x)). BigTIFF above 4 GB.

    Parameters
    ----------
    path : str or Path
        Overwritten.
    volume : CTVolume

    Example
    -------
    >>> import tempfile, numpy as np
    >>> from foamgeo.ct import CTVolume
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_tiff(f"{tmp}/a.tif", CTVolume(np.zeros((2, 2, 2), np.float32), spacing=(1e-5,) * 3))
    ...     read_tiff(f"{tmp}/a.tif").dtype.name
    'float32'
    """
    import tifffile

    bigtiff = volume.data.nbytes > 2**32 - 2**25
    tifffile.imwrite(path, volume.data, bigtiff=bigtiff, contiguous=True,
                     **_tiff_options(volume, volume.origin))


def write_tiff_stack(folder, volume: CTVolume, *, prefix: str = "slice_") -> None:
    """Write one 2D TIFF per z-slice, ``<prefix><k>.tif`` (k zero-padded), into ``folder``.

    Each slice carries the resolution tags (pixels per cm) and, in its description,
    ``spacing_m`` and its own ``origin_m`` (the corner of its first voxel), so a stack
    with leading slices removed still reads back in the right place.

    Parameters
    ----------
    folder : str or Path
        Created if missing; refused if it already holds TIFF files (they would mix).
    volume : CTVolume
    prefix : str, default "slice_"

    Example
    -------
    >>> import tempfile, os, numpy as np
    >>> from foamgeo.ct import CTVolume
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_tiff_stack(tmp, CTVolume(np.zeros((3, 2, 2), np.int16), spacing=(1e-5,) * 3))
    ...     sorted(os.listdir(tmp))
    ['slice_0.tif', 'slice_1.tif', 'slice_2.tif']
    """
    import tifffile

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if any(p.suffix.lower() in _TIFF_SUFFIXES for p in folder.iterdir()):
        raise _fail(folder, "already holds TIFF files: write a stack into an empty folder")
    width = len(str(volume.shape[0] - 1))
    step = np.array([volume.spacing[0], 0.0, 0.0])
    for k in range(volume.shape[0]):
        tifffile.imwrite(folder / f"{prefix}{k:0{width}d}.tif", volume.data[k],
                         **_tiff_options(volume, volume.origin + k * step))


# ---------------------------------------------------------------------------- NRRD
_NRRD_TYPES = {
    "i1": ("signed char", "int8", "int8_t"),
    "u1": ("uchar", "unsigned char", "uint8", "uint8_t"),
    "i2": ("short", "short int", "signed short", "signed short int", "int16", "int16_t"),
    "u2": ("ushort", "unsigned short", "unsigned short int", "uint16", "uint16_t"),
    "i4": ("int", "signed int", "int32", "int32_t"),
    "u4": ("uint", "unsigned int", "uint32", "uint32_t"),
    "i8": ("longlong", "long long", "long long int", "signed long long", "signed long long int",
           "int64", "int64_t"),
    "u8": ("ulonglong", "unsigned long long", "unsigned long long int", "uint64", "uint64_t"),
    "f4": ("float",),
    "f8": ("double",),
}
_NRRD_DTYPE = {name: code for code, names in _NRRD_TYPES.items() for name in names}


def _nrrd_dtype(header: dict, path: Path) -> np.dtype:
    kind = _NRRD_DTYPE.get(str(header.get("type", "")).strip().lower())
    if kind is None:
        raise _fail(path, f"unsupported NRRD type {header.get('type')!r}")
    dtype = np.dtype(kind)
    if dtype.itemsize > 1:
        endian = header.get("endian")
        if endian not in ("little", "big"):
            raise _fail(path, f"NRRD header gives no valid 'endian' for {header['type']} data")
        dtype = dtype.newbyteorder("<" if endian == "little" else ">")
    return _checked_dtype(dtype, path)


def _nrrd_unit(header: dict, key: str, path: Path) -> float:
    units = header.get(key)
    if not units:
        return 1e-3  # ITK and 3D Slicer write millimetres
    names = {str(u).strip().lower() for u in units}
    if len(names) != 1 or next(iter(names)) not in _LENGTH_UNITS:
        raise _fail(path, f"NRRD {key} {units} are not one length unit")
    return _LENGTH_UNITS[names.pop()]


def _nrrd_geometry(header: dict, path: Path) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``(spacing, origin)`` in m, (z, y, x), from the header (module docstring)."""
    if header.get("space directions") is not None:
        directions = np.asarray(header["space directions"], dtype=np.float64)
        if directions.shape != (3, 3) or not np.all(np.isfinite(directions)):
            raise _fail(path, f"NRRD space directions {directions.tolist()} are not 3 spatial axes")
        diagonal = np.diag(directions)
        off = directions - np.diag(diagonal)
        if np.any(diagonal <= 0) or np.any(np.abs(off) > 1e-9 * np.abs(diagonal).max()):
            raise _fail(path, f"NRRD space directions {directions.tolist()} are rotated or flipped: a "
                              "CTVolume is axis-aligned (x, y, z along +i, +j, +k); reorient the file first")
        metre = _nrrd_unit(header, "space units", path)
        spacing_xyz = diagonal * metre
        centre = header.get("space origin")
        origin_xyz = None if centre is None else np.asarray(centre, float) * metre - spacing_xyz / 2
    elif header.get("spacings") is not None:
        metre = _nrrd_unit(header, "units", path)
        spacing_xyz = np.asarray(header["spacings"], dtype=np.float64) * metre
        mins = header.get("axis mins")
        origin_xyz = None
        if mins is not None:
            cell = [str(c).lower() == "cell" for c in header.get("centerings", ["node"] * 3)]
            origin_xyz = np.asarray(mins, float) * metre - np.where(cell, 0.0, spacing_xyz / 2)
    else:
        return None, None
    return spacing_xyz[::-1], None if origin_xyz is None else origin_xyz[::-1]


def _nrrd_raw_offset(path: Path, header: dict, header_end: int, nbytes: int) -> tuple[Path, int]:
    """The file holding raw NRRD data and the byte offset at which they start."""
    data_file = header.get("data file", header.get("datafile"))
    if data_file is not None:
        if str(data_file).startswith("LIST") or "%" in str(data_file):
            raise _fail(path, f"NRRD data file {data_file!r} (a list or pattern) is not supported")
        target = Path(data_file) if Path(data_file).is_absolute() else path.parent / data_file
        if not target.is_file():
            raise _fail(path, f"NRRD data file {target} does not exist")
        start = 0
    else:
        target, start = path, header_end
    lines = int(header.get("line skip", header.get("lineskip", 0)))
    skip = int(header.get("byte skip", header.get("byteskip", 0)))
    with open(target, "rb") as fh:
        fh.seek(start)
        for _ in range(lines):
            fh.readline()
        start = fh.tell()
    if skip == -1:
        return target, target.stat().st_size - nbytes
    if skip < -1:
        raise _fail(path, f"invalid NRRD byte skip {skip}")
    return target, start + skip


def read_nrrd(path, *, spacing=None, origin=None, mmap: bool = True) -> CTVolume:
    """Read a 3D NRRD (``.nrrd``, or ``.nhdr`` with a detached data file).

    NRRD lists axes fastest first (x, y, z); the array is returned ``(nz, ny, nx)``.
    Raw encoding is memory-mapped at the data offset; gzip, bzip2 and ascii encodings
    are decoded by pynrrd into memory.

    Parameters
    ----------
    path : str or Path
    spacing, origin : (3,) float, m, optional
        Override the header's (module docstring); ``spacing`` is required without one.
    mmap : bool, default True

    Returns
    -------
    CTVolume

    Example
    -------
    >>> import tempfile, numpy as np
    >>> from foamgeo.ct import CTVolume
    >>> vol = CTVolume(np.zeros((2, 3, 4), np.int16), spacing=(3e-5, 2e-5, 1e-5))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_nrrd(f"{tmp}/a.nrrd", vol)
    ...     back = read_nrrd(f"{tmp}/a.nrrd")
    ...     back.shape, np.allclose(back.spacing, vol.spacing, rtol=1e-12)
    ((2, 3, 4), True)
    """
    import nrrd

    path = _existing_file(path)
    try:
        with open(path, "rb") as fh:
            header = nrrd.read_header(fh)
            header_end = fh.tell()
    except (nrrd.NRRDError, ValueError, StopIteration, UnicodeDecodeError) as err:
        raise _fail(path, f"is not a valid NRRD header ({err})") from err
    sizes = [int(n) for n in header.get("sizes", [])]
    if int(header.get("dimension", len(sizes))) == 2:
        raise _fail(path, f"holds a 2D image (sizes {sizes}): a CTVolume needs 3 axes (z, y, x)")
    if len(sizes) != 3:
        raise _fail(path, f"NRRD dimension {header.get('dimension')} with sizes {sizes}: need 3 axes")
    shape = _checked_shape(sizes[::-1], path)
    dtype = _nrrd_dtype(header, path)
    file_spacing, file_origin = _nrrd_geometry(header, path)
    if header.get("encoding") == "raw":
        nbytes = int(np.prod(shape)) * dtype.itemsize
        target, offset = _nrrd_raw_offset(path, header, header_end, nbytes)
        data = _mapped(target, dtype, shape, offset, mmap=mmap, exact=False)
    else:
        try:
            data, _ = nrrd.read(str(path), index_order="C")
        except Exception as err:  # pynrrd and zlib/bz2 raise many kinds on damaged data
            raise _fail(path, f"is truncated or damaged ({err})") from err
    return _volume(data, file_spacing if spacing is None else spacing,
                   file_origin if origin is None else origin, path)


def write_nrrd(path, volume: CTVolume, *, encoding: Literal["raw", "gzip"] = "raw") -> None:
    """Write a NRRD file with axis-aligned ``space directions`` in mm.

    ``sizes`` are ``nx ny nz`` (fastest first), ``space origin`` is the centre of voxel
    ``[0, 0, 0]`` and ``space units`` are ``mm``, as ITK and 3D Slicer expect.

    Parameters
    ----------
    path : str or Path
        Overwritten (``.nhdr`` writes a detached ``.raw``/``.raw.gz`` beside it).
    volume : CTVolume
    encoding : {"raw", "gzip"}, default "raw"
        Raw files are memory-mapped by :func:`read_nrrd`.

    Example
    -------
    >>> import tempfile, numpy as np
    >>> from foamgeo.ct import CTVolume
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_nrrd(f"{tmp}/a.nrrd", CTVolume(np.zeros((1, 2, 3), np.uint8), spacing=(1e-5,) * 3))
    ...     "sizes: 3 2 1" in open(f"{tmp}/a.nrrd", "rb").read(400).decode("ascii", "replace")
    True
    """
    import nrrd

    if encoding not in ("raw", "gzip"):
        raise ValueError(f"encoding must be 'raw' or 'gzip', got {encoding!r}")
    spacing_mm = volume.spacing[::-1] * 1e3
    header = {"encoding": encoding, "space dimension": 3, "space directions": np.diag(spacing_mm),
              "space units": ["mm"] * 3, "kinds": ["domain"] * 3,
              "space origin": (volume.origin[::-1] * 1e3) + spacing_mm / 2}
    nrrd.write(str(path), np.asarray(volume.data), header, index_order="C")


# ---------------------------------------------------------------------------- Scanco AIM
_AIM030_MAGIC = b"AIMDATA_V030   \x00"
_AIM_TYPES = {0x00010001: "i1", 0x00160001: "u1", 0x00020002: "i2", 0x00170002: "u2",
              0x00030004: "i4", 0x001A0004: "f4"}
_AIM_CODES = {np.dtype(kind): code for code, kind in _AIM_TYPES.items()}
_AIM_UNSUPPORTED = {0x00150001: "run-length compressed bits", 0x00080002: "run-length compressed char",
                    0x00060001: "packed bits", 0x00120003: "3-component uchar",
                    0x00060003: "3-component char"}
_AIM020_STRUCT = 140
_AIM030_STRUCT = 224


def _scanco_float_decode(raw: bytes) -> float:
    """A Scanco (VAX F) float: 16-bit halves swapped relative to IEEE, value times 4."""
    return float(np.frombuffer(raw[2:4] + raw[0:2], dtype="<f4")[0]) * 0.25


def _scanco_float_encode(value: float) -> bytes:
    ieee = np.array([value * 4.0], dtype="<f4").tobytes()
    return ieee[2:4] + ieee[0:2]


def _aim_layout(head: bytes, path: Path) -> dict:
    """Version, block offsets and the image structure fields of an AIM file header."""
    if head[:16] == _AIM030_MAGIC:
        if len(head) < 16 + 40:
            raise _fail(path, "is truncated inside the AIM v030 pre-header")
        blocks = struct.unpack("<5q", head[16:56])
        version, base, struct_size = "030", 16, _AIM030_STRUCT
    else:
        if len(head) < 20:
            raise _fail(path, "is truncated inside the AIM pre-header")
        blocks = struct.unpack("<5i", head[:20])
        version, base, struct_size = "020", 0, _AIM020_STRUCT
    pre, image, log, data, _assoc = blocks
    if pre != (40 if version == "030" else 20) or image != struct_size:
        raise _fail(path, f"is not an AIM v020/v030 file (pre-header block sizes {list(blocks[:2])}; "
                          "v010/v011 and ISQ files are not supported)")
    start = base + pre
    if len(head) < start + struct_size:
        raise _fail(path, "is truncated inside the AIM image structure")
    return dict(version=version, struct=head[start:start + struct_size], log_offset=start + struct_size,
                log_size=log, data_offset=start + struct_size + log, data_size=data)


def _aim_fields(layout: dict) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """``(type, position, dim, element size in mm)``, the vectors in (x, y, z) order."""
    raw = layout["struct"]
    if layout["version"] == "030":
        kind = struct.unpack("<i", raw[12:16])[0]
        vectors = np.frombuffer(raw[16:16 + 8 * 24], dtype="<i8").reshape(8, 3)
        element_mm = vectors[7].astype(np.float64) * 1e-6  # nanometres
    else:
        kind = struct.unpack("<i", raw[20:24])[0]
        vectors = np.frombuffer(raw[24:24 + 4 * 21], dtype="<i4").reshape(7, 3)
        element_mm = np.array([_scanco_float_decode(raw[108 + 4 * i:112 + 4 * i]) for i in range(3)])
    return kind, vectors[0].astype(np.int64), vectors[1].astype(np.int64), element_mm


def read_aim(path, *, spacing=None, origin=None, mmap: bool = True) -> CTVolume:
    """Read a Scanco AIM file (v020 or v030, uncompressed; module docstring for details).

    Spacing is the element size (stored in mm, or nm in v030) and the origin is
    ``position * element size``, both converted to m and (z, y, x) order. Data are
    memory-mapped; the processing log's calibration is not applied.

    Parameters
    ----------
    path : str or Path
        ``.aim`` (also ``.AIM;1`` as OpenVMS names them).
    spacing, origin : (3,) float, m, optional
        Override the header's.
    mmap : bool, default True

    Returns
    -------
    CTVolume

    Example
    -------
    >>> import tempfile, numpy as np
    >>> from foamgeo.ct import CTVolume
    >>> vol = CTVolume(np.arange(24, dtype=np.int16).reshape(2, 3, 4), spacing=(14.4e-6,) * 3)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_aim(f"{tmp}/a.aim", vol)
    ...     back = read_aim(f"{tmp}/a.aim")
    ...     back.dtype.name, int(back.data[1, 2, 3]), np.allclose(back.spacing, 14.4e-6, rtol=1e-6)
    ('int16', 23, True)
    """
    path = _existing_file(path)
    with open(path, "rb") as fh:
        head = fh.read(4096)
        layout = _aim_layout(head, path)
        if layout["data_offset"] > len(head):
            fh.seek(0)
            head = fh.read(layout["data_offset"])
    if len(head) < layout["data_offset"]:
        raise _fail(path, f"is truncated inside the AIM header (needs {layout['data_offset']} bytes, "
                          f"has {len(head)})")
    kind, position, dim, element_mm = _aim_fields(layout)
    if kind in _AIM_UNSUPPORTED:
        raise _fail(path, f"AIM data type 0x{kind:08x} ({_AIM_UNSUPPORTED[kind]}) is not supported")
    if kind not in _AIM_TYPES:
        raise _fail(path, f"unknown AIM data type 0x{kind:08x}")
    dtype = np.dtype("<" + _AIM_TYPES[kind])
    shape = _checked_shape(tuple(int(n) for n in dim[::-1]), path)
    nbytes = int(np.prod(shape)) * dtype.itemsize
    if layout["data_size"] != nbytes:
        raise _fail(path, f"AIM data block is {layout['data_size']} bytes but dimensions {dim.tolist()} of "
                          f"{dtype.name} need {nbytes}")
    data = _mapped(path, dtype, shape, layout["data_offset"], mmap=mmap, exact=False)
    file_spacing = None if np.any(element_mm <= 0) else element_mm[::-1] * 1e-3
    file_origin = None if file_spacing is None else (position * element_mm)[::-1] * 1e-3
    return _volume(data, file_spacing if spacing is None else spacing,
                   file_origin if origin is None else origin, path)


def _aim_log(volume: CTVolume) -> bytes:
    nz, ny, nx = volume.shape
    extent_um = (volume.extent[::-1] * 1e6).tolist()
    lines = ["!", "! Processing Log", "!", "!" + "-" * 79,
             f"{'Created by':<30}foamgeo",
             f"{'Time':<30}{time.strftime('%d-%b-%Y %H:%M:%S').upper()}",
             f"{'Orig-ISQ-Dim-p':<30}{nx:>14d}{ny:>14d}{nz:>14d}",
             f"{'Orig-ISQ-Dim-um':<30}{extent_um[0]:>14.4f}{extent_um[1]:>14.4f}{extent_um[2]:>14.4f}",
             "!" + "-" * 79]
    return ("\n".join(lines) + "\n").encode("ascii")


def _aim_position(volume: CTVolume) -> np.ndarray:
    """The origin in whole voxels, (x, y, z); refused when it is not whole."""
    position = volume.origin / volume.spacing
    whole = np.round(position)
    if np.any(np.abs(position - whole) > 1e-6):
        raise ValueError(f"origin {volume.origin.tolist()} m is not a whole number of voxels "
                         f"(origin / spacing = {position.tolist()}): AIM stores the position in voxels")
    return whole.astype(np.int64)[::-1]


def _aim_struct(volume: CTVolume, version: str, code: int) -> bytes:
    dim = np.array(volume.shape[::-1], dtype=np.int64)
    position = _aim_position(volume)
    element_mm = volume.spacing[::-1] * 1e3
    if version == "030":
        element_nm = element_mm * 1e6
        if np.any(np.abs(element_nm - np.round(element_nm)) > 1e-3):
            raise ValueError(f"spacing {volume.spacing.tolist()} m is not a whole number of nanometres, "
                             "which AIM v030 stores; use version='020' (float mm)")
        vectors = np.zeros((8, 3), dtype="<i8")
        vectors[0], vectors[1], vectors[7] = position, dim, np.round(element_nm)
        return struct.pack("<4i", 24, 0, 0, code) + vectors.tobytes() + bytes(16)
    limit = np.iinfo(np.int32)
    if np.any(position < limit.min) or np.any(position > limit.max):
        raise ValueError(f"position {position.tolist()} does not fit AIM v020 int32: use version='030'")
    words = np.zeros(24, dtype="<i4")
    words[0:3], words[3:6] = position, dim
    elements = b"".join(_scanco_float_encode(float(v)) for v in element_mm)
    return struct.pack("<6i", 16, 0, 0, 0, 0, code) + words[:21].tobytes() + elements + bytes(20)


def write_aim(path, volume: CTVolume, *, version: Literal["020", "030"] = "020") -> None:
    """Write an uncompressed Scanco AIM file (module docstring: layout and limits).

    Parameters
    ----------
    path : str or Path
        Overwritten.
    volume : CTVolume
        int8, uint8, int16, uint16, int32 or float32 (stored little-endian); the origin
        must be a whole number of voxels (AIM stores the position in voxels).
    version : {"020", "030"}, default "020"
        v020: 32-bit block lengths (data < 2 GiB), element size as a Scanco float in mm;
        v030: 64-bit, element size in whole nanometres.

    Example
    -------
    >>> import tempfile, numpy as np
    >>> from foamgeo.ct import CTVolume
    >>> vol = CTVolume(np.zeros((2, 2, 2), np.uint8), spacing=(1.44e-5,) * 3, origin=(1.44e-5, 0, 0))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_aim(f"{tmp}/a.aim", vol, version="030")
    ...     np.allclose(read_aim(f"{tmp}/a.aim").origin, vol.origin, rtol=1e-9)
    True
    """
    if version not in ("020", "030"):
        raise ValueError(f"version must be '020' or '030', got {version!r}")
    code = _AIM_CODES.get(volume.dtype.newbyteorder("="))
    if code is None:
        raise ValueError(f"AIM holds int8, uint8, int16, uint16, int32 or float32, not {volume.dtype}")
    image = _aim_struct(volume, version, code)
    log = _aim_log(volume)
    nbytes = volume.data.nbytes
    if version == "030":
        head = _AIM030_MAGIC + struct.pack("<5q", 40, len(image), len(log), nbytes, 0)
    else:
        if 20 + len(image) + len(log) + nbytes > np.iinfo(np.int32).max:
            raise ValueError(f"{nbytes} bytes of data do not fit AIM v020 (32-bit): use version='030'")
        head = struct.pack("<5i", 20, len(image), len(log), nbytes, 0)
    with open(path, "wb") as fh:
        fh.write(head + image + log)
        _write_array(fh, volume.data, volume.dtype.newbyteorder("<"))
