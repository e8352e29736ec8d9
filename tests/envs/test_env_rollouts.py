"""Long random and extreme-action rollouts: observations stay in their space and finite.

The plan below spreads at least 10⁵ agent-steps over every bundled scenario (plus a 16-agent
training_small), half with uniform random actions and half with corner-of-box actions (every
component ±1, the transmit bit included), so saturation, maximal transmission and maximal
silence are all exercised.
"""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest

import auv_marl

# env steps per action kind; scenarios not named here get DEFAULT_STEPS
STEPS = {"stress_hetero_16": 1200, "training_small": 600, "lmi_spiral_delay": 600,
         "tracking_single": 600}
DEFAULT_STEPS = 400
# (scenario, overrides, env steps per action kind): every bundled scenario, plus a big team
PLAN = [(name, {}, STEPS.get(name, DEFAULT_STEPS)) for name in auv_marl.list_scenarios()]
PLAN.append(("training_small", {"n_followers": 16}, 1400))
KINDS = ("random", "extreme")
MIN_TOTAL_AGENT_STEPS = 100_000


def _n_agents(scenario, overrides):
    return auv_marl.load_scenario(scenario, **overrides).n_followers


def test_plan_has_enough_agent_steps():
    total = sum(_n_agents(s, o) * steps * len(KINDS) for s, o, steps in PLAN)
    assert total >= MIN_TOTAL_AGENT_STEPS


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize(("scenario", "overrides", "steps"), PLAN,
                         ids=[f"{s}-{o.get('n_followers', 'default')}" for s, o, _ in PLAN])
def test_observations_stay_in_space(scenario, overrides, steps, kind, helpers):
    env = auv_marl.make_env(scenario, max_steps=200, **overrides)
    obs_space = env.observation_space(env.possible_agents[0])
    rng = np.random.default_rng(zlib.crc32(f"{scenario}-{kind}".encode()))
    observations, _ = env.reset(seed=1)
    agent_steps = 0
    episodes = 1
    for _ in range(steps):
        if not env.agents:
            observations, _ = env.reset()
            episodes += 1
        stacked = np.stack(list(observations.values()))
        assert stacked.dtype == np.float32 and stacked.shape[1:] == obs_space.shape
        assert np.all(np.isfinite(stacked)), f"{scenario}: non-finite observation"
        inside = np.all((stacked >= obs_space.low) & (stacked <= obs_space.high), axis=1)
        assert inside.all(), f"{scenario}: {np.flatnonzero(~inside)} outside the space"
        first = next(iter(observations))
        assert obs_space.contains(observations[first]), f"{scenario} {first}: not contained"
        actions = helpers.sample_actions(env, rng, kind)
        observations, rewards, terminations, truncations, infos = env.step(actions)
        agent_steps += len(actions)
        assert set(observations) == set(rewards) == set(terminations) == set(truncations) \
            == set(infos) == set(actions)
        share = env.scenario.reward.team_share
        own = {a: math.fsum(infos[a]["reward_terms"].values()) for a in actions}
        team_mean = math.fsum(own.values()) / len(own)
        for agent in actions:
            reward = rewards[agent]
            # reward = (1 − β)·own terms + β·team mean (β = reward.team_share)
            expected = (1.0 - share) * own[agent] + share * team_mean
            assert reward == pytest.approx(expected, rel=1e-9, abs=1e-9)
            assert type(reward) is float and math.isfinite(reward), (agent, reward)
            assert type(terminations[agent]) is bool and type(truncations[agent]) is bool
            info = infos[agent]
            assert info["numerical_failure"] is False, f"{scenario}: {info.get('failure')}"
            terms = info["reward_terms"]
            assert set(terms) == {"formation", "obstacle", "collision", "comm", "effort"}
            assert all(type(v) is float and v <= 0.0 for v in terms.values()), terms
            assert info["transmitted"] is bool(actions[agent][-1] > 0)
    assert agent_steps == steps * len(env.possible_agents)
    assert episodes >= 2  # the rollout crossed at least one reset
