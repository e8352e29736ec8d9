"""ideal_channel_step: the same states as channel_step on channels with no delay, loss or range."""

import dataclasses

import numpy as np
import pytest

from auv_marl.comm import (
    BernoulliLoss,
    ChannelSpec,
    FixedDelay,
    Graph,
    channel_step,
    ideal_channel_step,
    init_channel_state,
    sample_channel_noise,
)

IDEAL = {
    "complete": ChannelSpec("state", Graph.complete(4, pinned=(1, 2)), 3),
    "ring": ChannelSpec("position", Graph.ring(3), 2, max_age_steps=4),
    "star": ChannelSpec("velocity", Graph.star_from_leader(2), 1, cost_per_transmission=0.5),
}
FIELDS = [f.name for f in dataclasses.fields(init_channel_state(IDEAL["complete"]))]


def assert_identical(a, b, where):
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, (where, name)
        assert x.tobytes() == y.tobytes(), (where, name)


@pytest.mark.parametrize("name", sorted(IDEAL))
def test_ideal_step_is_channel_step_bit_for_bit(name):
    spec = IDEAL[name]
    n, d = spec.n_nodes, spec.payload_dim
    assert spec.is_ideal
    rng = np.random.default_rng(7)
    generic = fast = init_channel_state(spec)
    for k in range(40):
        transmit = rng.random(n) < 0.5
        payloads = rng.normal(size=(n, d))
        positions = rng.normal(size=(n, 3)) * 100.0
        noise = sample_channel_noise(rng, n)
        generic = channel_step(spec, generic, k, 0.1, transmit, payloads, positions, noise, np)
        fast = ideal_channel_step(spec, fast, k, transmit, payloads, np)
        assert_identical(generic, fast, f"{name} step {k}")


@pytest.mark.parametrize(
    "spec",
    [
        ChannelSpec("state", Graph.complete(2), 1, delay=FixedDelay(1)),
        ChannelSpec("state", Graph.complete(2), 1, loss=BernoulliLoss(0.1)),
        ChannelSpec("state", Graph.complete(2), 1, range_limit=10.0),
    ],
)
def test_non_ideal_channels_are_refused(spec):
    assert not spec.is_ideal
    with pytest.raises(ValueError, match="ideal_channel_step needs"):
        ideal_channel_step(spec, init_channel_state(spec), 0, np.ones(3, bool), np.ones((3, 1)), np)


def test_ideal_step_under_jit_matches_numpy():
    jax = pytest.importorskip("jax")
    import jax.numpy as jnp

    from auv_marl.comm import register_jax_pytrees

    register_jax_pytrees()
    spec = IDEAL["complete"]
    n, d = spec.n_nodes, spec.payload_dim
    rng = np.random.default_rng(3)
    inputs = [(rng.random(n) < 0.5, rng.normal(size=(n, d))) for _ in range(10)]
    with jax.enable_x64(True):
        step = jax.jit(lambda s, k, t, p: ideal_channel_step(spec, s, k, t, p, jnp))
        ref, traced = init_channel_state(spec), init_channel_state(spec, xp=jnp)
        for k, (transmit, payloads) in enumerate(inputs):
            ref = ideal_channel_step(spec, ref, k, transmit, payloads, np)
            traced = step(traced, k, jnp.asarray(transmit), jnp.asarray(payloads))
        for name in FIELDS:
            np.testing.assert_array_equal(np.asarray(getattr(traced, name)), getattr(ref, name))
