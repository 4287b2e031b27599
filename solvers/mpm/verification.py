"""MPM verification: axial vibration of a fixed-free elastic bar.

The first mode of a bar of length ``L``, fixed at x = 0 and free at x = L::

    v(x, t) = v0 cos(w t) sin(b x),   b = pi / (2 L),   w = b c,   c = sqrt(M / rho)

is run in 3D as a bar one cell thick with symmetry planes on the four lateral faces, so
the motion is uniaxial strain and ``M`` is the P-wave modulus (Poisson ratio 0 makes it
Young's modulus). The material is supplied by the caller (any module with the shared
material interface whose wave speed is the P-wave speed); ``c`` is read from
``material_params.wave_speed()``.

The error is the RMS over points and over the output times of one period of
``(v_x - v_exact(X_p, t - dt/2)) / v0`` with ``X_p`` the initial position: the USL update
is symplectic Euler, whose velocities are second order at the half step (leapfrog).

Examples
--------
``bar_vibration_study(material, params)`` returns one row per resolution with ``n_cells``,
``error``, ``seconds`` and the observed ``order`` against the previous row.
"""

import math
import time

import numpy as np

from .run import MPMProblem, grid_for_box, lattice_points, run


def bar_vibration(material, material_params, n_cells, *, length=1.0, shape_function="quadratic",
                  transfer="apic", amplitude=1e-6, periods=1.0, samples=20, per_axis=2, dt_safety=0.3):
    """Run the fixed-free bar at one resolution and measure the velocity error.

    Parameters
    ----------
    material, material_params : module, dataclass
        Elastic material with Poisson ratio 0 (or any whose ``wave_speed`` is the P-wave speed).
    n_cells : int
        Cells along the bar.
    length : float
        Bar length L (m).
    shape_function, transfer : str
        As in :class:`~solvers.mpm.run.MPMProblem`.
    amplitude : float
        ``v0`` as a fraction of the wave speed (small: the analytic solution is linear).
    periods : float
        Simulated time in periods of the first mode.
    samples : int
        Output times per period at which the error is sampled.
    per_axis : int
        Points per cell along each axis.
    dt_safety : float
        Time step factor ``k``.

    Returns
    -------
    dict
        ``n_cells``, ``dx`` (m), ``error`` (RMS relative velocity error), ``max_error``,
        ``seconds`` (wall time of the run), ``steps``, ``points``.
    """
    dx = length / n_cells
    x, vol = lattice_points((0.0, 0.0, 0.0), (length, dx, dx), dx, per_axis)
    rho = float(material_params.density)
    c = float(material_params.wave_speed())
    b = math.pi / (2.0 * length)
    w = b * c
    v0 = amplitude * c
    X = x[:, 0].copy()
    vel = np.zeros_like(x)
    vel[:, 0] = v0 * np.sin(b * X)
    t_end = periods * 2.0 * math.pi / w
    errs = []

    def sample(t, st):
        # USL = symplectic Euler: velocities are staggered half a step behind positions
        exact = v0 * math.cos(w * (t - 0.5 * st.dt)) * np.sin(b * X)
        errs.append(np.sqrt(np.mean((st.v[:, 0] - exact) ** 2)) / v0)

    prob = MPMProblem(
        x=x, volume=vol, mass=vol * rho, material=material, material_params=material_params,
        grid=grid_for_box((0.0, 0.0, 0.0), (length + 3 * dx, dx, dx), dx, shape_function),
        end_time=t_end, velocity=vel,
        faces=(("fixed", "free"), ("symmetry", "symmetry"), ("symmetry", "symmetry")),
        shape_function=shape_function, transfer=transfer, points_per_cell=float(per_axis**3),
        dt_safety=dt_safety, output_interval=t_end / (samples * periods),
    )
    t0 = time.perf_counter()
    res = run(prob, progress=sample)
    sec = time.perf_counter() - t0
    e = np.asarray(errs[1:])
    return {"n_cells": n_cells, "dx": dx, "error": float(np.sqrt(np.mean(e**2))), "max_error": float(e.max()),
            "seconds": sec, "steps": res.steps, "points": len(x)}


def bar_vibration_study(material, material_params, resolutions=(8, 16, 32, 64), **kwargs):
    """:func:`bar_vibration` at several resolutions with the observed order of convergence.

    Returns
    -------
    list of dict
        Rows of :func:`bar_vibration` plus ``order`` = log2-ratio of successive errors
        (``nan`` for the first row).
    """
    rows = []
    for n in resolutions:
        r = bar_vibration(material, material_params, n, **kwargs)
        if rows:
            prev = rows[-1]
            r["order"] = math.log(prev["error"] / r["error"]) / math.log(n / prev["n_cells"])
        else:
            r["order"] = float("nan")
        rows.append(r)
    return rows
