"""The delayed dual-topology consensus law of [LMI] (eq. 18) in closed loop."""

import dataclasses

import pytest

import auv_marl
from auv_marl.baselines.consensus import LMIConsensus
from auv_marl.evaluation.reproduce_lmi import full_auv_held_torque, run_consensus
from auv_marl.evaluation.spread import PerturbedStarts, rate
from auv_marl.scenario import load_scenario

STEPS = 240  # 120 s of the paper's 1000 s
STARTS = PerturbedStarts()  # 10 episode seeds, initial positions jittered by 1e-6 m


def test_consensus_shrinks_the_error_without_leaving_u_and_zero_gains_do_not():
    """Within 120 s the consensus error falls below 60 % of its initial value with every
    command inside U, in ≥ 9 of 10 perturbed starts; with zero gains (negative control) the
    claim holds in ≤ 1."""
    def shrinks(run):
        return run["input_set_violations"] == 0 and run["final_error"] < 0.6 * run["initial_error"]

    law = rate([shrinks(run_consensus("lmi_spiral_delay", STEPS, seed, jitter=STARTS.jitter))
                for seed in STARTS.seeds])
    idle = rate([shrinks(run_consensus("lmi_spiral_delay", STEPS, seed, jitter=STARTS.jitter,
                                       k_p=0.0, k_v=0.0)) for seed in STARTS.seeds])
    assert law["holds"] >= 9, law
    assert idle["holds"] <= 1, idle


def test_large_gains_activate_s_u_but_never_leave_u():
    run = run_consensus("lmi_spiral_delay", 60, seed=0, k_p=0.1, k_v=4.0)
    assert run["projection_active"] > 0
    assert run["input_set_violations"] == 0


def test_same_law_drives_the_nonlinear_auv_through_computed_torque():
    run = run_consensus(full_auv_held_torque(), STEPS, seed=0)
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
    policy._counts, policy.sampling_steps = {"stale_dropped": 0}, 1
    term = policy._consensus(view, "position", deque([own]), np.zeros((1, 10)), slice(0, 5))
    assert term[4] == pytest.approx(-0.2)


def _in_formation():
    """lmi_spiral_delay with every follower exactly at its slot, moving with the leader."""
    import numpy as np

    scenario = load_scenario("lmi_spiral_delay")
    env = auv_marl.make_env(scenario)
    env.reset(seed=0)
    ref = env.spec_core.reference.sample(0.0)
    offsets = env.spec_core.formation.offsets(0.0, 0.0, np)
    rows = tuple(
        tuple(float(v) for v in np.concatenate([
            np.asarray(ref.position) + d, [0.0, float(ref.heading)],
            np.asarray(ref.velocity), [0.0, float(ref.yaw_rate)]]))
        for d in offsets
    )
    group = dataclasses.replace(scenario.team[0], initial_states=rows)
    return dataclasses.replace(scenario, team=(group,))


def test_leader_feedforward_removes_the_tracking_error_of_the_accelerating_spiral():
    """Eq. (24) assumes an unforced leader; the spiral accelerates (≈ 0.002 m/s²)."""
    scenario = _in_formation()
    plain = run_consensus(scenario, STEPS, seed=0)
    fed = run_consensus(scenario, STEPS, seed=0, leader_feedforward=True)
    assert plain["initial_error"] < 1e-9 and fed["initial_error"] < 1e-9
    assert plain["final_error"] > 0.5  # the law of eq. (18) lags the turning leader
    assert fed["final_error"] < 1e-3 * plain["final_error"]
    assert fed["input_set_violations"] == 0


def test_sampling_grid_of_ten_env_steps_reproduces_the_paper_grid_exactly():
    """lmi_spiral_delay_auv5's encoding of delays and broadcasts in dt = T/10 steps.

    With the double integrator the fine-stepped run must be the T-stepped run: same delays
    seen at every sample (they are active from t = 4 s), same commands, same errors.
    """
    import numpy as np

    fine = load_scenario("lmi_spiral_delay_auv5")
    fine = dataclasses.replace(fine, team=load_scenario("lmi_spiral_delay").team)
    coarse = run_consensus("lmi_spiral_delay", 40, seed=0, leader_feedforward=True)
    stepped = run_consensus(fine, 40, seed=0, leader_feedforward=True)
    assert stepped["commands"] == coarse["commands"] == 5 * 40
    np.testing.assert_allclose(stepped["error_history"], coarse["error_history"], rtol=1e-9)


def _in_formation_auv5(scenario):
    """``scenario`` (auv5_full) with every follower at its slot, moving with the leader."""
    import numpy as np

    env = auv_marl.make_env(scenario)
    env.reset(seed=0)
    ref = env.spec_core.reference.sample(0.0)
    psi, velocity = float(ref.heading), np.asarray(ref.velocity)
    body = [np.cos(psi) * velocity[0] + np.sin(psi) * velocity[1],
            -np.sin(psi) * velocity[0] + np.cos(psi) * velocity[1], velocity[2]]
    rows = tuple(
        tuple(float(v) for v in np.concatenate([
            np.asarray(ref.position) + d, [0.0, psi], body, [0.0, float(ref.yaw_rate)]]))
        for d in env.spec_core.formation.offsets(0.0, 0.0, np)
    )
    return dataclasses.replace(scenario, team=(dataclasses.replace(scenario.team[0],
                                                                   initial_states=rows),))


def test_inner_computed_torque_loop_tracks_u_where_the_held_torque_does_not():
    """The 5-DOF AUV realises the double integrator of eq. (15) only with the inner loop.

    Over one sampling period the pose rates must change by T·u_i(k). With the torque held
    over T the Munk moment and Coriolis terms drift (ψ̈ off by several 10⁻² rad/s²); with it
    re-evaluated every dt = T/10 the residual is about ten times smaller. Starting in formation on
    the spiral, the formation error the residual builds up shrinks likewise.
    """
    import numpy as np

    from auv_marl.envs import core

    def residual(scenario, periods=8):
        env = auv_marl.make_env(scenario)
        env.reset(seed=0)
        policy = LMIConsensus(leader_feedforward=True)
        policy.reset(env, 0)
        worst = 0.0
        for _ in range(periods):
            before = np.asarray(core.group_messages(env.spec_core, env.core_state, np))
            for _ in range(policy.sampling_steps):
                env.step(policy.act(env.local_views()))
            after = np.asarray(core.group_messages(env.spec_core, env.core_state, np))
            command = np.stack([policy._command[a] for a in env.agents])
            accel = (after[:, 5:] - before[:, 5:]) / policy.period
            worst = max(worst, float(np.linalg.norm(accel - command, axis=1).max()))
        return worst

    inner_scenario = load_scenario("lmi_spiral_delay_auv5")
    held, inner = residual(full_auv_held_torque()), residual(inner_scenario)
    assert held > 0.02 and inner < 0.2 * held
    held_run = run_consensus(_in_formation_auv5(full_auv_held_torque()), 80, seed=0,
                             leader_feedforward=True)
    inner_run = run_consensus(_in_formation_auv5(inner_scenario), 80, seed=0,
                              leader_feedforward=True)
    assert held_run["initial_error"] < 1e-9 and inner_run["initial_error"] < 1e-9
    assert inner_run["final_error"] < 0.2 * held_run["final_error"]
    assert inner_run["input_set_violations"] == 0


def test_sampling_period_must_fit_the_env_step_and_the_leader_broadcasts():
    fine = load_scenario("lmi_spiral_delay_auv5")
    env = auv_marl.make_env(fine)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not a whole multiple of the env step"):
        LMIConsensus(sampling_period=0.52).reset(env, 0)
    every_step = dataclasses.replace(fine, leader=dataclasses.replace(fine.leader,
                                                                      transmit_period_steps=1))
    env = auv_marl.make_env(every_step)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not on the sampling grid of 10 steps"):
        LMIConsensus().reset(env, 0)


def test_max_z_is_the_initial_consensus_error_of_definition_2():
    import numpy as np

    run = run_consensus("lmi_spiral_delay", 1, seed=0)
    scenario = load_scenario("lmi_spiral_delay")
    env = auv_marl.make_env(scenario)
    env.reset(seed=0)
    ref = env.spec_core.reference.sample(0.0)
    offsets = env.spec_core.formation.offsets(0.0, 0.0, np)
    z = []
    for row, d in zip(scenario.team[0].initial_states, offsets):
        row = np.asarray(row, float)
        pose = row[:5] - np.concatenate([np.asarray(ref.position) + d, [0.0, float(ref.heading)]])
        pose[3:5] = np.arctan2(np.sin(pose[3:5]), np.cos(pose[3:5]))
        rate = row[5:] - np.concatenate([np.asarray(ref.velocity), [0.0, float(ref.yaw_rate)]])
        z += [np.linalg.norm(pose), np.linalg.norm(rate)]
    np.testing.assert_allclose(run["z"], z, rtol=1e-9)
    assert run["max_z"] == pytest.approx(max(z))


@pytest.mark.slow
def test_synthesized_gains_activate_s_u_and_converge():
    from auv_marl.baselines.lmi import paper_problem
    from auv_marl.baselines.lmi_synthesis import synthesize_gains

    result = synthesize_gains(paper_problem(alpha1=0.003), max_iterations=15)
    assert result.k_p is not None, result.status
    run = run_consensus("lmi_spiral_delay", 700, seed=0, k_p=result.k_p, k_v=result.k_v,
                        leader_feedforward=True)
    assert run["projection_active"] > 0 and run["input_set_violations"] == 0
    assert run["converged_time_s"] is not None and run["converged_time_s"] <= 350.0


@pytest.mark.slow
def test_reproduce_quick_reports_the_issue_keys():
    from auv_marl.evaluation.reproduce_lmi import format_report, reproduce

    result = reproduce(quick=True)
    for key in ("converged_time_s", "input_set_violations", "lmi_feasible", "alpha2", "max_z",
                "spread", "claims"):
        assert key in result
    assert result["spread"]["final_error"]["paper_ff"]["n"] == 2
    assert result["claims"]["no_input_outside_U"]["holds"] == 2
    assert result["input_set_violations"] == 0 and result["lmi_feasible"]
    assert not result["certificate"]["lmi_feasible_printed"]
    assert not result["certificate"]["gains_50x_feasible"]
    assert result["projection_active"]["synthesized"] > 0
    assert "Theorem 2 synthesis" in format_report(result)
