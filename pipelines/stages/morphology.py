"""Stage ``morphology``: the figures a foam is described by, and a ligament histogram."""

from __future__ import annotations

import io
from typing import Annotated

from pydantic import Field

from ..artefact import Artefact
from ..registry import Params, stage

INCH = 25.4e-3


class MorphologyParams(Params):
    """``[morphology]``: how the ligament-length histogram is drawn."""

    bins: Annotated[int, Field(ge=2, le=500)] = 30


def _histogram_png(lengths_mm, bins: int, title: str) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5), dpi=120)
    lo, hi = float(lengths_mm.min()), float(lengths_mm.max())
    if hi - lo <= 1e-9 * hi:  # all struts alike (Kelvin): give the bars a visible width
        lo, hi = 0.95 * lo, 1.05 * hi
    ax.hist(lengths_mm, bins=bins, range=(lo, hi), color="#4c72b0", edgecolor="white")
    ax.set_xlabel("ligament length (mm)")
    ax.set_ylabel("struts")
    ax.set_title(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})  # no version: same bytes
    plt.close(fig)
    return buf.getvalue()


@stage("morphology", version=1, params=MorphologyParams, inputs=("lattice",))
def morphology(params: MorphologyParams, lattice: Artefact) -> Artefact:
    """Cell count, ligament-length statistics, node degree; ``ligament_lengths.png``."""
    import numpy as np

    from foamgeo import Lattice

    lat = Lattice.from_arrays(dict(lattice.arrays))
    lengths = np.asarray(lat.ligament_lengths)
    degree = np.asarray(lat.node_degree)
    volume = float(np.prod(lat.box))
    cells = int(lat.n_cells) if lat.n_cells is not None else None
    figures = {
        "nodes": int(len(lat.nodes)),
        "struts": int(len(lat.struts)),
        "cells": cells,
        "box_mm": [float(x) * 1e3 for x in lat.box],
        "mean_cell_volume_mm3": volume / cells * 1e9 if cells else None,
        "ligament_length_mean_mm": float(lengths.mean()) * 1e3,
        "ligament_length_std_mm": float(lengths.std()) * 1e3,
        "ligament_length_min_mm": float(lengths.min()) * 1e3,
        "ligament_length_max_mm": float(lengths.max()) * 1e3,
        "node_degree_min": int(degree.min()),
        "node_degree_max": int(degree.max()),
        "strut_length_total_per_volume_per_mm2": float(lengths.sum() / volume) * 1e-6,
    }
    kind = lattice.figures.get("kind", "lattice")
    png = _histogram_png(lengths * 1e3, params.bins, f"{kind}: {len(lengths)} struts")
    return Artefact(figures=figures, files={"ligament_lengths.png": png})
