"""Neo-Hookean uniaxial-strain piston compression (seed 002, section 3.1).

Measured (quadratic B-spline, APIC, 2x2x2 points per cell, piston at 3 % of c0, ramp over
two wave round trips, trailing one-round-trip average): relative traction error at 90 %
strain 0.65, 0.46, 0.30, 0.16, 0.077 for 8, 16, 32, 64, 128 cells over the height (seed
002: ~0.05 at 100 cells). At 30 % strain: 0.26, 0.15, 0.046, 0.002 for 8..64 cells.
"""

from solvers.mpm.verification import neo_hookean_compression_study


def test_traction_error_at_30_percent_decreases_with_resolution():
    rows = neo_hookean_compression_study((8, 16, 32), strain_max=0.3)
    errs = [r["errors"][0.3] for r in rows]
    print(errs, [r["wall_seconds"] for r in rows])
    assert all(r["failure"] is None for r in rows)
    assert errs[2] < errs[1] < errs[0]
    assert errs[-1] < 0.07, errs           # measured 0.046 at 32 cells
    assert all(r["signed"][0.3] < 0 for r in rows)  # the plate lag under-compresses
    assert rows[-1]["order"] > 1.0, rows[-1]["order"]
