"""foamgeo: foam microstructures as simulation models.

Geometry and images only: lattices, randomisation, solids, voxels, µ-CT, RVEs, material
points and gmsh skins. It knows nothing of the solvers or the pipelines.

Example
-------
>>> import foamgeo
>>> wp = foamgeo.weaire_phelan(1e-3).tiled(2, 2, 2)
>>> wp.nodes.shape
(368, 3)
"""

from .lattice import Lattice
from .unit_cells import cell_size_from_ppi, kelvin, weaire_phelan

__all__ = ["Lattice", "cell_size_from_ppi", "kelvin", "weaire_phelan"]
__version__ = "0.1.0"
