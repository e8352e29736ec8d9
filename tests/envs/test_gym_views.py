"""The single-agent Gymnasium views: TrackingEnv and CentralizedEnv."""

from __future__ import annotations

import dataclasses
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.utils.passive_env_checker import env_render_passive_checker

import auv_marl
from auv_marl.envs.gym_views import CentralizedEnv, TrackingEnv

IDS = ["auv_marl/Tracking-v0", "auv_marl/Centralized-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes(env_id):
    env = gymnasium.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("scenario", ["stress_hetero_16", "drpsc_auv_usv"])
def test_check_env_passes_for_heterogeneous_teams(scenario):
    env = CentralizedEnv(scenario, max_steps=20)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("env_id", IDS)
def test_rgb_array_render(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    env_render_passive_checker(env.unwrapped)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    env.close()
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_make_rollout_with_overrides(env_id):
    env = gymnasium.make(env_id, max_steps=12)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs) and isinstance(info, dict)
    env.action_space.seed(0)
    for k in range(12):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        assert type(reward) is float and np.isfinite(reward)
        if terminated:
            break
        assert truncated is (k == 11)
    assert terminated or "episode_metrics" in info


@pytest.mark.parametrize("env_id", IDS)
def test_seeded_determinism(env_id, helpers):
    def run(seed):
        env = gymnasium.make(env_id, max_steps=100)
        env.action_space.seed(1)
        records = [env.reset(seed=seed)]
        for _ in range(150):
            out = env.step(env.action_space.sample())
            records.append(out)
            if out[2] or out[3]:
                records.append(env.reset())
        return records

    a, b = run(5), run(5)
    helpers.assert_identical(a, b)
    assert helpers.digest(a) != helpers.digest(run(6))


def test_tracking_matches_the_parallel_env(helpers):
    """The view adds nothing: same seed and actions give the agent's FormationEnv results."""
    view = TrackingEnv(max_steps=50)
    par = auv_marl.make_env("tracking_single", max_steps=50)
    obs, _ = view.reset(seed=2)
    par_obs, _ = par.reset(seed=2)
    np.testing.assert_array_equal(obs, par_obs["auv_1"])
    rng = np.random.default_rng(0)
    while par.agents:
        action = rng.uniform(-1, 1, view.action_space.shape).astype(np.float32)
        o, r, te, tr, info = view.step(action)
        po, pr, pte, ptr, pinfo = par.step({"auv_1": action})
        helpers.assert_identical((o, r, te, tr, info),
                                 (po["auv_1"], pr["auv_1"], pte["auv_1"], ptr["auv_1"],
                                  pinfo["auv_1"]))
    assert view.observation_space is view.env.observation_space("auv_1")
    assert view.observation_space == par.observation_space("auv_1")


def test_tracking_scenario_is_a_single_vehicle_among_obstacles():
    view = TrackingEnv()
    scenario = view.env.scenario
    assert scenario.name == "tracking_single" and scenario.n_followers == 1
    assert scenario.terminate_on_collision and len(scenario.obstacles) >= 2
    assert view.env.spec_core.reference.climb_rate != 0  # a helix, not a circle
    assert view.action_space.shape == (5,) and view.observation_space.dtype == np.float32


def test_tracking_terminates_on_collision():
    base = auv_marl.load_scenario("tracking_single")
    sphere = base.obstacles[0]
    start = (*sphere["center"], 0.0)  # start inside the first sphere
    team = (dataclasses.replace(base.team[0], initial_states=(start,), initial_low=None,
                                initial_high=None),)
    view = TrackingEnv(dataclasses.replace(base, team=team))
    view.reset(seed=0)
    _, reward, terminated, truncated, info = view.step(np.zeros(5, np.float32))
    assert terminated and not truncated
    assert info["collided"] is True and info["reward_terms"]["collision"] < 0
    assert "episode_metrics" in info
    with pytest.raises(RuntimeError, match=r"episode has ended.*call reset\(\)"):
        view.step(np.zeros(5, np.float32))
    view.reset(seed=0)  # reset recovers


def test_tracking_rejects_teams():
    with pytest.raises(ValueError, match="expected 1"):
        TrackingEnv("training_small")


def test_tracking_reports_bad_actions():
    view = TrackingEnv()
    view.reset(seed=0)
    with pytest.raises(ValueError, match="auv_1.*not finite"):
        view.step(np.full(5, np.nan, np.float32))


def test_centralized_matches_the_parallel_env(helpers):
    view = CentralizedEnv("training_small", max_steps=40)
    par = auv_marl.make_env("training_small", max_steps=40)
    obs, _ = view.reset(seed=4)
    par_obs, _ = par.reset(seed=4)
    agents = par.possible_agents
    np.testing.assert_array_equal(obs, np.concatenate([par_obs[a] for a in agents]))
    n, m1 = len(agents), par.action_space(agents[0]).shape[0]
    assert view.action_space.shape == (n * m1,)
    assert view.observation_space.shape == (n * par.spec_core.obs_dim,)
    rng = np.random.default_rng(0)
    steps = 0
    while par.agents:
        flat = rng.uniform(-1, 1, view.action_space.shape).astype(np.float32)
        o, r, te, tr, info = view.step(flat)
        blocks = flat.reshape(n, m1)
        po, pr, pte, ptr, pinfo = par.step({a: blocks[i] for i, a in enumerate(agents)})
        steps += 1
        np.testing.assert_array_equal(o, np.concatenate([po[a] for a in agents]))
        assert r == pytest.approx(sum(pr.values()), abs=1e-12)  # the team SUM
        assert te is any(pte.values()) and tr is any(ptr.values())
        helpers.assert_identical(info["agents"], pinfo)
        assert info["reward_terms"]["formation"] == pytest.approx(
            sum(i["reward_terms"]["formation"] for i in pinfo.values()))
    assert steps == 40 and tr and "episode_metrics" in info
    with pytest.raises(RuntimeError, match=r"episode has ended.*call reset\(\)"):
        view.step(np.zeros(view.action_space.shape, np.float32))


def test_centralized_rejects_a_wrong_shape():
    view = CentralizedEnv("training_small")
    view.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        view.step(np.zeros(5, np.float32))
