"""Lyapunov backstepping tracking of the underactuated 5-DOF AUV ([LYAP-OPT]) on PT-ADRC."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import auv_marl
from auv_marl.baselines import lyapunov  # noqa: F401  (registers the policy)
from auv_marl.baselines.policy import make_policy
from auv_marl.evaluation.spread import PerturbedStarts, rate
from auv_marl.rollout import run_episode

STEPS = 300  # 3 s of the spiral dive (dt = 0.01 s)
SWEEP_STEPS = 300  # the tracked point converges with rate ≈ k_e = 0.5 1/s
STARTS = PerturbedStarts()  # 10 episode seeds, initial positions jittered by 1e-6 m


def test_tracks_the_spiral_dive_and_zero_policy_does_not():
    """Final true formation error < 1.5 m after 3 s, and < 0.6 × the zero policy's, in ≥ 9 of
    10 perturbed starts (paired); the zero policy (negative control) ends above 1.5 m in ≥ 9."""
    env = auv_marl.make_env("pt_adrc_spiral_dive", max_steps=STEPS, **STARTS.overrides())
    tracked, zero = [], []
    for seed in STARTS.seeds:
        tracked.append(run_episode(env, make_policy("lyapunov_backstepping"), seed=seed))
        zero.append(run_episode(env, make_policy("zero"), seed=seed))
    holds = rate([t["numerical_failure"] == "" and t["final_formation_error"] < 1.5
                  and t["final_formation_error"] < 0.6 * z["final_formation_error"]
                  for t, z in zip(tracked, zero)])
    assert holds["holds"] >= 9, holds
    assert rate([z["final_formation_error"] > 1.5 for z in zero])["holds"] >= 9


@pytest.mark.slow
def test_final_error_scales_with_delta():
    """[LYAP-OPT]: the error converges to a ball ∝ ‖δ‖. On the nominal plant the vehicle pinned to
    the leader ends at distance ‖δ‖ (the tracked point δ ahead converges), and the team's mean
    final error grows in proportion to ‖δ‖ over δ = 0.5, 1, 2 m: both in ≥ 9 of 10 perturbed
    starts (slow: 30 runs; ``auv-marl reproduce lyap-opt`` reports the same claims over its
    starts as ``pinned_error_is_delta`` and ``error_proportional_to_delta``)."""
    scenario = auv_marl.load_scenario("pt_adrc_spiral_dive")
    team = tuple(dataclasses.replace(g, disturbance=None) for g in scenario.team)
    env = auv_marl.make_env(dataclasses.replace(scenario, team=team), max_steps=SWEEP_STEPS,
                            **STARTS.overrides())
    deltas = np.array([0.5, 1.0, 2.0])

    def scales(seed):
        pinned, team_mean = [], []
        for delta in deltas:
            policy = make_policy("lyapunov_backstepping", delta=(delta, 0.0, 0.0))
            if run_episode(env, policy, seed=seed)["numerical_failure"] != "":
                return False
            final = policy.stats()["final_tracking_error"]
            pinned.append(final["auv_1"])
            team_mean.append(np.mean(list(final.values())))
        ratios = np.array(team_mean) / deltas
        return bool(np.all(np.abs(np.array(pinned) - deltas) <= 0.05 * deltas)
                    and np.all(np.diff(team_mean) > 0)
                    and ratios.max() / ratios.min() < 1.25)  # up to the leader-estimate lag

    holds = rate([scales(seed) for seed in STARTS.seeds])
    assert holds["holds"] >= 9, holds


def test_needs_auv5():
    env = auv_marl.make_env("empc_obstacle_free", max_steps=5)
    with pytest.raises(ValueError, match="auv5"):
        make_policy("lyapunov_backstepping").reset(env, 0)


def test_rejects_bad_delta():
    with pytest.raises(ValueError, match="delta"):
        make_policy("lyapunov_backstepping", delta=(0.1, 0.2))
    with pytest.raises(ValueError, match="ahead"):
        make_policy("lyapunov_backstepping", delta=(0.0, 0.0, -0.05))
