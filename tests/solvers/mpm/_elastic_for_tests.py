"""Tiny materials with the shared material interface, for the MPM tests only.

Stand-ins until :mod:`solvers.materials` provides ``linear_elastic`` and ``neo_hookean``.
Both follow the interface: a params dataclass (``density``, ``packed()``, ``wave_speed()``,
``STATE_SIZE``, ``initial_state(n)``) and ``stress_all(F, state, params, scale, sigma, status)``.

Examples
--------
>>> import numpy as np
>>> p = LinearElasticParams(density=1000.0, youngs=1e9, poisson=0.0)
>>> F = np.tile(np.eye(3), (2, 1, 1)); F[:, 0, 0] = 1.001
>>> sigma = np.zeros((2, 3, 3)); status = np.zeros(2, np.int8)
>>> stress_all(F, p.initial_state(2), p.packed(), np.ones(2), sigma, status)
>>> round(float(sigma[0, 0, 0]) / 1e6, 6), int(status[0])
(1.0, 0)
"""

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
from numba import njit, prange

STATE_SIZE = 0


@dataclass(frozen=True)
class LinearElasticParams:
    """Small-strain isotropic elasticity: density kg/m^3, Young's modulus Pa, Poisson ratio."""

    density: float
    youngs: float
    poisson: float
    STATE_SIZE: int = 0

    def lame(self):
        E, nu = self.youngs, self.poisson
        return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))

    def packed(self):
        lam, mu = self.lame()
        return np.array([lam, mu], dtype=np.float64)

    def wave_speed(self):
        lam, mu = self.lame()
        return float(np.sqrt((lam + 2 * mu) / self.density))

    def initial_state(self, n):
        return np.zeros((n, 0), dtype=np.float64)


@dataclass(frozen=True)
class NeoHookeanParams(LinearElasticParams):
    """Compressible Neo-Hookean: sigma = mu/J (F F^T - I) + lam ln(J)/J I."""


def initial_state(n):
    return np.zeros((n, 0), dtype=np.float64)


@njit(parallel=True, cache=True)
def stress_all(F, state, params, scale, sigma, status):
    """Small-strain linear elastic Cauchy stress (Pa), eps = sym(F) - I; status 2 if det F <= 0."""
    lam, mu = params[0], params[1]
    for p in prange(F.shape[0]):
        f = F[p]
        J = (f[0, 0] * (f[1, 1] * f[2, 2] - f[1, 2] * f[2, 1])
             - f[0, 1] * (f[1, 0] * f[2, 2] - f[1, 2] * f[2, 0])
             + f[0, 2] * (f[1, 0] * f[2, 1] - f[1, 1] * f[2, 0]))
        if J <= 0.0:
            status[p] = 2
        s = scale[p]
        tr = f[0, 0] + f[1, 1] + f[2, 2] - 3.0
        for i in range(3):
            for j in range(3):
                e = 0.5 * (f[i, j] + f[j, i]) - (1.0 if i == j else 0.0)
                sigma[p, i, j] = s * (2.0 * mu * e + (lam * tr if i == j else 0.0))


@njit(parallel=True, cache=True)
def stress_all_neo_hookean(F, state, params, scale, sigma, status):
    """Compressible Neo-Hookean Cauchy stress (Pa); status 2 if det F <= 0."""
    lam, mu = params[0], params[1]
    for p in prange(F.shape[0]):
        f = F[p]
        J = (f[0, 0] * (f[1, 1] * f[2, 2] - f[1, 2] * f[2, 1])
             - f[0, 1] * (f[1, 0] * f[2, 2] - f[1, 2] * f[2, 0])
             + f[0, 2] * (f[1, 0] * f[2, 1] - f[1, 1] * f[2, 0]))
        if J <= 0.0:
            status[p] = 2
            for i in range(3):
                for j in range(3):
                    sigma[p, i, j] = 0.0
            continue
        s = scale[p]
        pres = lam * np.log(J) / J
        for i in range(3):
            for j in range(3):
                b = f[i, 0] * f[j, 0] + f[i, 1] * f[j, 1] + f[i, 2] * f[j, 2]
                sigma[p, i, j] = s * (mu / J * (b - (1.0 if i == j else 0.0)) + (pres if i == j else 0.0))


#: Module-like namespace for the Neo-Hookean stand-in (same interface as a material module).
neo_hookean = SimpleNamespace(
    Params=NeoHookeanParams, STATE_SIZE=0, initial_state=initial_state, stress_all=stress_all_neo_hookean
)
