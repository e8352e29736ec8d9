"""Frame and sign conventions: tests that fail if a kinematic sign is flipped."""

import numpy as np
import pytest

from auv_marl.dynamics import (
    AUV5,
    AUV5_FULL,
    DOUBLE_INTEGRATOR_AUV,
    KINEMATIC_AUV,
    USV3,
    auv5,
    integrate,
)

HALF_PI = np.pi / 2


def _rates(model, state, tau, current=None):
    n = state.shape[0]
    current = np.zeros((n, 3)) if current is None else current
    dist = np.zeros((n, model.disturbance_dim))
    return model.derivative(state, tau, dist, current, model.default_params(), np)


def _auv5_state(theta=0.0, psi=0.0, u=0.0, v=0.0, w=0.0, q=0.0, r=0.0):
    return np.array([[0.0, 0.0, -5.0, theta, psi, u, v, w, q, r]])


def test_kinematic_auv_surge_at_ninety_degrees_moves_plus_y():
    state = np.array([[0.0, 0.0, 0.0, HALF_PI]])
    rates = _rates(KINEMATIC_AUV, state, np.array([[1.0, 0.0, 0.5, 0.2]]))
    np.testing.assert_allclose(rates, [[0.0, 1.0, 0.5, 0.2]], atol=1e-15)
    sway = _rates(KINEMATIC_AUV, np.zeros((1, 4)), np.array([[0.0, 1.0, 0.0, 0.0]]))
    np.testing.assert_allclose(sway, [[0.0, 1.0, 0.0, 0.0]], atol=1e-15)  # v > 0 is to the left


def test_kinematic_auv_adds_disturbance_and_current():
    state = np.zeros((1, 4))
    tau = np.zeros((1, 4))
    dist = np.array([[0.1, 0.2, 0.3, 0.4]])
    current = np.array([[1.0, -1.0, 0.5]])
    rates = KINEMATIC_AUV.derivative(state, tau, dist, current, KINEMATIC_AUV.default_params(), np)
    np.testing.assert_allclose(rates, [[1.1, -0.8, 0.8, 0.4]])
    np.testing.assert_allclose(KINEMATIC_AUV.world_velocity(state, tau, current, np), current)


@pytest.mark.parametrize("model", [AUV5, AUV5_FULL])
def test_auv5_surge_heading_and_sway(model):
    zero_tau = np.zeros((1, model.input_dim))
    rates = _rates(model, _auv5_state(psi=HALF_PI, u=1.0), zero_tau)[0]
    np.testing.assert_allclose(rates[:3], [0.0, 1.0, 0.0], atol=1e-15)
    rates = _rates(model, _auv5_state(v=1.0), zero_tau)[0]
    np.testing.assert_allclose(rates[:3], [0.0, 1.0, 0.0], atol=1e-15)  # port = +y
    rates = _rates(model, _auv5_state(r=0.3, q=0.1), zero_tau)[0]
    assert rates[4] == pytest.approx(0.3) and rates[3] == pytest.approx(0.1)


def test_auv5_nose_down_pitch_with_surge_dives():
    """θ > 0 is nose-down (docs/architecture.md): u > 0 lowers z (z up), ż = −u sin θ."""
    theta = 0.3
    rates = _rates(AUV5, _auv5_state(theta=theta, u=1.0), np.zeros((1, 3)))[0]
    assert rates[2] == pytest.approx(-np.sin(theta))
    assert rates[0] == pytest.approx(np.cos(theta))
    rates = _rates(AUV5, _auv5_state(w=1.0), np.zeros((1, 3)))[0]
    assert rates[2] == pytest.approx(1.0)  # body heave w > 0 is up when level


def test_auv5_rollout_dives_and_restoring_rights_the_pitch():
    params = AUV5.default_params("wl2")
    state = _auv5_state(theta=0.3, u=1.0)
    args = (np.array([[20.0, 0.0, 0.0]]), np.zeros((1, 5)), np.zeros((1, 3)), params, np)
    later = integrate(AUV5.derivative, state, 2.0, 20, "rk4", *args)
    assert AUV5.position(later, np)[0, 2] < -5.0  # went deeper
    rates = _rates(AUV5, _auv5_state(theta=0.3), np.zeros((1, 3)))[0]
    assert rates[8] < 0  # q̇ < 0 pulls a nose-down vehicle back
    rates = _rates(AUV5, _auv5_state(theta=-0.3), np.zeros((1, 3)))[0]
    assert rates[8] > 0


def test_auv5_underactuated_maps_to_full_input(rng, sample):
    n = 5
    params = AUV5.default_params("drpsc")
    state = sample.state(AUV5, n, rng)
    tau3, dist, current = sample.inputs(AUV5, params, n, rng)
    tau5 = np.stack([tau3[:, 0], 0 * tau3[:, 0], 0 * tau3[:, 0], tau3[:, 1], tau3[:, 2]], -1)
    np.testing.assert_array_equal(
        AUV5.derivative(state, tau3, dist, current, params, np),
        AUV5_FULL.derivative(state, tau5, dist, current, params, np),
    )


def test_auv5_positive_surge_force_accelerates_forward():
    rates = _rates(AUV5, _auv5_state(), np.array([[47.5, 0.0, 0.0]]))[0]
    assert rates[5] == pytest.approx(1.0)  # τ_u / m11


def test_usv3_signs():
    rates = _rates(USV3, np.array([[0.0, 0.0, HALF_PI, 1.0, 0.0, 0.0]]), np.zeros((1, 3)))[0]
    np.testing.assert_allclose(rates[:3], [0.0, 1.0, 0.0], atol=1e-15)
    rates = _rates(USV3, np.zeros((1, 6)), np.array([[10.0, 10.0, 0.0]]))[0]
    assert rates[3] > 0 and rates[4] > 0  # τ_x forward, τ_y to port
    rates = _rates(USV3, np.zeros((1, 6)), np.array([[0.0, 0.0, 1.0]]))[0]
    assert rates[5] > 0  # τ_ψ counter-clockwise
    state = np.array([[3.0, 4.0, 0.0, 1.0, 0.0, 0.0]])
    current = np.array([[0.5, 0.25, 9.0]])
    np.testing.assert_allclose(USV3.position(state, np), [[3.0, 4.0, 0.0]])
    np.testing.assert_allclose(USV3.world_velocity(state, None, current, np), [[1.5, 0.25, 0.0]])


def test_double_integrator_layout():
    state = np.arange(10.0)[None]
    tau = np.ones((1, 5))
    current = np.array([[1.0, 2.0, 3.0]])
    rates = _rates(DOUBLE_INTEGRATOR_AUV, state, tau, current)[0]
    np.testing.assert_allclose(rates, [6.0, 8.0, 10.0, 8.0, 9.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    assert DOUBLE_INTEGRATOR_AUV.heading(state, np)[0] == 4.0
    np.testing.assert_allclose(DOUBLE_INTEGRATOR_AUV.position(state, np), [[0.0, 1.0, 2.0]])
    np.testing.assert_allclose(
        DOUBLE_INTEGRATOR_AUV.world_velocity(state, tau, current, np), [[6.0, 8.0, 10.0]]
    )


def test_computed_torque_yields_commanded_pose_acceleration(rng, sample):
    """η̈ from the closed loop (by central differences of η̇ along ṡ) equals the command."""
    params = AUV5_FULL.default_params("wl2")
    n = 20
    state = sample.state(AUV5_FULL, n, rng)
    command = rng.normal(size=(n, 5))
    current = rng.uniform(-0.5, 0.5, size=(n, 3))
    tau5 = auv5.computed_torque_auv5(state, command, params, np)
    state_dot = AUV5_FULL.derivative(state, tau5, np.zeros((n, 5)), current, params, np)

    def eta_dot(s):
        return auv5.kinematics(s, current, np)

    h = 1e-5
    eta_ddot = (eta_dot(state + h * state_dot) - eta_dot(state - h * state_dot)) / (2 * h)
    np.testing.assert_allclose(eta_ddot, command, rtol=1e-6, atol=1e-6)


def test_kinetic_energy_matches_mass_matrix(rng):
    params = AUV5_FULL.default_params("drpsc")
    state = rng.normal(size=(3, 10))
    nu = state[:, 5:]
    expected = 0.5 * np.einsum("ni,ij,nj->n", nu, np.diag(params.mass_diagonal), nu)
    np.testing.assert_allclose(auv5.kinetic_energy(state, params, np), expected)
