"""Linear elasticity: uniaxial strain and stress references, scale, status, validation."""

import numpy as np
import pytest

from solvers.materials import linear_elastic as le

P = le.LinearElasticParams(young_modulus=70e9, poisson_ratio=0.33, density=2700.0)


def run(F, scale=None, status=None):
    n = F.shape[0]
    sigma = np.full((n, 3, 3), np.nan)
    status = np.zeros(n, np.int8) if status is None else status
    scale = np.ones(n) if scale is None else scale
    le.stress_all(F, P.initial_state(n), P.packed(), scale, sigma, status)
    return sigma, status


def test_uniaxial_strain_gives_p_wave_modulus_times_strain():
    eps = np.array([-1e-3, -1e-5, 1e-5, 1e-3])
    F = np.tile(np.eye(3), (eps.size, 1, 1))
    F[:, 0, 0] += eps
    eps = F[:, 0, 0] - 1.0  # the strain F actually holds (1 + eps rounds)
    sigma, status = run(F)
    lam, mu = P.lame_lambda, P.shear_modulus
    np.testing.assert_allclose(sigma[:, 0, 0], (lam + 2 * mu) * eps, rtol=1e-12)
    np.testing.assert_allclose(sigma[:, 1, 1], lam * eps, rtol=1e-12)
    np.testing.assert_allclose(sigma[:, 2, 2], lam * eps, rtol=1e-12)
    assert np.all(status == 0)


def test_uniaxial_stress_response():
    eps = np.array([-2e-3, 1e-4, 2e-3])
    nu = P.poisson_ratio
    F = np.zeros((eps.size, 3, 3))
    F[:, 0, 0] = 1 + eps
    F[:, 1, 1] = F[:, 2, 2] = 1 - nu * eps
    eps = F[:, 0, 0] - 1.0
    F[:, 1, 1] = F[:, 2, 2] = 1 - nu * eps
    sigma, _ = run(F)
    expected = np.zeros_like(sigma)
    expected[:, 0, 0] = P.young_modulus * eps
    np.testing.assert_allclose(sigma, expected, rtol=1e-12, atol=1e-12 * P.young_modulus * 2e-3)


def test_shear_and_symmetric_part_only():
    F = np.eye(3)[None].copy()
    F[0, 0, 1] = 2e-4  # simple shear: gamma = 2e-4, eps_01 = 1e-4
    sigma, _ = run(F)
    assert sigma[0, 0, 1] == pytest.approx(P.shear_modulus * 2e-4, rel=1e-12)
    assert sigma[0, 1, 0] == sigma[0, 0, 1]
    assert np.all(np.diag(sigma[0]) == 0.0)


def test_scale_multiplies_stress_exactly():
    rng = np.random.default_rng(1)
    n = 7
    F = np.eye(3) + 1e-3 * rng.standard_normal((n, 3, 3))
    scale = rng.uniform(0.01, 1.0, n)
    s1, _ = run(F)
    s2, _ = run(F, scale=scale)
    assert np.array_equal(s2, scale[:, None, None] * s1)


def test_inverted_and_failed_points_get_zero_stress():
    F = np.tile(np.eye(3), (3, 1, 1))
    F[0, 0, 0] = -0.1  # det < 0
    F[1, 0, 0] = 1.001
    status = np.array([0, 1, 0], np.int8)  # point 1 failed earlier
    sigma, status = run(F, status=status)
    assert status.tolist() == [2, 1, 0]
    assert np.all(sigma[:2] == 0.0)
    assert sigma[2, 0, 0] == 0.0 and sigma[2, 1, 1] == 0.0  # identity: zero stress


def test_wave_speed_and_state():
    c = np.sqrt((P.lame_lambda + 2 * P.shear_modulus) / P.density)
    assert P.wave_speed() == pytest.approx(c, rel=1e-15)
    assert P.young_modulus / P.bulk_modulus == pytest.approx(3 * (1 - 2 * P.poisson_ratio))
    assert P.initial_state(4).shape == (4, 0)


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"young_modulus": 0.0}, "young_modulus"),
        ({"young_modulus": np.inf}, "young_modulus"),
        ({"poisson_ratio": 0.5}, "poisson_ratio"),
        ({"poisson_ratio": -1.0}, "poisson_ratio"),
        ({"density": -1.0}, "density"),
        ({"density": float("nan")}, "density"),
        ({"density": "1000"}, "density"),
    ],
)
def test_params_validation_names_the_field(kw, name):
    args = {"young_modulus": 1e9, "poisson_ratio": 0.3, "density": 1000.0, **kw}
    with pytest.raises(ValueError, match=name):
        le.LinearElasticParams(**args)


def test_initial_state_refuses_bad_count():
    with pytest.raises(ValueError, match="n must"):
        P.initial_state(-1)
