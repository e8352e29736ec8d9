"""Integrator order (RK4 ≈ 16×, Euler ≈ 2× per halving) and the exact double integrator."""

import functools

import numpy as np
import pytest

from auv_marl.dynamics import (
    AUV5_FULL,
    DOUBLE_INTEGRATOR_AUV,
    USV3,
    discrete_matrices,
    double_integrator_step,
    euler_step,
    integrate,
    rk4_step,
)

_CASES = {
    "auv5_full": (AUV5_FULL, [60.0, 5.0, -5.0, 3.0, 2.0]),
    "usv3": (USV3, [2.0, 0.5, 0.2]),
}


@functools.cache
def _solve(name, dt, method, horizon=5.0):
    model, tau = _CASES[name]
    params = model.default_params()
    eta0 = np.array([1.0, 2.0, -3.0, 0.2, 0.5])[: model.eta_dim]
    nu0 = np.array([0.5, 0.2, -0.1, 0.1, 0.3])[: model.nu_dim]
    state = np.concatenate([eta0, nu0])[None]
    args = (
        np.array([tau]),
        np.zeros((1, model.disturbance_dim)),
        np.full((1, 3), 0.2),
        params,
        np,
    )
    out = integrate(model.derivative, state, horizon, round(horizon / dt), method, *args)
    out.flags.writeable = False
    return out


@pytest.mark.parametrize("name", sorted(_CASES))
def test_rk4_global_error_shrinks_16x(name):
    reference = _solve(name, 5.0 / 2000, "rk4")
    coarse = np.max(np.abs(_solve(name, 0.25, "rk4") - reference))
    fine = np.max(np.abs(_solve(name, 0.125, "rk4") - reference))
    assert 12.0 < coarse / fine < 20.0


def test_euler_global_error_halves():
    reference = _solve("auv5_full", 5.0 / 2000, "rk4")
    coarse = np.max(np.abs(_solve("auv5_full", 0.025, "euler") - reference))
    fine = np.max(np.abs(_solve("auv5_full", 0.0125, "euler") - reference))
    assert 1.8 < coarse / fine < 2.2


def test_rk4_is_exact_for_the_double_integrator(rng):
    n, dt = 6, 0.5
    xi = rng.normal(size=(n, 10)) * 10.0
    u = rng.normal(size=(n, 5))
    c_mat, b_mat = discrete_matrices(dt)
    expected = xi @ c_mat.T + u @ b_mat.T
    zeros = np.zeros((n, 5)), np.zeros((n, 3))
    params = DOUBLE_INTEGRATOR_AUV.default_params()
    args = (u, zeros[0], zeros[1], params, np)
    one_step = rk4_step(DOUBLE_INTEGRATOR_AUV.derivative, xi, dt, *args)
    np.testing.assert_allclose(one_step, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(double_integrator_step(xi, u, dt, np), expected, rtol=0, atol=1e-12)
    many = integrate(DOUBLE_INTEGRATOR_AUV.derivative, xi, dt, 7, "rk4", *args)
    np.testing.assert_allclose(many, expected, rtol=0, atol=1e-11)


def test_discrete_matrices_structure():
    c_mat, b_mat = discrete_matrices(0.5)
    assert c_mat.shape == (10, 10) and b_mat.shape == (10, 5)
    np.testing.assert_array_equal(c_mat[:5, 5:], 0.5 * np.eye(5))
    np.testing.assert_array_equal(b_mat[:5], 0.125 * np.eye(5))
    np.testing.assert_array_equal(b_mat[5:], 0.5 * np.eye(5))
    with pytest.raises(ValueError, match="dt must be > 0"):
        discrete_matrices(0.0)


def test_integrate_substeps_compose_single_steps():
    def f(x, k):
        return -k * x * x

    x0 = np.array([[1.0, 2.0]])
    by_hand = x0
    for _ in range(3):
        by_hand = rk4_step(f, by_hand, 0.1, 0.5)
    np.testing.assert_allclose(integrate(f, x0, 0.3, 3, "rk4", 0.5), by_hand, rtol=1e-15)
    np.testing.assert_array_equal(
        integrate(f, x0, 0.1, 1, "euler", 0.5), euler_step(f, x0, 0.1, 0.5)
    )
    np.testing.assert_array_equal(integrate(f, x0, 0.2, np.int64(2), "euler", 0.5).shape, (1, 2))


@pytest.mark.parametrize(
    ("substeps", "method", "match"),
    [(0, "rk4", "substeps"), (1.5, "rk4", "substeps"), (True, "rk4", "substeps"),
     (1, "midpoint", "method")],
)  # fmt: skip
def test_integrate_rejects_bad_arguments(substeps, method, match):
    with pytest.raises(ValueError, match=match):
        integrate(lambda x: x, np.zeros((1, 1)), 0.1, substeps, method)
