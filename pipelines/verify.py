"""``foamgeo verify``: the MPM verification suite, error against run time.

Runs each case of :mod:`solvers.mpm.verification` at several resolutions and writes, in
``out``:

- ``verification.csv`` and ``verification.json``: one row per run with ``case``,
  ``resolution``, ``error``, ``wall_seconds``, ``order`` (observed, against the previous
  resolution of the same case) and ``measure`` (what ``error`` is);
- ``error_vs_time.png``: log-log error against wall time, one line per case.

Cases (see docs/mpm.md):

- ``bar_vibration``: fixed-free bar, first mode, RMS velocity error (quadratic B-spline, APIC);
- ``neo_hookean_compression``: seed 002 section 3.1 piston test, relative traction error
  at the largest strain (90 %) against the analytic uniaxial-strain curve;
- ``sphere_collision``: two Neo-Hookean spheres, relative energy change over the
  collision (the momentum error, rounding-level, is in ``momentum_error``).

Examples
--------
>>> from pipelines.verify import SUITES
>>> sorted(SUITES["quick"])
['bar_vibration', 'neo_hookean_compression', 'sphere_collision']
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

__all__ = ["SUITES", "run_suite", "write_outputs"]

SUITES = {
    "quick": {"bar_vibration": (8, 12, 16, 24), "neo_hookean_compression": (8, 10, 12, 16),
              "sphere_collision": (6, 7, 8, 9)},
    "full": {"bar_vibration": (8, 16, 32, 64, 128), "neo_hookean_compression": (16, 32, 64, 128),
             "sphere_collision": (6, 8, 12, 16)},
}

MEASURES = {
    "bar_vibration": "RMS relative velocity error over one period",
    "neo_hookean_compression": "relative traction error at 90 % engineering strain (piston travel)",
    "sphere_collision": "|E_end - E_0| / E_0 (kinetic + stored elastic)",
}

COLUMNS = ("case", "resolution", "error", "wall_seconds", "order", "measure")


def _scalar_extras(row):
    keep = {}
    for k, v in row.items():
        if k in COLUMNS:
            continue
        if isinstance(v, bool | int | str) or v is None:
            keep[k] = v
        elif isinstance(v, float):
            keep[k] = v if math.isfinite(v) else None
        elif isinstance(v, dict) and all(isinstance(x, float) for x in v.values()):
            keep[k] = {str(a): b for a, b in v.items()}
    return keep


def run_suite(quick=False, *, log=print):
    """Run the verification cases and return the rows.

    Parameters
    ----------
    quick : bool
        Small resolutions (well under a minute on two cores, numba compilation included).
    log : callable
        Called with one line per run.

    Returns
    -------
    list of dict
        ``case``, ``resolution``, ``error``, ``wall_seconds``, ``order``, ``measure`` and the
        case's scalar extras (e.g. ``momentum_error``, ``errors`` per strain).
    """
    from solvers.materials import linear_elastic as le
    from solvers.mpm import verification as V

    suite = SUITES["quick" if quick else "full"]
    bar_par = le.LinearElasticParams(young_modulus=100.0, poisson_ratio=0.0, density=1.0)
    cases = {
        "bar_vibration": lambda n: {**V.bar_vibration(le, bar_par, n), "case": "bar_vibration",
                                    "resolution": n},
        "neo_hookean_compression": lambda n: V.neo_hookean_compression(n, strain_max=0.9),
        "sphere_collision": lambda n: V.sphere_collision(n),
    }
    rows = []
    for case, resolutions in suite.items():
        done = []
        for n in resolutions:
            r = cases[case](n)
            r["wall_seconds"] = float(r.pop("seconds", r.get("wall_seconds", float("nan"))))
            r["measure"] = MEASURES[case]
            done.append(r)
            V._observed_orders(done)
            log(f"{case:24s} resolution {n:4d}  error {r['error']:.3e}  order {r['order']:6.2f}  "
                f"{r['wall_seconds']:7.2f} s")
        rows += [{**{c: r[c] for c in COLUMNS}, **_scalar_extras(r)} for r in done]
    return rows


def write_outputs(rows, out):
    """Write ``verification.csv``, ``verification.json`` and ``error_vs_time.png`` into ``out``.

    Returns
    -------
    list of Path
        The three files.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    csv_path, json_path = out / "verification.csv", out / "verification.json"
    png_path = out / "error_vs_time.png"
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([r["case"], r["resolution"], f"{r['error']:.6e}", f"{r['wall_seconds']:.4f}",
                        "" if not math.isfinite(r["order"]) else f"{r['order']:.4f}", r["measure"]])
    clean = [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()}
             for r in rows]
    json_path.write_text(json.dumps(clean, indent=1))
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for case in dict.fromkeys(r["case"] for r in rows):
        sel = [r for r in rows if r["case"] == case and r["error"] > 0 and r["wall_seconds"] > 0]
        ax.loglog([r["wall_seconds"] for r in sel], [r["error"] for r in sel], "o-", label=case)
        for r in sel:
            ax.annotate(str(r["resolution"]), (r["wall_seconds"], r["error"]), fontsize=7,
                        textcoords="offset points", xytext=(3, 3))
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("error (see verification.csv: measure)")
    ax.set_title("MPM verification: error against run time")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
    return [csv_path, json_path, png_path]
