"""The material modules the MPM tests use, as (module, params) pairs."""

from solvers.materials import linear_elastic as _linear_elastic
from solvers.materials import neo_hookean as _neo_hookean


def linear_elastic(density, youngs, poisson):
    """(module, params) of a linear elastic material."""
    params = _linear_elastic.LinearElasticParams(young_modulus=youngs, poisson_ratio=poisson,
                                                 density=density)
    return _linear_elastic, params


def neo_hookean(density, bulk, shear):
    """(module, params) of a compressible Neo-Hookean material."""
    params = _neo_hookean.NeoHookeanParams(bulk_modulus=bulk, shear_modulus=shear, density=density)
    return _neo_hookean, params
