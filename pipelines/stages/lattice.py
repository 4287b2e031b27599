"""Stage ``lattice``: a periodic Kelvin or Weaire-Phelan strut lattice, tiled and scaled."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, PositiveInt, model_validator

from ..artefact import Artefact
from ..registry import Params, stage
from ..scratch import scratch_dir
from ..units import Length


class LatticeParams(Params):
    """``[lattice]``: which foam, how many cubic periods, and one size (exactly one of
    ``cell_size``, ``ppi`` or ``ligament_length``)."""

    kind: Literal["kelvin", "weaire_phelan"] = "weaire_phelan"
    cells: tuple[PositiveInt, PositiveInt, PositiveInt] = (1, 1, 1)
    cell_size: Length | None = None
    ppi: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    ligament_length: Length | None = None

    @model_validator(mode="after")
    def _one_size(self) -> LatticeParams:
        given = [n for n in ("cell_size", "ppi", "ligament_length") if getattr(self, n) is not None]
        if len(given) != 1:
            raise ValueError(
                "give exactly one of cell_size, ppi or ligament_length"
                + (f" (got {', '.join(given)})" if given else "")
            )
        return self


def build_lattice(params: LatticeParams):
    import foamgeo

    builder = {"kelvin": foamgeo.kelvin, "weaire_phelan": foamgeo.weaire_phelan}[params.kind]
    if params.ppi is not None:
        size = foamgeo.cell_size_from_ppi(params.ppi, kind=params.kind)
    else:
        size = params.cell_size or 1.0
    lattice = builder(size).tiled(*params.cells)
    if params.ligament_length is not None:
        lattice = lattice.with_mean_ligament_length(params.ligament_length)
    return lattice


@stage("lattice", version=1, params=LatticeParams)
def lattice(params: LatticeParams) -> Artefact:
    """Periodic strut lattice (nodes, struts, image shifts, box); ``lattice.vtu`` for ParaView."""
    from foamgeo.export import write_struts_vtu

    lat = build_lattice(params)
    vtu = write_struts_vtu(scratch_dir() / "lattice.vtu", lat)
    figures = {
        "kind": params.kind,
        "nodes": int(len(lat.nodes)),
        "struts": int(len(lat.struts)),
        "box_mm": [float(x) * 1e3 for x in lat.box],
    }
    return Artefact(arrays=lat.as_arrays(), figures=figures, files={"lattice.vtu": vtu})
