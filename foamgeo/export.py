"""Files other tools open: lattices as VTU line meshes for ParaView.

meshio does the writing; VTU (XML, binary, zlib) is what ParaView opens directly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .lattice import Lattice

__all__ = ["write_points_vtu", "write_struts_vtu", "write_voxels_vtk"]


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


def write_voxels_vtk(path: str | Path, voxels) -> Path:
    """Write a voxel mask as legacy-VTK structured points (cell data ``solid``, uint8).

    ParaView opens it directly. Voxel arrays are (z, y, x), which is exactly VTK's order
    for structured points (x varies fastest), so the mask is streamed as it lies.

    Example
    -------
    >>> import tempfile, numpy as np
    >>> from foamgeo.voxels import Voxels
    >>> v = Voxels(np.ones((2, 3, 4), bool), spacing=(1e-3, 1e-3, 1e-3))
    >>> write_voxels_vtk(tempfile.mkdtemp() + "/v.vtk", v).stat().st_size > 24
    True
    """
    path = Path(path)
    if path.suffix != ".vtk":
        raise ValueError(f"path must end in .vtk, got {str(path)!r}")
    nz, ny, nx = voxels.shape
    dz, dy, dx = (float(v) for v in voxels.spacing)
    z0, y0, x0 = (float(v) for v in voxels.origin)
    header = (
        "# vtk DataFile Version 3.0\nfoamgeo voxels (solid = 1)\nBINARY\n"
        "DATASET STRUCTURED_POINTS\n"
        f"DIMENSIONS {nx + 1} {ny + 1} {nz + 1}\nORIGIN {x0!r} {y0!r} {z0!r}\n"
        f"SPACING {dx!r} {dy!r} {dz!r}\nCELL_DATA {nx * ny * nz}\n"
        "SCALARS solid unsigned_char 1\nLOOKUP_TABLE default\n"
    )
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        for layer in voxels.mask:  # one z-layer at a time: no copy of the whole mask
            f.write(np.ascontiguousarray(layer, dtype=np.uint8).tobytes())
        f.write(b"\n")
    return path


def write_points_vtu(path: str | Path, points) -> Path:
    """Write material points as a VTU of vertices with volume (mm^3), mass (mg), material.

    Example
    -------
    >>> import tempfile, numpy as np
    >>> from foamgeo.points import MaterialPoints
    >>> p = MaterialPoints(np.zeros((1, 3)), np.ones(1), np.ones(1), np.zeros(1, np.int32))
    >>> write_points_vtu(tempfile.mkdtemp() + "/p.vtu", p).suffix
    '.vtu'
    """
    import meshio

    path = Path(path)
    if path.suffix != ".vtu":
        raise ValueError(f"path must end in .vtu, got {str(path)!r}")
    n = len(points.x)
    mesh = meshio.Mesh(
        np.asarray(points.x), [("vertex", np.arange(n, dtype=np.int64)[:, None])],
        point_data={"volume_mm3": np.asarray(points.volume) * 1e9,
                    "mass_mg": np.asarray(points.mass) * 1e6,
                    "material": np.asarray(points.material),
                    "modulus_scale": np.asarray(points.scale)},
    )
    mesh.write(path, file_format="vtu")
    return path
