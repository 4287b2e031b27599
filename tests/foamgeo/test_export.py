import meshio
import numpy as np
import pytest

import foamgeo
from foamgeo.export import write_struts_vtu


def test_struts_vtu_reads_back_with_the_strut_lengths(tmp_path):
    lat = foamgeo.weaire_phelan(2e-3).tiled(2, 1, 1)
    mesh = meshio.read(write_struts_vtu(tmp_path / "wp.vtu", lat))
    (lines,) = [c.data for c in mesh.cells if c.type == "line"]
    assert len(lines) == len(lat.struts)
    drawn = np.linalg.norm(mesh.points[lines[:, 1]] - mesh.points[lines[:, 0]], axis=1)
    # each strut drawn straight, with its true length (none wraps across the box)
    assert np.allclose(np.sort(drawn), np.sort(lat.ligament_lengths), rtol=1e-12)
    assert np.allclose(mesh.cell_data["ligament_length_mm"][0], drawn * 1e3, rtol=1e-12)


def test_struts_vtu_refuses_other_suffixes(tmp_path):
    with pytest.raises(ValueError, match="path must end in .vtu"):
        write_struts_vtu(tmp_path / "wp.vtk", foamgeo.kelvin())
