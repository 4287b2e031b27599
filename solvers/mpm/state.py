"""Struct-of-arrays state, grid and preallocated workspace of the MPM solver.

Examples
--------
>>> import numpy as np
>>> g = GridSpec(origin=(0.0, 0.0, 0.0), dx=0.1, shape=(5, 4, 4))
>>> g.n_nodes, g.node_position((1, 2, 3)).round(3).tolist()
(80, [0.1, 0.2, 0.3])
"""

from dataclasses import dataclass, field

import numba
import numpy as np


@dataclass(frozen=True)
class GridSpec:
    """Uniform cubic grid: node ``(i, j, k)`` sits at ``origin + dx * (i, j, k)``.

    Parameters
    ----------
    origin : (3,) float
        Position of node (0, 0, 0) (m).
    dx : float
        Cell size (m).
    shape : (3,) int
        Nodes per axis ``(nx, ny, nz)``. The physical faces sit ``ghost`` nodes in from
        the ends (``ghost`` = 0 for linear, 1 for uGIMP and B-splines) so every stencil
        stays inside; see :func:`solvers.mpm.run.grid_for_box`.
    """

    origin: tuple
    dx: float
    shape: tuple

    @property
    def n_nodes(self):
        nx, ny, nz = self.shape
        return int(nx * ny * nz)

    def node_position(self, ijk):
        return np.asarray(self.origin, float) + self.dx * np.asarray(ijk, float)


@dataclass
class MPMState:
    """Particle and grid state, struct of arrays (all float64 unless noted).

    Attributes
    ----------
    x, v : (n, 3)
        Position (m), velocity (m/s).
    C : (n, 3, 3)
        APIC affine matrix (1/s); the velocity gradient for linear/uGIMP.
    F : (n, 3, 3)
        Deformation gradient.
    mass, volume0, scale : (n,)
        Mass (kg), reference volume (m^3), material stiffness scale.
    sigma : (n, 3, 3)
        Cauchy stress (Pa).
    status : (n,) int8
        Material status: 0 ok, 1 failed, 2 inverted.
    mat_state : (n, k)
        Material internal variables.
    grid_mass : (N,)
        Node mass (kg) of the last step; ``N = nx * ny * nz``, node ``(i, j, k)`` at
        ``(i * ny + j) * nz + k``.
    grid_v_old, grid_v : (N, 3)
        Node velocity before / after the last grid update (m/s).
    time : float
        Current time (s).
    dt : float
        Last time step (s). Particle velocities of the USL (symplectic Euler) update are
        second-order accurate at ``time - dt / 2`` (leapfrog staggering).
    """

    x: np.ndarray
    v: np.ndarray
    C: np.ndarray
    F: np.ndarray
    mass: np.ndarray
    volume0: np.ndarray
    scale: np.ndarray
    sigma: np.ndarray
    status: np.ndarray
    mat_state: np.ndarray
    grid_mass: np.ndarray
    grid_v_old: np.ndarray
    grid_v: np.ndarray
    time: float = 0.0
    dt: float = 0.0

    @property
    def n(self):
        return self.x.shape[0]

    def volume(self):
        """Current volumes ``volume0 * det F`` (m^3), shape (n,)."""
        return self.volume0 * np.linalg.det(self.F)


@dataclass
class Workspace:
    """Work arrays allocated once per run (nothing is allocated inside a step).

    Attributes
    ----------
    local : (T, N, 8)
        Per-thread grid copies (mass, momentum, force, pad), ``T`` = numba's maximum threads.
    wbuf : (T, 2, 3, 4)
        Per-thread shape-function scratch.
    out : (T, 4)
        Per-thread G2P reductions.
    react : (T, q, 3)
        Per-thread plate reactions.
    """

    local: np.ndarray
    wbuf: np.ndarray
    out: np.ndarray
    react: np.ndarray
    max_threads: int = field(default=0)

    @classmethod
    def allocate(cls, n_nodes, n_plates, max_threads=None):
        t = int(max_threads or numba.config.NUMBA_NUM_THREADS)
        return cls(
            local=np.zeros((t, n_nodes, 8)),
            wbuf=np.zeros((t, 2, 3, 4)),
            out=np.zeros((t, 4)),
            react=np.zeros((t, n_plates, 3)),
            max_threads=t,
        )
