"""µ-CT preprocessing: read scans, threshold, clean, crop RVEs, RVE-size studies, phantoms.

A scan is a :class:`CTVolume`: grayscale data indexed ``(z, y, x)`` in its own dtype
(never rescaled silently), spacing and origin in the same order, in metres.
"""

from .volume import SUPPORTED_DTYPES, CTVolume

__all__ = ["SUPPORTED_DTYPES", "CTVolume"]
