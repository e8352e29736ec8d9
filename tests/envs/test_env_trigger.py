"""Trigger mode: Discrete(2) transmit decisions over the built-in base controller."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import auv_marl


def _run(env, decide, seed=0):
    """Run one episode with ``decide(step, agent) -> 0/1``; returns per-agent error series."""
    env.reset(seed=seed)
    errors = {a: [] for a in env.possible_agents}
    ones = {a: 0 for a in env.possible_agents}
    k = 0
    while env.agents:
        actions = {a: decide(k, a) for a in env.agents}
        for a, v in actions.items():
            ones[a] += int(v)
        _, rewards, _, _, infos = env.step(actions)
        for a, info in infos.items():
            errors[a].append(info["formation_error"])
            assert info["transmitted"] is bool(actions[a])
            cost = env.scenario.reward.comm + env.spec_core.cost_per_transmission
            expected = -cost * actions[a]
            assert info["reward_terms"]["comm"] == pytest.approx(expected)
        k += 1
    return errors, ones


def test_trigger_spaces():
    env = auv_marl.make_env("training_small", action_mode="trigger")
    for agent in env.possible_agents:
        space = env.action_space(agent)
        assert isinstance(space, gymnasium.spaces.Discrete) and space.n == 2
        assert space is env.action_space(agent) is env.action_space(env.possible_agents[0])
    control = auv_marl.make_env("training_small")
    assert env.observation_space("auv_1") == control.observation_space("auv_1")


@pytest.mark.parametrize("scenario", ["training_small", "stress_hetero_16"])
def test_transmissions_count_the_one_actions(scenario):
    env = auv_marl.make_env(scenario, action_mode="trigger", max_steps=120)
    rng = np.random.default_rng(1)
    table = rng.integers(0, 2, size=(200, len(env.possible_agents)))
    index = {a: i for i, a in enumerate(env.possible_agents)}
    _, ones = _run(env, lambda k, a: int(table[k, index[a]]))
    metrics = env.episode_metrics()
    assert metrics["transmissions"] == sum(ones.values()) > 0
    assert metrics["transmissions_per_agent"] == ones
    assert metrics["steps"] == 120


def test_control_mode_transmissions_count_positive_transmit_components():
    env = auv_marl.make_env("training_small", max_steps=50)
    env.reset(seed=0)
    rng = np.random.default_rng(2)
    count = 0
    while env.agents:
        actions = {a: rng.uniform(-1, 1, 5).astype(np.float32) for a in env.agents}
        count += sum(int(x[-1] > 0) for x in actions.values())
        env.step(actions)
    assert env.episode_metrics()["transmissions"] == count > 0


def test_silence_degrades_downstream_formation():
    """Chain leader → auv_1 → auv_2 → auv_3: without broadcasts auv_2 and auv_3 have no leader
    information, so their formation error must be far worse than with every broadcast."""
    env = auv_marl.make_env("training_small", action_mode="trigger")
    silent, _ = _run(env, lambda k, a: 0)
    talking, ones = _run(env, lambda k, a: 1)
    assert sum(ones.values()) == 3 * env.scenario.max_steps
    tail = env.scenario.max_steps // 2
    for agent in ("auv_2", "auv_3"):
        quiet = float(np.mean(silent[agent][-tail:]))
        loud = float(np.mean(talking[agent][-tail:]))
        assert loud < 2.0, (agent, loud)  # with messages the PD law holds the formation
        assert quiet > 3.0 * loud, (agent, quiet, loud)
    # auv_1 hears the leader directly: its own broadcasts do not matter to it
    assert np.mean(silent["auv_1"][-tail:]) == pytest.approx(np.mean(talking["auv_1"][-tail:]),
                                                              abs=0.2)


def test_silent_agents_never_learn_the_leader():
    env = auv_marl.make_env("training_small", action_mode="trigger", max_steps=30)
    env.reset(seed=0)
    while env.agents:
        views = env.local_views()
        assert not views["auv_2"].leader_known and not views["auv_3"].leader_known
        assert not views["auv_2"].messages["state"].valid.any()
        assert not views["auv_3"].messages["state"].valid.any()
        env.step({a: 0 for a in env.agents})
    env.reset(seed=0)
    for _ in range(10):
        env.step({a: 0 for a in env.agents})
    assert env.local_views()["auv_1"].leader_known  # the leader itself always broadcasts
