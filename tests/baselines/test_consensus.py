"""The delayed dual-topology consensus law of SPEC §2 (eq. 18) in closed loop."""

import dataclasses

import pytest

import auv_marl
from auv_marl.baselines.consensus import LMIConsensus
from auv_marl.evaluation.reproduce_lmi import _full_auv, run_consensus
from auv_marl.scenario import load_scenario

STEPS = 240  # 120 s of the paper's 1000 s


def test_consensus_shrinks_the_error_without_leaving_u_and_zero_gains_do_not():
    run = run_consensus("lmi_spiral_delay", STEPS, seed=0)
    assert run["input_set_violations"] == 0
    assert run["final_error"] < 0.6 * run["initial_error"]
    idle = run_consensus("lmi_spiral_delay", STEPS, seed=0, k_p=0.0, k_v=0.0)
    assert idle["final_error"] > 0.9 * idle["initial_error"], "zero gains must not converge"


def test_large_gains_activate_s_u_but_never_leave_u():
    run = run_consensus("lmi_spiral_delay", 60, seed=0, k_p=0.1, k_v=4.0)
    assert run["projection_active"] > 0
    assert run["input_set_violations"] == 0


def test_same_law_drives_the_nonlinear_auv_through_computed_torque():
    run = run_consensus(_full_auv(), STEPS, seed=0)
    assert run["numerical_failure"] == ""
    assert run["final_error"] < 0.6 * run["initial_error"]


def test_reset_names_what_the_scenario_lacks():
    env = auv_marl.make_env("training_small")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="channels 'position' and 'velocity'"):
        LMIConsensus().reset(env, 0)
    scenario = load_scenario("lmi_spiral_delay")
    channels = list(scenario.comm.channels)
    channels[0] = dataclasses.replace(channels[0], graph={
        "laplacian": [[0] * 5] * 5, "leader_pinning": [1, 0, 0, 0, 0]})
    cut = dataclasses.replace(scenario, comm=dataclasses.replace(scenario.comm,
                                                                 channels=tuple(channels)))
    env = auv_marl.make_env(cut)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not reachable"):
        LMIConsensus().reset(env, 0)


def test_yaw_consensus_takes_the_short_way_across_pi():
    """Leader at ψ = π − 0.1, follower at −π + 0.1: the yaw term must be −0.2 (not +6.08)."""
    from collections import deque
    from types import SimpleNamespace

    import numpy as np

    held = SimpleNamespace(senders=np.array([0]), payload=np.array([[0, 0, 0, 0, np.pi - 0.1,
                                                                     0, 0, 0, 0, 0]], float),
                           age_steps=np.array([0]), valid=np.array([True]),
                           weights=np.array([1.0]))
    view = SimpleNamespace(messages={"position": held}, index=0)
    own = np.zeros(10)
    own[4] = -np.pi + 0.1
    policy = LMIConsensus()
    policy._counts = {"stale_dropped": 0}
    term = policy._consensus(view, "position", deque([own]), np.zeros((1, 10)), slice(0, 5))
    assert term[4] == pytest.approx(-0.2)
