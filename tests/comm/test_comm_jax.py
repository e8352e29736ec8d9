import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from auv_marl.comm import (
    AcousticDelay,
    BernoulliLoss,
    ChannelNoise,
    ChannelSpec,
    GilbertElliottLoss,
    Graph,
    NetworkSpec,
    RandomDelay,
    TimeVaryingDelay,
    channel_step,
    init_channel_state,
    init_network_state,
    message_age,
    network_step,
    sample_channel_noise,
    sample_channel_noise_jax,
    sample_network_noise,
    sample_network_noise_jax,
)

N_NODES, DT = 5, 0.5
GRAPH = Graph.complete(4, pinned=(1, 2))
SPECS = {
    "random-gilbert-range-age": ChannelSpec(
        "state",
        GRAPH,
        3,
        RandomDelay(0, 3),
        GilbertElliottLoss(0.2, 0.4),
        range_limit=2.0,
        max_age_steps=2,
        cost_per_transmission=0.5,
    ),
    "time-varying-bernoulli": ChannelSpec(
        "position",
        Graph.ring(4),
        2,
        TimeVaryingDelay(1.0, 1.0, math.pi / 2, start_time=4.0),
        BernoulliLoss(0.3),
    ),
    "acoustic": ChannelSpec(
        "velocity", GRAPH, 1, AcousticDelay(sound_speed=2.0, processing_s=0.1), range_limit=3.0
    ),
}
FIELDS = [f.name for f in dataclasses.fields(init_channel_state(SPECS["acoustic"], dt=DT))]


def scripted_inputs(seed, n_steps, d):
    rng = np.random.default_rng(seed)
    return [
        (
            rng.random(N_NODES) < 0.6,
            rng.normal(size=(N_NODES, d)),
            rng.normal(size=(N_NODES, 3)),
            sample_channel_noise(rng, N_NODES),
        )
        for _ in range(n_steps)
    ]


def assert_states_equal(a, b, where):
    for name in FIELDS:
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        assert x.shape == y.shape, (where, name)
        if np.issubdtype(x.dtype, np.floating):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12, err_msg=f"{where} {name}")
        else:
            np.testing.assert_array_equal(x, y, err_msg=f"{where} {name}")


@pytest.mark.parametrize("key", sorted(SPECS))
def test_numpy_jax_parity(key):
    spec = SPECS[key]
    inputs = scripted_inputs(0, 200, spec.payload_dim)
    with jax.enable_x64(True):
        if key == "time-varying-bernoulli":  # spec (and xp) as static arguments
            static = jax.jit(channel_step, static_argnums=(0, 8))

            def step(*args):
                return static(spec, *args, jnp)

        else:  # closing over spec
            step = jax.jit(functools.partial(channel_step, spec, xp=jnp))
        s_np = init_channel_state(spec, dt=DT)
        s_jx = init_channel_state(spec, xp=jnp, dt=DT)
        for k, (transmit, payloads, positions, noise) in enumerate(inputs):
            s_np = channel_step(spec, s_np, k, DT, transmit, payloads, positions, noise)
            noise_jx = ChannelNoise(jnp.asarray(noise.delay), jnp.asarray(noise.loss))
            s_jx = step(
                s_jx,
                k,
                DT,
                jnp.asarray(transmit),
                jnp.asarray(payloads),
                jnp.asarray(positions),
                noise_jx,
            )
            assert_states_equal(s_np, s_jx, f"{key} step {k}")
            np.testing.assert_array_equal(message_age(s_np, k), message_age(s_jx, k, jnp))
        assert int(s_np.deliveries.sum()) > 50 and int(s_np.lost.sum()) > 0


def test_scan_keeps_dtypes_and_same_seed_same_sequence():
    spec = SPECS["random-gilbert-range-age"]
    n, n_steps = spec.n_nodes, 100

    def body(state, xs):
        k, transmit, payloads, positions, noise = xs
        state = channel_step(spec, state, k, DT, transmit, payloads, positions, noise, jnp)
        return state, state.deliveries.sum()

    @jax.jit
    def rollout(xs):
        return jax.lax.scan(body, init_channel_state(spec, xp=jnp), xs)

    def inputs(seed):
        rng = np.random.default_rng(seed)
        noise = ChannelNoise(rng.random((n_steps, n, n)), rng.random((n_steps, 2, n, n)))
        return (
            jnp.arange(n_steps),
            jnp.asarray(rng.random((n_steps, n)) < 0.6),
            jnp.asarray(rng.normal(size=(n_steps, n, 3)), dtype=jnp.float32),
            jnp.asarray(rng.normal(size=(n_steps, n, 3)), dtype=jnp.float32),
            jax.tree_util.tree_map(lambda x: jnp.asarray(x, dtype=jnp.float32), noise),
        )

    a, trace_a = rollout(inputs(3))
    b, trace_b = rollout(inputs(3))
    _, trace_c = rollout(inputs(4))
    for name in FIELDS:
        np.testing.assert_array_equal(np.asarray(getattr(a, name)), np.asarray(getattr(b, name)))
    np.testing.assert_array_equal(trace_a, trace_b)
    assert not np.array_equal(trace_a, trace_c)
    assert int(trace_a[-1]) > 0
    in_flight = int((np.asarray(a.flight_send_step) >= 0).sum())
    sent = int(np.asarray(a.deliveries + a.lost).sum()) + in_flight
    receivers = spec.graph.receive_matrix.sum(axis=0)
    assert sent == int((np.asarray(a.transmissions) * receivers).sum())  # every copy accounted


def test_jax_noise_sampling():
    sample = jax.jit(sample_channel_noise_jax, static_argnums=1)
    noise = sample(jax.random.PRNGKey(0), 4)
    assert noise.delay.shape == (4, 4) and noise.loss.shape == (2, 4, 4)
    assert 0.0 <= float(noise.loss.min()) and float(noise.loss.max()) < 1.0
    again = sample(jax.random.PRNGKey(0), 4)
    np.testing.assert_array_equal(noise.loss, again.loss)
    net = NetworkSpec((SPECS["acoustic"], dataclasses.replace(SPECS["acoustic"], name="other")))
    per_channel = jax.jit(sample_network_noise_jax, static_argnums=1)(jax.random.PRNGKey(1), net)
    assert set(per_channel) == {"velocity", "other"}
    assert per_channel["other"].loss.shape == (2, N_NODES, N_NODES)
    assert not np.array_equal(per_channel["velocity"].loss, per_channel["other"].loss)


def test_network_step_under_jit():
    net = NetworkSpec(
        (
            SPECS["time-varying-bernoulli"],
            dataclasses.replace(SPECS["acoustic"], graph=Graph.ring(4)),
        )
    )
    n = net.n_nodes
    step = jax.jit(network_step, static_argnums=(0, 8))
    states = init_network_state(net, jnp, dt=DT)
    ones = np.ones(n, dtype=bool)
    rng = np.random.default_rng(0)
    for k in range(12):
        payloads = {c.name: np.full((n, c.payload_dim), float(k)) for c in net.channels}
        states = step(
            net,
            states,
            k,
            DT,
            {c: ones for c in net.names},
            payloads,
            np.zeros((n, 3)),
            sample_network_noise(rng, net),
            jnp,
        )
    assert int(states["velocity"].transmissions[0]) == 12
    assert int(states["position"].deliveries.sum()) > 0


def test_vmap_over_batched_envs_matches_numpy():
    spec = SPECS["random-gilbert-range-age"]
    n, batch, n_steps = spec.n_nodes, 3, 15
    step = jax.jit(
        jax.vmap(functools.partial(channel_step, spec, xp=jnp), (0, None, None, 0, 0, 0, 0))
    )
    stacked = jax.tree_util.tree_map(
        lambda x: jnp.stack([x] * batch), init_channel_state(spec, xp=jnp)
    )
    rng = np.random.default_rng(9)
    refs = [init_channel_state(spec) for _ in range(batch)]
    for k in range(n_steps):
        transmit = rng.random((batch, n)) < 0.7
        payloads = rng.normal(size=(batch, n, 3)).astype(np.float32)
        positions = rng.normal(size=(batch, n, 3)).astype(np.float32)
        noise = ChannelNoise(
            rng.random((batch, n, n)).astype(np.float32),
            rng.random((batch, 2, n, n)).astype(np.float32),
        )
        stacked = step(stacked, k, DT, transmit, payloads, positions, noise)
        refs = [
            channel_step(
                spec,
                refs[b],
                k,
                DT,
                transmit[b],
                payloads[b],
                positions[b],
                ChannelNoise(noise.delay[b], noise.loss[b]),
            )
            for b in range(batch)
        ]
    for b in range(batch):
        np.testing.assert_array_equal(np.asarray(stacked.deliveries[b]), refs[b].deliveries)
        np.testing.assert_array_equal(np.asarray(stacked.held_payload[b]), refs[b].held_payload)
    batched_np = jax.tree_util.tree_map(np.asarray, stacked)  # numpy, batch axis first
    assert batched_np.n_nodes == n and batched_np.buffer_slots == 3
