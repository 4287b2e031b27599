"""Files other tools open: lattices as VTU line meshes for ParaView.

meshio does the writing; VTU (XML, binary, zlib) is what ParaView opens directly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .lattice import Lattice

__all__ = ["write_struts_vtu"]


def write_struts_vtu(path: str | Path, lattice: Lattice) -> Path:
    """Write the struts of `lattice` as a VTU of line cells, with lengths in mm.

    Struts that cross a periodic boundary are drawn to the image of their end node
    (:meth:`Lattice.unwrapped`), so the file shows straight struts, none wrapping.

    Parameters
    ----------
    path : str or Path
        Ends in ``.vtu``.
    lattice : Lattice

    Returns
    -------
    Path
        The file written. Cell data ``ligament_length_mm`` (float64); point coordinates in m.

    Example
    -------
    >>> import tempfile, foamgeo
    >>> p = write_struts_vtu(tempfile.mkdtemp() + "/k.vtu", foamgeo.kelvin(1e-3))
    >>> p.suffix
    '.vtu'
    """
    import meshio

    path = Path(path)
    if path.suffix != ".vtu":
        raise ValueError(f"path must end in .vtu, got {str(path)!r}")
    points, segments = lattice.unwrapped()
    lengths = np.linalg.norm(points[segments[:, 1]] - points[segments[:, 0]], axis=1)
    mesh = meshio.Mesh(
        points, [("line", segments)], cell_data={"ligament_length_mm": [lengths * 1e3]}
    )
    mesh.write(path, file_format="vtu")
    return path
