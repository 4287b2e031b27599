"""Stage ``scan``: a µ-CT volume, read from a file or made as a phantom from the foam.

With ``path`` the scan is read (TIFF stack or multi-page TIFF, NumPy, raw with a JSON
sidecar or the options below, NRRD, Scanco AIM) and kept in its dtype. The file's size,
modification time and a digest of its first and last MiB are part of the cache key, so an
edited scan is read again. Without ``path`` a phantom is made from the ``randomise``
stage's foam: partial-volume grayscale, blur, noise and an offset, with its true porosity
reported (:mod:`foamgeo.ct.phantom`).
"""

from __future__ import annotations

import hashlib
import os
from typing import Annotated, Literal

from pydantic import Field, NonNegativeInt, PositiveInt, model_validator

from ..artefact import Artefact
from ..registry import Params, stage
from ..units import Length


def fingerprint(path: str) -> str:
    """Size, mtime and a digest of the ends of a file (or of every file in a folder)."""
    files = sorted(os.path.join(path, f) for f in os.listdir(path)) if os.path.isdir(path) else [path]
    digest = hashlib.sha256()
    for f in files:
        st = os.stat(f)
        digest.update(f"{os.path.basename(f)}:{st.st_size}:{st.st_mtime_ns}".encode())
        with open(f, "rb") as fh:
            digest.update(fh.read(1 << 20))
            if st.st_size > 2 << 20:
                fh.seek(-(1 << 20), os.SEEK_END)
                digest.update(fh.read())
    return digest.hexdigest()[:32]


class ScanParams(Params):
    """``[scan]``: a file to read, or (no path) a phantom of the foam."""

    path: str | None = None
    # raw files without a sidecar
    shape: tuple[PositiveInt, PositiveInt, PositiveInt] | None = None
    dtype: str | None = None
    byte_order: Literal["little", "big"] | None = None
    spacing: tuple[Length, Length, Length] | None = None
    header_bytes: NonNegativeInt | None = None
    # phantom
    voxel_size: Length = 14.4e-6  # seed 003's scanner
    supersample: Annotated[int, Field(ge=1, le=8)] = 3
    blur_sigma: Annotated[float, Field(ge=0.0, le=10.0)] = 1.0
    # gray levels in the scan's units; defaults 10 % (void), 60 % (solid contrast) and 2.5 %
    # (noise) of full scale
    noise_sigma: Annotated[float, Field(ge=0.0)] | None = None
    offset: float | None = None
    solid_level: Annotated[float, Field(gt=0.0)] | None = None
    phantom_dtype: Literal["uint8", "uint16", "int16", "float32"] = "uint16"
    phantom_full_scale: Annotated[float, Field(gt=0.0)] | None = 4095.0  # 12-bit, as seed 003
    rng: NonNegativeInt = 0
    #: filled in from the file when the scene is read: an edited scan gets a new key
    file_fingerprint: str | None = None

    @model_validator(mode="after")
    def _fingerprint_the_file(self) -> ScanParams:
        if self.path is None:
            return self
        if not os.path.exists(self.path):
            raise ValueError(f"no scan at {self.path!r}")
        object.__setattr__(self, "file_fingerprint", fingerprint(self.path))
        return self


def _scan_inputs(scene) -> tuple[str, ...]:
    return () if scene.params("scan").path is not None else ("randomise",)


@stage("scan", version=1, params=ScanParams, inputs=_scan_inputs)
def scan(params: ScanParams, *foam: Artefact) -> Artefact:
    """The scan volume (z, y, x) in its dtype; a phantom reports its true porosity."""
    import numpy as np

    figures: dict = {}
    if params.path is not None:
        from foamgeo.ct.io import read_scan

        vol = read_scan(params.path, shape=params.shape, dtype=params.dtype,
                        byte_order=params.byte_order, spacing=params.spacing,
                        header_bytes=params.header_bytes)
        figures["source"] = os.path.abspath(params.path)
    else:
        from foamgeo import Lattice
        from foamgeo.ct.phantom import phantom_scan

        (art,) = foam
        lat = Lattice.from_arrays(dict(art.arrays))
        vol, truth = phantom_scan(
            lat, region=np.asarray(art.arrays["region"]), voxel_size=params.voxel_size,
            supersample=params.supersample, blur_sigma=params.blur_sigma,
            noise_sigma=params.noise_sigma, offset=params.offset, solid_level=params.solid_level,
            dtype=params.phantom_dtype, full_scale=params.phantom_full_scale, rng=params.rng)
        figures |= {"source": "phantom", "true_porosity": truth.porosity,
                    "phantom_full_scale": params.phantom_full_scale}
    figures |= {"shape_zyx": list(vol.shape), "dtype": vol.dtype.name,
                "spacing_um_zyx": (vol.spacing * 1e6).tolist(),
                "min": float(np.min(vol.data)), "max": float(np.max(vol.data))}
    arrays = {"data": vol.data, "spacing": vol.spacing, "origin": vol.origin}
    return Artefact(arrays=arrays, figures=figures)
