import math

import numpy as np
import pytest

from auv_marl.comm import (
    AcousticDelay,
    BernoulliLoss,
    FixedDelay,
    GilbertElliottLoss,
    NoDelay,
    NoLoss,
    RandomDelay,
    TimeVaryingDelay,
)

ZEROS = np.zeros((2, 3))


def test_basic_delays():
    assert NoDelay().steps(0.0, 0.1, ZEROS, ZEROS, np).tolist() == [[0] * 3] * 2
    assert FixedDelay(3).steps(0.0, 0.1, ZEROS, ZEROS, np).tolist() == [[3] * 3] * 2
    assert FixedDelay(3).max_delay_steps(None, math.inf) == 3
    assert NoDelay().steps(0.0, 0.1, ZEROS, ZEROS, np).dtype == np.int32


def test_time_varying_delay_matches_spec_lmi():
    tau_p = TimeVaryingDelay(1.0, 1.0, math.pi / 2, start_time=4.0)
    tau_v = TimeVaryingDelay(1.0, 1.0, math.pi / 2, phase=-math.pi / 2, start_time=4.0)
    dt = 0.5
    for k in range(40):
        t = k * dt
        p = int(tau_p.steps(t, dt, ZEROS, ZEROS, np)[0, 0])
        v = int(tau_v.steps(t, dt, ZEROS, ZEROS, np)[0, 0])
        exp_p = 0 if t < 4 else math.floor(round(1 + math.cos(math.pi * t / 2), 9))
        exp_v = 0 if t < 4 else math.floor(round(1 + math.sin(math.pi * t / 2), 9))
        assert (p, v) == (exp_p, exp_v), t
        assert 0 <= p <= 2 and 0 <= v <= 2  # m = 0, M = 2
    assert tau_p.max_delay_steps(dt, math.inf) == 2
    # t = 4 s exactly: 1 + sin(2 pi) is 0.99999999999999978 in float64 but one step
    assert int(tau_v.steps(4.0, dt, ZEROS, ZEROS, np)[0, 0]) == 1
    assert TimeVaryingDelay(0.0, 1.0, 1.0).steps(math.pi, dt, ZEROS, ZEROS, np).min() == 0


def test_random_delay_is_uniform_over_range():
    model = RandomDelay(1, 4)
    u = np.random.default_rng(0).random(40_000)
    d = model.steps(0.0, 0.1, u, u, np)
    assert d.min() == 1 and d.max() == 4
    counts = np.bincount(d, minlength=5)[1:]
    np.testing.assert_allclose(counts / d.size, 0.25, atol=0.015)
    edge = np.array([0.0, 0.2499999, 0.25, np.nextafter(1.0, 0.0)])
    assert model.steps(0.0, 0.1, edge, edge, np).tolist() == [1, 1, 2, 4]
    assert model.max_delay_steps(None, math.inf) == 4


def test_acoustic_delay_ceil():
    model = AcousticDelay(sound_speed=1500.0)
    dist = np.array([0.0, 750.0, 1500.0, 1501.0])
    assert model.steps(0.0, 0.5, dist, dist, np).tolist() == [0, 1, 2, 3]
    assert AcousticDelay(1500.0, 0.1).steps(0.0, 0.5, dist, dist, np).tolist() == [1, 2, 3, 3]
    assert model.max_delay_steps(0.5, 3000.0) == 4
    assert model.max_delay_steps(0.5, math.inf) is None
    assert model.max_delay_steps(None, 3000.0) is None


@pytest.mark.parametrize(
    ("factory", "message"),
    [
        (lambda: FixedDelay(-1), "FixedDelay.n_steps"),
        (lambda: FixedDelay(1.5), "FixedDelay.n_steps"),
        (lambda: RandomDelay(3, 2), "RandomDelay.max_steps"),
        (lambda: TimeVaryingDelay(math.nan, 1.0, 1.0), "TimeVaryingDelay.offset"),
        (lambda: AcousticDelay(0.0), "AcousticDelay.sound_speed"),
        (lambda: BernoulliLoss(1.5), "BernoulliLoss.p"),
        (lambda: GilbertElliottLoss(0.1, -0.1), "GilbertElliottLoss.p_bad_to_good"),
    ],
)
def test_model_validation(factory, message):
    with pytest.raises(ValueError, match=message):
        factory()


def test_no_loss_and_bernoulli_edges():
    state = np.zeros(5, dtype=bool)
    u = np.random.default_rng(1).random((2, 5))
    lost, new = NoLoss().step(state, u, np)
    assert not lost.any() and new is state
    assert BernoulliLoss(1.0).step(state, u, np)[0].all()
    assert not BernoulliLoss(0.0).step(state, u, np)[0].any()


def test_gilbert_elliott_bursts():
    p_gb, p_bg = 0.05, 0.25
    model = GilbertElliottLoss(p_gb, p_bg)
    rng = np.random.default_rng(7)
    n_links, n_steps = 64, 2000
    state = np.zeros(n_links, dtype=bool)
    history = np.empty((n_steps, n_links), dtype=bool)
    for k in range(n_steps):
        lost, state = model.step(state, rng.random((2, n_links)), np)
        history[k] = lost
    np.testing.assert_array_equal(history[-1], state)  # loss_bad = 1, loss_good = 0
    bursts = []
    for link in history.T:
        padded = np.concatenate([[False], link, [False]]).astype(np.int8)
        edges = np.diff(padded)
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        complete = ends < n_steps  # drop a burst cut off by the end of the run
        bursts.extend((ends - starts)[complete])
    bursts = np.asarray(bursts)
    mean_burst = bursts.mean()
    # geometric burst length, mean 1/p_bg = 4, SD sqrt(1-p)/p ~ 3.5; > 5000 bursts
    se = math.sqrt(1 - p_bg) / p_bg / math.sqrt(bursts.size)
    assert abs(mean_burst - 1 / p_bg) < 5 * se + 0.05
    stationary = p_gb / (p_gb + p_bg)
    assert abs(history.mean() - stationary) < 0.02
    # far burstier than independent loss at the same rate (mean burst 1/(1 - 1/6) = 1.2)
    assert mean_burst > 3.0


@pytest.mark.parametrize("dt", [0.5, 0.1, 0.05])
def test_time_varying_delay_float32_equals_float64(dt):
    """Over 20,000 send steps the float32 (JAX default) delays equal the float64 ones.

    ``1 + cos(pi t / 2)`` hits integers at every multiple of 1 s; a float32 cos of an angle of
    size |a| is off by ~|a|·2⁻²⁴, which a fixed 1e-9 slack turned into a step less.
    """
    import jax.numpy as jnp

    steps = np.arange(20_000)
    for model in (TimeVaryingDelay(1.0, 1.0, math.pi / 2, start_time=4.0),
                  TimeVaryingDelay(1.0, 1.0, math.pi / 2, -math.pi / 2, 4.0)):
        ref = model.steps(steps * dt, dt, np.zeros(steps.shape), None, np)
        low = model.steps(jnp.asarray(steps, jnp.float32) * jnp.float32(dt), dt,
                          jnp.zeros(steps.shape), None, jnp)
        mismatch = np.flatnonzero(np.asarray(low) != ref)
        assert mismatch.size == 0, f"{model}: float32 differs at steps {mismatch[:5]}"
        assert set(np.unique(ref)) == {0, 1, 2}


def test_acoustic_delay_float32_equals_float64_at_integer_boundaries():
    """Processing 0.2 s at dt 0.05 s is 4 steps exactly (4.000000000000001 in float64)."""
    import jax.numpy as jnp

    model = AcousticDelay(1500.0, 0.2)
    dist = np.array([0.0, 75.0, 150.0, 10.0, 59.99])  # 75 m = 1 step of flight exactly
    ref = model.steps(0.0, 0.05, dist, dist, np)
    low = model.steps(0.0, 0.05, jnp.asarray(dist, jnp.float32), None, jnp)
    assert ref.tolist() == [4, 5, 6, 5, 5] and np.asarray(low).tolist() == ref.tolist()
    assert model.max_delay_steps(0.05, 150.0) == 6 == ref.max()
