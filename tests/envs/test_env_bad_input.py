"""Bad actions raise ValueError naming the agent; finite out-of-range actions are clipped."""

from __future__ import annotations

import numpy as np
import pytest

import auv_marl


@pytest.fixture
def env():
    env = auv_marl.make_env("training_small", max_steps=20)
    env.reset(seed=0)
    return env


def _good(env):
    return {a: np.zeros(env.action_space(a).shape, np.float32) for a in env.agents}


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("index", [0, -1])  # a control component and the transmit component
def test_non_finite_action_is_rejected(env, bad, index):
    actions = _good(env)
    actions["auv_2"][index] = bad
    before = env.state()
    with pytest.raises(ValueError, match=r"'auv_2'.*not finite"):
        env.step(actions)
    np.testing.assert_array_equal(env.state(), before)  # nothing happened
    env.step(_good(env))  # and the env is still usable


@pytest.mark.parametrize("shape", [(), (4,), (6,), (5, 1), (1, 5)])
def test_wrong_shape_is_rejected(env, shape):
    actions = _good(env)
    actions["auv_3"] = np.zeros(shape, np.float32)
    with pytest.raises(ValueError, match=r"'auv_3'.*shape"):
        env.step(actions)


def test_unknown_agent_is_rejected(env):
    actions = _good(env)
    actions["auv_9"] = actions["auv_1"]
    with pytest.raises(ValueError, match="'auv_9'.*unknown"):
        env.step(actions)


def test_missing_agent_is_rejected(env):
    actions = _good(env)
    del actions["auv_2"]
    with pytest.raises(ValueError, match="'auv_2'"):
        env.step(actions)


def test_non_dict_actions_are_rejected(env):
    with pytest.raises(ValueError, match="dict"):
        env.step([np.zeros(5)] * 3)


def test_finished_agents_are_rejected(env):
    while env.agents:
        _, _, _, truncations, _ = env.step(_good(env))
    assert all(truncations.values())
    zero = np.zeros(env.action_space("auv_1").shape, np.float32)
    with pytest.raises(ValueError, match="'auv_1'.*done"):
        env.step({a: zero for a in env.possible_agents})
    with pytest.raises(ValueError):
        env.step({})


def test_step_before_reset_is_an_error():
    env = auv_marl.make_env("training_small")
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})


@pytest.mark.parametrize("scenario", ["training_small", "stress_hetero_16", "drpsc_auv_usv"])
def test_out_of_range_actions_are_clipped(scenario, helpers):
    """A finite action outside [-1, 1] gives exactly the result of the clipped action."""
    wild = auv_marl.make_env(scenario, max_steps=40)
    tame = auv_marl.make_env(scenario, max_steps=40)
    wild.reset(seed=3)
    tame.reset(seed=3)
    rng = np.random.default_rng(0)
    for k in range(30):
        raw = {a: rng.uniform(-50, 50, wild.action_space(a).shape) for a in wild.agents}
        clipped = {a: np.clip(x, -1.0, 1.0) for a, x in raw.items()}
        helpers.assert_identical(wild.step(raw), tame.step(clipped), f"step {k}")
    # and saturation was really reached: the applied inputs sit at the limits
    applied = np.concatenate([np.abs(x).ravel() / np.broadcast_to(g.input_limit, x.shape).ravel()
                              for g, x in zip(wild.spec_core.groups, wild.core_state.applied,
                                              strict=True)])
    assert np.isclose(applied.max(), 1.0)


def test_control_changes_the_motion(helpers):
    """A test that fails if actions were ignored: full thrust differs from zero input."""
    a = auv_marl.make_env("training_small")
    b = auv_marl.make_env("training_small")
    a.reset(seed=0)
    b.reset(seed=0)
    ones = {x: np.ones(a.action_space(x).shape, np.float32) for x in a.agents}
    zeros = {x: np.zeros(a.action_space(x).shape, np.float32) for x in a.agents}
    for _ in range(5):
        a.step(ones)
        b.step(zeros)
    assert not np.allclose(a.state(), b.state())


@pytest.mark.parametrize("bad", [2, -1, 0.5, np.nan, np.array([0, 1]), "1", None])
def test_trigger_mode_rejects_values_other_than_0_and_1(bad):
    env = auv_marl.make_env("training_small", action_mode="trigger", max_steps=20)
    env.reset(seed=0)
    actions = {a: 0 for a in env.agents}
    actions["auv_3"] = bad
    with pytest.raises(ValueError, match="'auv_3'"):
        env.step(actions)


@pytest.mark.parametrize("good", [0, 1, np.int64(1), np.array(0), np.array([1]), 1.0])
def test_trigger_mode_accepts_0_and_1(good):
    env = auv_marl.make_env("training_small", action_mode="trigger", max_steps=20)
    env.reset(seed=0)
    actions = {a: 0 for a in env.agents}
    actions["auv_3"] = good
    _, _, _, _, infos = env.step(actions)
    assert infos["auv_3"]["transmitted"] is (int(np.asarray(good).reshape(())) == 1)
