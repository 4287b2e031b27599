"""µ-CT preprocessing: read scans, threshold, clean, crop RVEs, RVE-size studies, phantoms.

A scan is a :class:`CTVolume`: grayscale data indexed ``(z, y, x)`` in its own dtype
(never rescaled silently), spacing and origin in the same order, in metres.

Example
-------
>>> import numpy as np
>>> from foamgeo.ct import CTVolume, threshold
>>> data = np.zeros((8, 8, 8), np.uint16)
>>> data[2:6, 2:6, 2:6] = 3000
>>> solid, report = threshold(CTVolume(data, spacing=(14.4e-6,) * 3), "otsu")
>>> round(report.porosity, 4)
0.875
"""

from .io import read_scan
from .phantom import PhantomTruth, phantom_scan
from .rve import RVEStudy, mean_cell_size, mean_chord_length, rve_points, rve_study

# (the cube cropper stays foamgeo.ct.rve.rve: exporting it here would hide the module)
from .segment import CleaningReport, ThresholdReport, cleaned, density_map, modulus_scale, threshold
from .volume import SUPPORTED_DTYPES, CTVolume

__all__ = [
    "SUPPORTED_DTYPES",
    "CTVolume",
    "CleaningReport",
    "PhantomTruth",
    "RVEStudy",
    "ThresholdReport",
    "cleaned",
    "density_map",
    "mean_cell_size",
    "mean_chord_length",
    "modulus_scale",
    "phantom_scan",
    "read_scan",
    "rve_points",
    "rve_study",
    "threshold",
]
