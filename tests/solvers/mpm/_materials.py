"""Pick the real material modules when :mod:`solvers.materials` has them, else the stand-ins."""

import _elastic_for_tests as _stub


def linear_elastic(density, youngs, poisson):
    """(module, params) of a linear elastic material."""
    try:
        from solvers.materials import linear_elastic as mod
    except ImportError:
        return _stub, _stub.LinearElasticParams(density=density, youngs=youngs, poisson=poisson)
    return mod, mod.LinearElasticParams(young_modulus=youngs, poisson_ratio=poisson, density=density)


def neo_hookean(density, bulk, shear):
    """(module, params) of a compressible Neo-Hookean material."""
    try:
        from solvers.materials import neo_hookean as mod
    except ImportError:
        lam = bulk - 2.0 * shear / 3.0
        nu = lam / (2.0 * (lam + shear))
        e = 2.0 * shear * (1.0 + nu)
        return _stub.neo_hookean, _stub.NeoHookeanParams(density=density, youngs=e, poisson=nu)
    return mod, mod.NeoHookeanParams(bulk_modulus=bulk, shear_modulus=shear, density=density)
