"""One constitutive library shared by MPM, SPH and FEM: EOS, strength, failure.

Each material is a module with a frozen ``<Name>Params`` dataclass (SI units; ``density``,
``STATE_SIZE``, ``packed()``, ``wave_speed()``, ``initial_state(n)``) and a numba kernel
``stress_all(F, state, params, scale, sigma, status)``. The solver picks the module once,
at orchestration level.

Modules
-------
linear_elastic
    Small-strain isotropic elasticity on ``sym(F) - I`` (verification cases).
neo_hookean
    Compressible Neo-Hookean of Simo & Hughes (seed 002), with the analytic
    uniaxial-strain traction.
j2_plasticity
    Finite-strain J2 plasticity, Hencky elasticity, linear isotropic hardening, strain
    damage and failure (seed 003).
"""

from . import j2_plasticity, linear_elastic, neo_hookean

__all__ = ["j2_plasticity", "linear_elastic", "neo_hookean"]
