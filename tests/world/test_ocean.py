import math

import numpy as np
import pytest

from auv_marl.world.ocean import (
    ConstantCurrent,
    GaussMarkovCurrent,
    SinusoidalDisturbance,
    drpsc_auv_disturbance,
    drpsc_usv_disturbance,
    empc_disturbance,
    make_current,
    make_disturbance,
    pt_adrc_disturbance,
    zero_disturbance,
)

T = np.linspace(0.0, 2000.0, 200_001)


def test_sum_of_sinusoids_definition():
    d = SinusoidalDisturbance([[1.0, 0.5], [2.0, 0.0]], [[0.3, 1.1], [0.2, 0.0]],
                              [[0.0, 1.0], [0.5, 0.0]], scale=2.0)
    t = 1.7
    expected = 2.0 * np.array([math.sin(0.3 * t) + 0.5 * math.sin(1.1 * t + 1.0),
                               2.0 * math.sin(0.2 * t + 0.5)])
    np.testing.assert_allclose(d.value(t), expected)
    assert d.value(np.zeros((4, 2))).shape == (4, 2, 2)
    assert d.dof == 2
    assert np.all(np.abs(d.value(T)) <= d.peak_bound() + 1e-12)


def test_empc_bound_holds_for_all_sampled_t():
    for c0 in (0.01, 0.3, 2.0):
        norms = np.linalg.norm(empc_disturbance(c0).value(T), axis=-1)
        assert np.all(norms <= c0)
        assert norms.max() > 0.96 * c0  # uses most of the budget (sup = sqrt(0.94) c0)
    at = empc_disturbance(1.0).value(5 * math.pi / 3)
    np.testing.assert_allclose(np.linalg.norm(at), math.sqrt(0.94))
    assert np.all(np.linalg.norm(empc_disturbance(1.0, scale=3.0).value(T), axis=-1) <= 3.0)


def test_drpsc_auv_product_to_sum_matches_paper_form():
    value = drpsc_auv_disturbance().value(T)
    np.testing.assert_allclose(value[:, 0], 2 * np.sin(0.8 * T) * np.cos(0.2 * T), atol=1e-12)
    np.testing.assert_allclose(value[:, 1], 0.04 * np.cos(0.1 * T), atol=1e-12)
    np.testing.assert_allclose(value[:, 2], 0.04 * np.cos(0.1 * T), atol=1e-12)
    np.testing.assert_array_equal(value[:, 3:], 0.0)
    np.testing.assert_allclose(drpsc_auv_disturbance(scale=5.0).value(T), 5 * value)


def test_drpsc_auv_pitch_yaw_is_the_literal_f_lambda_reading():
    # §5.1's f_ƛ,A with ƛ = u, q, r: the surge term on pitch and yaw too; v, w unchanged.
    base = drpsc_auv_disturbance().value(T)
    literal = make_disturbance({"type": "drpsc_auv", "pitch_yaw": True, "scale": 5}).value(T)
    np.testing.assert_allclose(literal[:, :3], 5 * base[:, :3], atol=1e-12)
    np.testing.assert_allclose(literal[:, 3], 5 * base[:, 0], atol=1e-12)
    np.testing.assert_allclose(literal[:, 4], 5 * base[:, 0], atol=1e-12)
    with pytest.raises(ValueError, match="pitch_yaw"):
        make_disturbance({"type": "drpsc_auv", "pitch_yaw": "yes"})
    with pytest.raises(ValueError, match="pitch_yaw"):
        make_disturbance({"type": "drpsc_usv", "pitch_yaw": True})


def test_pt_adrc_and_drpsc_usv_match_printed_forms():
    t = T[:5000]
    expected = np.stack([0.5 * np.sin(t / 30), 0.15 * np.sin(t / 10), 0.15 * np.cos(t / 10),
                         0.5 * np.cos(t / 10), 0.5 * np.sin(t / 20)], axis=-1)
    np.testing.assert_allclose(pt_adrc_disturbance().value(t), expected, atol=1e-12)
    expected = np.stack([2 * np.sin(0.1 * t), 1.5 * np.sin(0.2 * t), np.sin(0.05 * t)], -1)
    np.testing.assert_allclose(drpsc_usv_disturbance().value(t), expected, atol=1e-12)
    np.testing.assert_array_equal(zero_disturbance(4).value(t), 0.0)


def test_disturbance_numpy_jax_parity(jnp64):
    import jax

    t = T[:1000:7]
    presets = [pt_adrc_disturbance(), drpsc_usv_disturbance(), drpsc_auv_disturbance(),
               empc_disturbance(0.5)]
    got = jax.jit(lambda t: [d.value(t, jnp64) for d in presets])(t)
    for d, g in zip(presets, got, strict=True):
        np.testing.assert_allclose(np.asarray(g), d.value(t), rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------------------- currents


def _run(current, rng, steps, dt, chains):
    state = np.broadcast_to(current.mean, (chains, 3)).copy()
    history = []
    for _ in range(steps):
        state = current.step(state, dt, rng.standard_normal((chains, 3)))
        history.append(state)
    return np.stack(history)


def test_gauss_markov_stationary_std_and_mean():
    current = GaussMarkovCurrent(mean=(0.2, -0.1, 0.0), time_constant=5.0, sigma=0.15)
    rng = np.random.default_rng(7)
    history = _run(current, rng, steps=600, dt=0.5, chains=400)[100:]  # burn-in 10 T
    std = history.reshape(-1, 3).std(axis=0)
    np.testing.assert_allclose(std, 0.15, rtol=0.10)
    np.testing.assert_allclose(history.reshape(-1, 3).mean(axis=0), current.mean, atol=0.02)


def test_gauss_markov_step_is_exact_for_any_dt():
    current = GaussMarkovCurrent(mean=(0.0, 0.0, 0.0), time_constant=3.0, sigma=(0.1, 0.2, 0.3))
    v = np.array([0.5, -0.3, 0.1])
    zero = np.zeros(3)
    for dt in (0.01, 1.0, 10.0):
        phi = math.exp(-dt / 3.0)
        np.testing.assert_allclose(current.step(v, dt, zero), phi * v)
        # noise gain: the stationary variance is preserved exactly, sigma² (phi² + (1 - phi²))
        gain = current.step(v, dt, np.ones(3)) - current.step(v, dt, zero)
        np.testing.assert_allclose(gain ** 2 + phi ** 2 * np.array([0.1, 0.2, 0.3]) ** 2,
                                   np.array([0.1, 0.2, 0.3]) ** 2)


def test_gauss_markov_is_deterministic_given_the_seed():
    current = GaussMarkovCurrent(mean=(0.1, 0.0, 0.0), time_constant=2.0, sigma=0.1)
    a = _run(current, np.random.default_rng(3), steps=50, dt=0.1, chains=2)
    b = _run(current, np.random.default_rng(3), steps=50, dt=0.1, chains=2)
    c = _run(current, np.random.default_rng(4), steps=50, dt=0.1, chains=2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    np.testing.assert_array_equal(current.initial(np.random.default_rng(9)),
                                  current.initial(np.random.default_rng(9)))


def test_gauss_markov_clipping_and_jax_parity(jnp64):
    import jax

    current = GaussMarkovCurrent(mean=(0.3, 0.0, 0.0), time_constant=1.0, sigma=1.0,
                                 max_speed=0.5)
    rng = np.random.default_rng(0)
    history = _run(current, rng, steps=100, dt=0.5, chains=50)
    assert np.all(np.linalg.norm(history, axis=-1) <= 0.5 + 1e-12)
    v, noise = rng.normal(size=(8, 3)), rng.normal(size=(8, 3))
    got = jax.jit(lambda v, n: current.step(v, 0.3, n, jnp64))(v, noise)
    np.testing.assert_allclose(np.asarray(got), current.step(v, 0.3, noise), rtol=1e-12)
    assert np.linalg.norm(current.initial(rng)) <= 0.5 + 1e-12


def test_constant_current():
    current = ConstantCurrent((0.1, 0.2, 0.0))
    np.testing.assert_array_equal(current.initial(), (0.1, 0.2, 0.0))
    np.testing.assert_array_equal(current.step(np.zeros((4, 3)), 0.1, np.ones((4, 3))),
                                  np.tile([0.1, 0.2, 0.0], (4, 1)))


# ------------------------------------------------------------------------------ config


def test_make_disturbance_and_current():
    assert make_disturbance({"type": "pt_adrc"}).dof == 5
    np.testing.assert_allclose(make_disturbance({"type": "drpsc_usv", "scale": 5}).value(2.0),
                               5 * drpsc_usv_disturbance().value(2.0))
    np.testing.assert_allclose(make_disturbance({"type": "empc", "c0": 0.2}).value(1.0),
                               empc_disturbance(0.2).value(1.0))
    d = make_disturbance({"type": "sinusoidal", "amplitude": [1, 2], "angular_rate": [0.1, 0.2]})
    assert d.amplitude.shape == (2, 1)
    assert make_disturbance({"type": "none", "dof": 3}).dof == 3
    assert isinstance(make_current({"type": "none"}), ConstantCurrent)
    gm = make_current({"type": "gauss_markov", "mean": [0, 0, 0], "time_constant": 10,
                       "sigma": 0.1, "max_speed": 1.0})
    assert isinstance(gm, GaussMarkovCurrent) and gm.max_speed == 1.0
    np.testing.assert_array_equal(make_current({"type": "constant", "velocity": [1, 0, 0]})
                                  .velocity, (1, 0, 0))


@pytest.mark.parametrize(
    ("builder", "spec", "match"),
    [
        (make_disturbance, {"type": "pt_adrc", "gain": 2}, "gain"),
        (make_disturbance, {"type": "empc"}, "c0"),
        (make_disturbance, {"type": "empc", "c0": -1}, "c0"),
        (make_disturbance, {"type": "sinusoidal", "amplitude": [1, 2], "angular_rate": [1]},
         "angular_rate"),
        (make_disturbance, {"type": "gust"}, "gust"),
        (make_current, {"type": "constant", "velocity": [1, 0]}, "velocity"),
        (make_current, {"type": "gauss_markov", "mean": [0, 0, 0], "time_constant": 0,
                        "sigma": 0.1}, "time_constant"),
        (make_current, {"type": "gauss_markov", "mean": [1, 0, 0], "time_constant": 1,
                        "sigma": 0.1, "max_speed": 0.5}, "max_speed"),
        (make_current, {"type": "gauss_markov", "mean": [0, 0, 0], "time_constant": 1,
                        "sigma": 0.1, "tau": 3}, "tau"),
        (make_current, {"type": "none", "velocity": [0, 0, 0]}, "velocity"),
    ],
)
def test_builders_reject_bad_specs(builder, spec, match):
    with pytest.raises(ValueError, match=match):
        builder(spec)
