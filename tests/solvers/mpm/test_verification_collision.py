"""Two Neo-Hookean spheres colliding through the grid (single velocity field contact).

Measured (quadratic B-spline, 2x2x2 points per cell, v = 0.02 c0 and 0.01 c0, four Hertz
contact times): total momentum conserved to ~3e-14 relative; APIC loses 56 %, 55 %, 44 %,
40 % of the energy at 6, 7, 8, 10 cells per diameter (FLIP 0.99: 19 % at 8 cells).
"""

from solvers.mpm.verification import sphere_collision

MOMENTUM_TOL = 1e-12   # rounding level
ENERGY_TOL = 0.6       # measured APIC loss 0.56 at 6 cells, 0.44 at 8: NOT near-elastic


def test_momentum_conserved_to_rounding_and_energy_within_tolerance():
    r = sphere_collision(6)
    print(r["momentum_error"], r["energy_change"], r["restitution"])
    assert r["momentum_error"] < MOMENTUM_TOL
    assert r["separated"]
    assert r["energy_change"] < 1e-3          # never gains energy
    assert abs(r["energy_change"]) < ENERGY_TOL
