"""PettingZoo API conformance of FormationEnv for every bundled scenario and team size."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test
from pettingzoo.utils.conversions import parallel_to_aec

import auv_marl
from auv_marl.envs import FormationEnv

SCENARIOS = auv_marl.list_scenarios()
FAST = 60


def test_bundled_scenarios_are_listed_and_registered():
    assert {"training_small", "tracking_single", "stress_hetero_16"} <= set(SCENARIOS)
    ids = auv_marl.list_env_ids()
    assert ids[0] == auv_marl.FORMATION_ID
    assert len(ids) == len(SCENARIOS) + 1 and len(set(ids)) == len(ids)
    for env_id in ids[1:]:
        env = auv_marl.make_env(env_id, max_steps=5)
        assert isinstance(env, FormationEnv)
    env = auv_marl.make_env(auv_marl.FORMATION_ID, scenario="lmi_spiral_delay", max_steps=5)
    assert env.scenario.name == "lmi_spiral_delay"


def test_unknown_env_id_is_rejected_with_the_id():
    with pytest.raises(ValueError, match="auv_marl/Nope-v0"):
        auv_marl.make_env("auv_marl/Nope-v0")


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_parallel_api(scenario):
    env = auv_marl.make_env(scenario, max_steps=FAST)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(env, num_cycles=FAST + 10)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_aec_api(scenario):
    env = parallel_to_aec(auv_marl.make_env(scenario, max_steps=FAST))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        api_test(env, num_cycles=FAST + 10)


@pytest.mark.parametrize("n_followers", [2, 4, 8, 16])
def test_api_for_team_sizes(n_followers):
    env = auv_marl.make_env("training_small", n_followers=n_followers, max_steps=FAST)
    assert len(env.possible_agents) == n_followers
    assert env.possible_agents == [f"auv_{k}" for k in range(1, n_followers + 1)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(env, num_cycles=FAST + 10)
        api_test(
            parallel_to_aec(
                auv_marl.make_env("training_small", n_followers=n_followers, max_steps=FAST)
            ),
            num_cycles=FAST + 10,
        )


def test_trigger_mode_api():
    env = auv_marl.make_env("training_small", action_mode="trigger", max_steps=FAST)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(env, num_cycles=FAST + 10)


@pytest.mark.parametrize("scenario", ["training_small", "stress_hetero_16", "drpsc_auv_usv"])
def test_parallel_seed(scenario):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_seed_test(lambda: auv_marl.make_env(scenario, max_steps=FAST), num_cycles=FAST)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_spaces_are_cached_shared_and_well_formed(scenario):
    env = auv_marl.make_env(scenario, max_steps=FAST)
    first = env.possible_agents[0]
    for agent in env.possible_agents:
        assert env.observation_space(agent) is env.observation_space(agent)
        assert env.action_space(agent) is env.action_space(agent)
        # one shared space object for the team (parameter sharing, SuperSuit)
        assert env.observation_space(agent) is env.observation_space(first)
        assert env.action_space(agent) is env.action_space(first)
    obs_space = env.observation_space(first)
    act_space = env.action_space(first)
    assert isinstance(obs_space, gymnasium.spaces.Box) and obs_space.dtype == np.float32
    assert obs_space.shape == (env.spec_core.obs_dim,)
    clip = env.scenario.sensing.clip
    assert np.all(obs_space.low == -clip) and np.all(obs_space.high == clip)
    assert isinstance(act_space, gymnasium.spaces.Box) and act_space.dtype == np.float32
    assert act_space.shape == (env.spec_core.max_input_dim + 1,)
    assert np.all(act_space.low == -1.0) and np.all(act_space.high == 1.0)
    # spaces survive a reset unchanged
    env.reset(seed=0)
    assert env.observation_space(first) is obs_space and env.action_space(first) is act_space


@pytest.mark.parametrize("scenario", ["training_small", "stress_hetero_16"])
def test_state_is_in_state_space(scenario):
    env = auv_marl.make_env(scenario, max_steps=FAST)
    env.reset(seed=0)
    for _ in range(5):
        state = env.state()
        assert state.dtype == np.float32 and state.shape == env.state_space.shape
        assert np.all(np.isfinite(state))
        env.step({a: env.action_space(a).sample() for a in env.agents})
    # time is the last component
    assert env.state()[-1] == pytest.approx(5 * env.scenario.dt)


def test_render_rgb_array_frame():
    env = auv_marl.make_env("training_small", render_mode="rgb_array", max_steps=FAST)
    env.reset(seed=0)
    env.step({a: env.action_space(a).sample() for a in env.agents})
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 0  # something was drawn
    env.close()
    env.close()


def test_render_needs_reset_and_frames_do_not_depend_on_earlier_episodes():
    def frame_after_reset(env, seed):
        env.reset(seed=seed)
        return env.render()

    fresh = auv_marl.make_env("training_small", render_mode="rgb_array")
    with pytest.raises(RuntimeError, match=r"reset\(\)"):
        fresh.render()
    used = auv_marl.make_env("training_small", render_mode="rgb_array")
    used.reset(seed=0)
    for _ in range(30):
        used.step({a: used.action_space(a).sample() for a in used.agents})
        used.render()
    assert np.array_equal(frame_after_reset(fresh, 1), frame_after_reset(used, 1)), (
        "trails of the previous episode were drawn into the new one")


def test_human_render_returns_none():
    import matplotlib

    matplotlib.use("Agg")
    env = auv_marl.make_env("training_small", render_mode="human", max_steps=FAST)
    env.reset(seed=0)
    assert env.render() is None
    env.close()


@pytest.mark.parametrize("scenario", ["training_small", "pt_adrc_spiral_dive", "lmi_spiral_delay"])
def test_metadata_names_the_scenario_and_plays_at_real_time(scenario):
    env = auv_marl.make_env(scenario)
    assert env.metadata["name"] == auv_marl.registry.scenario_env_id(scenario)
    assert env.metadata["render_fps"] == max(1, round(1.0 / env.scenario.dt))
    assert type(env).metadata["name"] == "auv_marl/Formation-v0", "the class default stays"


def test_gymnasium_make_with_the_module_prefix_needs_no_import():
    """Gymnasium >= 1.0 loads no plugins; ``"auv_marl:<id>"`` imports the package itself."""
    import subprocess
    import sys

    code = ("import gymnasium, sys; env = gymnasium.make('auv_marl:auv_marl/Tracking-v0'); "
            "env.reset(seed=0); assert 'auv_marl' in sys.modules; "
            "print(type(env.unwrapped).__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "TrackingEnv"


def test_bad_constructor_arguments_are_rejected():
    with pytest.raises(ValueError, match="action_mode"):
        auv_marl.make_env("training_small", action_mode="torque")
    with pytest.raises(ValueError, match="render_mode"):
        auv_marl.make_env("training_small", render_mode="ascii")
    with pytest.raises(ValueError, match="backend"):
        auv_marl.make_env("training_small", backend="torch")
    with pytest.raises(ValueError, match="base_controller"):
        FormationEnv("training_small", action_mode="trigger")
