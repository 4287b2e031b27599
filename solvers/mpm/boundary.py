"""Boundary conditions on the MPM grid: face planes and rigid plates (pistons).

Faces: ``"free"``, ``"fixed"`` (zero velocity) or ``"symmetry"`` (zero normal velocity),
per axis and side, applied to every node on or outside the face. Periodic faces are not
implemented.

Examples
--------
>>> p = RigidPlate(axis=2, position=0.0, side=1, velocity=20.0, t_ramp=10e-6)
>>> p.velocity_at(5e-6), p.velocity_at(1.0)
(10.0, 20.0)
>>> round(p.position_at(10e-6) * 1e6, 9)  # 0.5 * 20 m/s * 10 us, in um
100.0
"""

from dataclasses import dataclass

import numpy as np

from ._kernels import FIXED, FREE, FRICTIONLESS, NO_SLIP, SYMMETRY

FACE_MODES = {"free": FREE, "fixed": FIXED, "symmetry": SYMMETRY}
PLATE_MODES = {"no_slip": NO_SLIP, "frictionless": FRICTIONLESS}


@dataclass(frozen=True)
class RigidPlate:
    """Axis-aligned rigid plate moving along its normal with a ramped velocity.

    Parameters
    ----------
    axis : int
        Normal axis (0, 1, 2).
    position : float
        Plate coordinate along ``axis`` at t = 0 (m).
    side : int
        +1: the material lies on the + side (nodes with coordinate <= plate position are
        behind/at the plate); -1: the material lies on the - side.
    velocity : float
        Final plate velocity along ``axis`` (m/s; positive pushes along +axis).
    t_ramp : float
        Linear ramp from 0 to ``velocity`` over ``t_ramp`` seconds (0: a step).
    mode : str
        ``"no_slip"`` (nodes take the plate velocity) or ``"frictionless"`` (only the
        normal component is set). The plate is bonded: it also pulls.
    """

    axis: int
    position: float
    side: int = 1
    velocity: float = 0.0
    t_ramp: float = 0.0
    mode: str = "no_slip"

    def velocity_at(self, t):
        if self.t_ramp > 0.0 and t < self.t_ramp:
            return self.velocity * t / self.t_ramp
        return self.velocity

    def position_at(self, t):
        tr = self.t_ramp
        if tr > 0.0 and t < tr:
            return self.position + 0.5 * self.velocity * t * t / tr
        return self.position + self.velocity * (t - 0.5 * tr)


def pack_faces(faces):
    """``faces`` ((lo, hi) names per axis) -> (3, 2) int64 codes."""
    out = np.zeros((3, 2), dtype=np.int64)
    for a, pair in enumerate(faces):
        for s, name in enumerate(pair):
            if name not in FACE_MODES:
                raise ValueError(f"face condition {name!r} on axis {a}: use one of {sorted(FACE_MODES)}")
            out[a, s] = FACE_MODES[name]
    return out


def pack_plates(plates):
    """Static plate arrays: axis, side, mode (int64, (q,))."""
    axis = np.array([p.axis for p in plates], dtype=np.int64)
    side = np.array([1 if p.side > 0 else -1 for p in plates], dtype=np.int64)
    for p in plates:
        if p.mode not in PLATE_MODES:
            raise ValueError(f"plate mode {p.mode!r}: use one of {sorted(PLATE_MODES)}")
        if p.axis not in (0, 1, 2):
            raise ValueError(f"plate axis {p.axis}: use 0, 1 or 2")
    mode = np.array([PLATE_MODES[p.mode] for p in plates], dtype=np.int64)
    return axis, side, mode
