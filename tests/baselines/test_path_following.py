"""Cooperative path following with γ-only, event-triggered exchange (SPEC §5)."""

from __future__ import annotations

import pytest

import auv_marl
from auv_marl.baselines import path_following  # noqa: F401  (registers the policy)
from auv_marl.baselines.policy import make_policy
from auv_marl.cli import run_episode

STEPS = 350


def _run(**params):
    env = auv_marl.make_env("coop_path_following")
    policy = make_policy("coop_path_following", transient_s=20.0, **params)
    metrics = run_episode(env, policy, seed=0, steps=STEPS)
    return metrics, policy.stats()


@pytest.fixture(scope="module")
def runs():
    return {"periodic": _run(periodic=1), "event": _run(threshold=0.1),
            "uncoordinated": _run(periodic=1, k_coord=0.0, k_wait=0.0)}


def test_coordination_converges_with_few_messages(runs):
    _, periodic = runs["periodic"]
    _, event = runs["event"]
    assert periodic["coordination_rms_after_transient"] < 0.05
    assert event["coordination_rms_after_transient"] < 0.15  # ~ the trigger threshold
    assert event["messages"] < 0.2 * periodic["messages"]


def test_without_coordination_gammas_stay_apart(runs):
    _, stats = runs["uncoordinated"]
    assert stats["coordination_rms_after_transient"] > 1.0


def test_vehicles_reach_their_paths_and_zero_policy_does_not(runs):
    metrics, _ = runs["event"]
    env = auv_marl.make_env("coop_path_following")
    zero = run_episode(env, make_policy("zero"), seed=0, steps=STEPS)
    # the formation error contains the common along-path lag (γ̇ → v_d fixes no absolute time)
    assert metrics["final_formation_error"] < 3.0
    assert zero["final_formation_error"] > 3.0


def test_needs_kinematic_auvs():
    env = auv_marl.make_env("pt_adrc_spiral_dive", max_steps=5)
    with pytest.raises(ValueError, match="kinematic_auv"):
        make_policy("coop_path_following").reset(env, 0)
