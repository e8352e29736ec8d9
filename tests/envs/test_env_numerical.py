"""A diverging integration ends the episode cleanly with ``numerical_failure``."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
import yaml

import auv_marl
from auv_marl.scenario import SCENARIO_DIR

TINY_MASS = {"m11": 0.01, "m22": 0.01, "m33": 0.01, "m55": 0.01, "m66": 0.01}


def _diverging_scenario():
    """pt_adrc with 10 g "masses" and dt = 0.5 s: RK4 on the stiff dynamics blows up."""
    base = auv_marl.load_scenario("pt_adrc_spiral_dive")
    team = (dataclasses.replace(base.team[0], params=TINY_MASS),)
    return dataclasses.replace(base, team=team, dt=0.5, max_steps=50)


def _full_thrust(env):
    return {a: np.ones(env.action_space(a).shape, np.float32) for a in env.agents}


def _run_to_failure(env):
    """Step with full thrust until the episode ends; returns (steps, last step outputs)."""
    last_obs, _ = env.reset(seed=0)
    steps = 0
    while env.agents:
        previous = {a: o.copy() for a, o in last_obs.items()}
        out = env.step(_full_thrust(env))
        last_obs = out[0]
        steps += 1
    return steps, previous, out


def test_diverging_scenario_terminates_with_numerical_failure():
    env = auv_marl.make_env(_diverging_scenario())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # numpy overflow on the way out
        steps, previous, (obs, rewards, terminations, truncations, infos) = _run_to_failure(env)
    assert steps < env.scenario.max_steps  # it ended early, not by truncation
    assert set(infos) == set(env.possible_agents)
    for agent in env.possible_agents:
        assert infos[agent]["numerical_failure"] is True
        assert "not finite" in infos[agent]["failure"]
        assert terminations[agent] is True and truncations[agent] is False
        assert rewards[agent] == 0.0 and type(rewards[agent]) is float
        assert np.all(np.isfinite(obs[agent]))
        assert env.observation_space(agent).contains(obs[agent])
        # the last finite observation is returned
        np.testing.assert_array_equal(obs[agent], previous[agent])
        assert infos[agent]["episode_metrics"]["numerical_failure"]
    assert env.agents == []
    # the env keeps its last finite state (float64; it may exceed the float32 range)
    assert all(np.all(np.isfinite(x)) for x in env.core_state.groups)
    assert env.episode_metrics()["numerical_failure"] == infos["auv_1"]["failure"]
    with pytest.raises(RuntimeError, match=r"ended \(numerical failure: .*\); call reset\(\)"):
        env.step({a: np.zeros(6, np.float32) for a in env.possible_agents})
    # reset recovers
    observations, _ = env.reset(seed=1)
    assert env.agents == env.possible_agents and all(np.isfinite(o).all()
                                                      for o in observations.values())


def test_nominal_masses_do_not_fail():
    """Control: the same run with the nominal WL-2 masses stays finite (so the test above is
    about the masses, not a broken scenario)."""
    base = _diverging_scenario()
    scenario = dataclasses.replace(base, team=(dataclasses.replace(base.team[0], params={}),),
                                   dt=0.05)
    env = auv_marl.make_env(scenario)
    steps, _, (_, _, terminations, truncations, infos) = _run_to_failure(env)
    assert steps == scenario.max_steps and all(truncations.values())
    assert not any(i["numerical_failure"] for i in infos.values())


def test_diverging_yaml_scenario(tmp_path):
    """The same through a YAML file (params override of the vehicle group)."""
    data = yaml.safe_load((SCENARIO_DIR / "pt_adrc_spiral_dive.yaml").read_text())
    data["dt"] = 0.5
    data["max_steps"] = 50
    data["team"][0]["params"] = TINY_MASS
    path = tmp_path / "diverging.yaml"
    path.write_text(yaml.safe_dump(data))
    env = auv_marl.make_env(str(path))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        _, _, (_, _, terminations, _, infos) = _run_to_failure(env)
    assert all(terminations.values())
    assert all(i["numerical_failure"] is True for i in infos.values())


def test_numerical_failure_is_reported_not_warned():
    env = auv_marl.make_env(_diverging_scenario())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _, _, (_, _, _, _, infos) = _run_to_failure(env)
    assert all(i["numerical_failure"] is True for i in infos.values())
