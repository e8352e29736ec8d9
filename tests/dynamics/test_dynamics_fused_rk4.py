"""Models' fused RK4 steps equal the generic rk4_step of their derivative, bit for bit."""

import numpy as np
import pytest

from auv_marl.dynamics import (
    KINEMATIC_AUV,
    MODELS,
    integrate,
    integrate_model,
    rk4_step,
)

FUSED = [m for m in MODELS.values() if m.rk4_step is not None]


def random_inputs(model, n, rng, zero_disturbance):
    state = rng.normal(size=(n, model.state_dim)) * 10.0
    tau = rng.normal(size=(n, model.input_dim))
    dist = np.zeros((n, model.disturbance_dim))
    if not zero_disturbance:
        dist = rng.normal(size=(n, model.disturbance_dim))
    current = rng.normal(size=(n, 3)) * 0.3
    return state, tau, dist, current, model.default_params()


def test_kinematic_model_has_a_fused_step():
    assert KINEMATIC_AUV in FUSED


@pytest.mark.parametrize("model", FUSED, ids=lambda m: m.name)
@pytest.mark.parametrize("n", [1, 2, 5, 16])
@pytest.mark.parametrize("zero_disturbance", [True, False])
def test_fused_step_equals_generic_rk4(model, n, zero_disturbance, rng):
    for _ in range(50):
        args = random_inputs(model, n, rng, zero_disturbance)
        dt = float(rng.uniform(1e-3, 0.5))
        generic = rk4_step(model.derivative, args[0], dt, *args[1:], np)
        fused = model.rk4_step(*args[:1], dt, *args[1:], np)
        assert fused.dtype == generic.dtype and fused.tobytes() == generic.tobytes()


@pytest.mark.parametrize("model", list(MODELS.values()), ids=lambda m: m.name)
@pytest.mark.parametrize("method,substeps", [("rk4", 1), ("rk4", 3), ("euler", 2)])
def test_integrate_model_equals_integrate(model, method, substeps, rng):
    state, *rest = random_inputs(model, 3, rng, zero_disturbance=False)
    state = state * 0.1
    expected = integrate(model.derivative, state, 0.1, substeps, method, *rest, np)
    got = integrate_model(model, state, 0.1, substeps, method, *rest, np)
    assert got.tobytes() == expected.tobytes()


def test_integrate_model_rejects_bad_substeps():
    state, *rest = random_inputs(KINEMATIC_AUV, 1, np.random.default_rng(0), True)
    with pytest.raises(ValueError, match="substeps"):
        integrate_model(KINEMATIC_AUV, state, 0.1, 0, "rk4", *rest, np)


@pytest.mark.parametrize("model", FUSED, ids=lambda m: m.name)
def test_fused_step_under_jax_matches_numpy(model, jnp64, rng):
    state, tau, dist, current, params = random_inputs(model, 4, rng, zero_disturbance=False)
    expected = model.rk4_step(state, 0.1, tau, dist, current, params, np)
    got = model.rk4_step(
        jnp64.asarray(state),
        0.1,
        jnp64.asarray(tau),
        jnp64.asarray(dist),
        jnp64.asarray(current),
        params,
        jnp64,
    )
    np.testing.assert_allclose(np.asarray(got), expected, rtol=1e-14, atol=1e-12)
