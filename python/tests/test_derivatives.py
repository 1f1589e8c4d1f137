"""spring_gradient / spring_hessian: the course's published test vector (as in
tests/derivatives.rs: k = 3.1416e3, l = 0.05, xi = (0.0062, −0.0420), xj = (0.0500,
−0.0661), values rounded to 4 significant digits) and central finite differences."""

import numpy as np
import pytest

import springnet as sn


def test_the_seed_test_vector():
    xi, xj, l, k = np.array([0.0062, -0.0420]), np.array([0.0500, -0.0661]), 0.05, 3.1416e3
    g = sn.spring_gradient(xi, xj, l, k)
    assert g.shape == (4,)
    np.testing.assert_allclose(g, [0.4129, -0.2272, -0.4129, 0.2272], atol=0.5e-4, rtol=0)
    h = sn.spring_hessian(xi, xj, l, k)
    expected = 1e4 * np.array(
        [
            [4.8228, -2.6542, -4.8228, 2.6542],
            [-2.6542, 1.4595, 2.6542, -1.4595],
            [-4.8228, 2.6542, 4.8228, -2.6542],
            [2.6542, -1.4595, -2.6542, 1.4595],
        ]
    )
    np.testing.assert_allclose(h, expected, atol=0.5, rtol=0)


def energy(x, l, k, dim):
    eps = np.linalg.norm(x[:dim] - x[dim:]) / l - 1
    return 0.5 * k * l * eps * eps


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("stretch", [0.6, 1.0 + 1e-3, 1.7])  # compressed, near rest, stretched
def test_against_central_differences(dim, stretch):
    rng = np.random.default_rng(dim * 10 + int(10 * stretch))
    xi = rng.normal(size=dim)
    d = rng.normal(size=dim)
    k = 250.0
    xj = xi + d
    l = np.linalg.norm(d) / stretch
    x = np.concatenate([xi, xj])
    h = 1e-6
    g = sn.spring_gradient(xi, xj, l, k)
    hess = sn.spring_hessian(xi, xj, l, k)
    assert hess.shape == (2 * dim, 2 * dim)
    np.testing.assert_allclose(hess, hess.T, rtol=0, atol=1e-12 * k / l)
    for b in range(2 * dim):
        e = np.zeros(2 * dim)
        e[b] = h
        fd = (energy(x + e, l, k, dim) - energy(x - e, l, k, dim)) / (2 * h)
        assert abs(g[b] - fd) < 1e-6 * max(k / l, 1.0)
        column = (sn.spring_gradient((x + e)[:dim], (x + e)[dim:], l, k)
                  - sn.spring_gradient((x - e)[:dim], (x - e)[dim:], l, k)) / (2 * h)
        np.testing.assert_allclose(hess[:, b], column, rtol=0, atol=1e-6 * max(k / l, 1.0))


def test_mismatched_points_are_an_input_error():
    with pytest.raises(sn.InputError, match="same dimension"):
        sn.spring_gradient([0.0, 0.0], [1.0, 0.0, 0.0], 1.0, 1.0)
