"""numpy vs jax.numpy parity of every model (float64), including jit with pytree params."""

import numpy as np
import pytest

from auv_marl.dynamics import MODELS, integrate, perturb_params, register_jax_pytrees

ALL_MODELS = sorted(MODELS)
MODEL_PRESETS = [(name, preset) for name in ALL_MODELS for preset in MODELS[name].presets]


def _jax_tree(args, jnp):
    return tuple(jnp.asarray(a) for a in args)


@pytest.mark.parametrize(("name", "preset"), MODEL_PRESETS)
def test_derivative_parity(name, preset, jnp64, rng, sample):
    model = MODELS[name]
    n = 7
    params = perturb_params(model.default_params(preset), 0.2, n, rng)
    state = sample.state(model, n, rng)
    tau, dist, current = sample.inputs(model, params, n, rng)
    ref = model.derivative(state, tau, dist, current, params, np)
    out = model.derivative(*_jax_tree((state, tau, dist, current), jnp64), params, jnp64)
    assert out.dtype == jnp64.float64
    assert ref.shape == (n, model.state_dim)
    np.testing.assert_allclose(np.asarray(out), ref, rtol=1e-10, atol=1e-10)
    for fn, args in [
        (model.position, (state,)),
        (model.heading, (state,)),
        (model.body_velocity, (state, tau)),
        (model.world_velocity, (state, tau, current)),
    ]:
        np.testing.assert_allclose(
            np.asarray(fn(*_jax_tree(args, jnp64), jnp64)), fn(*args, np), rtol=1e-10, atol=1e-10
        )


@pytest.mark.parametrize("name", ALL_MODELS)
def test_rk4_rollout_parity_under_jit(name, jnp64, rng, sample):
    """100 RK4 steps: numpy vs a jitted jax step that takes the (perturbed) params as a pytree."""
    import jax

    register_jax_pytrees()
    model = MODELS[name]
    n, dt, steps = 4, 0.05, 100
    params = perturb_params(model.default_params(), 0.1, n, rng)
    state = sample.state(model, n, rng)
    tau, dist, current = sample.inputs(model, params, n, rng)
    tau = 0.3 * tau  # keep the rollout in a tame region
    args = (tau, dist, current)

    @jax.jit
    def jax_step(x, p):
        return integrate(model.derivative, x, dt, 1, "rk4", *_jax_tree(args, jnp64), p, jnp64)

    ref, out = state, jnp64.asarray(state)
    for _ in range(steps):
        ref = integrate(model.derivative, ref, dt, 1, "rk4", *args, params, np)
        out = jax_step(out, params)
    assert np.all(np.isfinite(ref))
    np.testing.assert_allclose(np.asarray(out), ref, rtol=1e-10, atol=1e-10)
    assert len(jax.tree_util.tree_leaves(params)) == len(type(params).__dataclass_fields__)
