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
    with pytest.raises(RuntimeError, match=r"episode has ended \(terminated or truncated\); "
                       r"call reset\(\)"):
        env.step({a: zero for a in env.possible_agents})
    with pytest.raises(RuntimeError, match=r"call reset\(\)"):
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


def _unchanged_after(env, step):
    """``step`` raises ValueError and leaves state, observations, agents and step count alone."""
    before = (env.state().copy(), [a for a in env.agents], int(env.core_state.step))
    with pytest.raises(ValueError) as caught:
        step()
    assert np.array_equal(env.state(), before[0]) and env.agents == before[1]
    assert int(env.core_state.step) == before[2]
    return str(caught.value)


@pytest.mark.parametrize(
    "bad",
    [["0.5"] * 5, np.array(["0.5"] * 5), np.zeros(5, complex), np.ones(5, bool), object(),
     {"u": 1.0}, "abc", [[0.0, 1.0], [0.0]], None],
    ids=["str-list", "str-array", "complex", "bool", "object", "dict", "str", "ragged", "None"],
)
def test_non_numeric_control_actions_name_the_agent(env, bad):
    actions = _good(env)
    actions["auv_2"] = bad
    message = _unchanged_after(env, lambda: env.step(actions))
    assert "'auv_2'" in message


@pytest.mark.parametrize("bad", [True, np.True_, np.array([True]), "1", 7, 0.5, [0, 1], None])
def test_trigger_actions_must_be_the_int_0_or_1(bad):
    env = auv_marl.make_env("training_small", action_mode="trigger", max_steps=20)
    env.reset(seed=0)
    actions = {a: 0 for a in env.agents}
    actions["auv_3"] = bad
    message = _unchanged_after(env, lambda: env.step(actions))
    assert "'auv_3'" in message and "0 or 1" in message
    env.step({a: np.int64(1) for a in env.agents})  # ints of any width are fine


@pytest.mark.parametrize("seed", [True, -1, 1.5, "3"])
def test_reset_seed_must_be_a_non_negative_int(env, seed):
    with pytest.raises(ValueError, match=rf"seed must be None or an int >= 0, got {seed!r}"):
        env.reset(seed=seed)
    env.reset(seed=np.int64(3))


def test_returned_observations_and_views_cannot_change_the_env(env):
    obs, *_ = env.step(_good(env))
    reference = {a: v.observation.copy() for a, v in env.local_views().items()}
    obs["auv_1"][:] = 123.0
    views = env.local_views()
    assert all(np.array_equal(views[a].observation, reference[a]) for a in views)
    state = env.state().copy()
    for field in ("state", "applied", "input_limit", "position", "desired_position",
                  "desired_velocity", "observation", "obstacle_distances"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(views["auv_1"], field)[...] = 0.0
    message = next(iter(views["auv_1"].messages.values()))
    with pytest.raises(ValueError, match="read-only"):
        message.payload[...] = 0.0
    assert np.array_equal(env.state(), state)


def test_local_views_of_an_unknown_agent_is_an_error(env):
    with pytest.raises(ValueError, match="unknown agent 'bogus'"):
        env.local_views(agents=["bogus"])
    assert set(env.local_views(agents=["auv_2"])) == {"auv_2"}


def test_state_beyond_the_float32_range_is_a_numerical_failure(env):
    huge = env.core_state._replace(
        groups=tuple(np.full_like(np.asarray(g), 3.9e226) for g in env.core_state.groups))
    assert env._numerical_failure(huge) == "state of auv_1, auv_2, auv_3 is not finite in float32"
    assert env._numerical_failure(env.core_state) == ""
