"""Reproduction of SPEC §2 (Yue et al., LMI): delayed dual-topology consensus, 5 followers.

``auv-marl reproduce lmi`` runs ``lmi_spiral_delay`` (T = 0.5 s, 2000 steps, the paper's
topologies, delays, gains) with the ``lmi_consensus`` policy and prints: the consensus error
(max over followers of ‖ξ_i − ξ_0 − Δ_i‖, the 10-state error) at t = 100, 250, 500, 1000 s;
the time after which every follower's error stays below 1 % of its initial value; inputs
outside U (must be 0) and steps where S_U was active; max_j z_j; the LMI certificate for the
paper's parameters; a configuration the certificate rejects (50× gains) and how it behaves in
simulation; the run with 20 % packet loss on top of the delays; and the same law driving the
full nonlinear 5-DOF AUV through computed torque.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

import auv_marl
from auv_marl.baselines.consensus import LMIConsensus
from auv_marl.envs import core
from auv_marl.scenario import load_scenario

REPORT_TIMES = (100.0, 250.0, 500.0, 1000.0)


def _errors(env: Any) -> np.ndarray:
    """(N,) ‖ξ_i − ξ_0 − Δ_i‖ over the 10 pose/pose-rate components (true states)."""
    spec, state = env.spec_core, env.core_state
    leader = np.asarray(core.leader_message(state, np))
    followers = np.asarray(core.group_messages(spec, state, np))
    offsets = spec.formation.offsets(state.step * spec.dt, 0.0, np)
    target = leader[None, :] + np.concatenate([offsets, np.zeros((len(offsets), 7))], axis=1)
    error = followers - target
    angles = np.arctan2(np.sin(error[:, 3:5]), np.cos(error[:, 3:5]))  # pitch, yaw wrapped
    return np.linalg.norm(np.concatenate([error[:, :3], angles, error[:, 5:]], axis=1), axis=1)


def run_consensus(scenario: Any, steps: int, seed: int, **policy_params: Any) -> dict[str, Any]:
    """One closed-loop run; returns the error history and the policy's counters."""
    env = auv_marl.make_env(scenario)
    policy = LMIConsensus(**policy_params)
    env.reset(seed=seed)
    policy.reset(env, seed)
    history, max_z = [_errors(env)], -np.inf
    for _ in range(steps):
        if not env.agents:
            break
        env.step(policy.act(env.local_views()))
        history.append(_errors(env))
        max_z = max(max_z, float(np.max(core.positions(env.spec_core, env.core_state, np)[:, 2])))
    errors = np.asarray(history)  # (steps + 1, N)
    dt = env.scenario.dt
    initial = errors[0]
    below = np.all(errors <= 0.01 * initial[None, :], axis=1)
    stays = np.flatnonzero(~below)
    converged = None if stays.size and stays[-1] == len(below) - 1 else (
        0.0 if stays.size == 0 else (stays[-1] + 1) * dt)
    at = {}
    for t in REPORT_TIMES:
        index = int(round(t / dt))
        if index < len(errors):
            at[f"{t:g}"] = float(errors[index].max())
    metrics = env.episode_metrics()
    return {
        "converged_time_s": converged,
        "error_at": at,
        "final_error": float(errors[-1].max()),
        "initial_error": float(initial.max()),
        "max_z": max_z,
        "numerical_failure": metrics["numerical_failure"],
        **policy.stats(),
    }


def _with_loss(probability: float):
    scenario = load_scenario("lmi_spiral_delay")
    channels = tuple(
        dataclasses.replace(c, loss={"type": "bernoulli", "p": probability})
        for c in scenario.comm.channels
    )
    return dataclasses.replace(scenario, comm=dataclasses.replace(scenario.comm,
                                                                  channels=channels))


def _full_auv():
    """The same scenario with the fully actuated nonlinear 5-DOF AUV (WL-2) as the plant."""
    scenario = load_scenario("lmi_spiral_delay")
    group = scenario.team[0]
    rows = []
    for row in group.initial_states:
        pose = list(row[:5])
        rows.append(tuple(pose + [0.5, 0.0, 0.0, 0.0, 0.0]))  # surge 0.5 m/s, as the paper
    full = dataclasses.replace(group, model="auv5_full", preset="wl2", initial_states=tuple(rows))
    return dataclasses.replace(scenario, team=(full,))


def certificate_summary(k_scale: float = 1.0) -> dict[str, Any]:
    """Certificates for the paper's printed α₁ and for the largest rate the gains allow."""
    from auv_marl.baselines.lmi import certify, max_certified_rate, paper_problem

    printed = paper_problem()
    printed = dataclasses.replace(printed, k_p=printed.k_p * k_scale, k_v=printed.k_v * k_scale)
    at_printed = certify(printed)
    slow = dataclasses.replace(printed, alpha1=0.002)
    at_slow = certify(slow)
    return {
        "alpha1_printed": printed.alpha1,
        "lmi_feasible_printed": at_printed.feasible,
        "status_printed": at_printed.status,
        "alpha1": slow.alpha1,
        "lmi_feasible": at_slow.feasible,
        "alpha2": at_slow.alpha2,
        "status": at_slow.status,
        "solve_time_s": at_slow.solve_time_s,
        "max_certified_alpha1": (max_certified_rate(printed)[0] if at_slow.feasible else None),
    }


def reproduce(quick: bool = False, plots_dir: str | None = None, seed: int = 0) -> dict:
    """Run the LMI reproduction (``quick``: 300 steps instead of 2000)."""
    steps = 300 if quick else 2000
    paper = run_consensus("lmi_spiral_delay", steps, seed)
    large = run_consensus("lmi_spiral_delay", steps, seed, k_p=0.1, k_v=4.0)
    lossy = run_consensus(_with_loss(0.2), steps, seed)
    full = run_consensus(_full_auv(), steps, seed)
    result = {
        "steps": steps,
        "paper": paper,
        "gains_50x": large,
        "loss_20pct": lossy,
        "auv5_full": full,
        "certificate": certificate_summary(),
        "certificate_gains_50x": certificate_summary(50.0),
        "converged_time_s": paper["converged_time_s"],
        "input_set_violations": paper["input_set_violations"],
        "lmi_feasible": None,
        "alpha2": None,
        "max_z": paper["max_z"],
    }
    result["lmi_feasible"] = result["certificate"]["lmi_feasible"]
    result["alpha2"] = result["certificate"]["alpha2"]
    return result


def format_report(result: dict) -> str:
    """The reproduction as text tables."""
    lines = [f"LMI reproduction (lmi_spiral_delay, {result['steps']} steps of 0.5 s)", ""]
    header = f"{'run':14s} " + " ".join(f"e({t:g}s)".rjust(10) for t in REPORT_TIMES)
    header += f" {'final':>8s} {'conv.[s]':>9s} {'S_U viol.':>9s} {'S_U active':>10s} {'max z':>7s}"
    lines.append(header)
    for key in ("paper", "gains_50x", "loss_20pct", "auv5_full"):
        r = result[key]
        cells = " ".join(
            (f"{r['error_at'][f'{t:g}']:10.3f}" if f"{t:g}" in r["error_at"] else f"{'-':>10s}")
            for t in REPORT_TIMES
        )
        conv = "never" if r["converged_time_s"] is None else f"{r['converged_time_s']:.1f}"
        lines.append(
            f"{key:14s} {cells} {r['final_error']:8.3f} {conv:>9s} "
            f"{r['input_set_violations']:9d} {r['projection_active']:10d} {r['max_z']:7.2f}"
        )
    for label, key in (("paper gains", "certificate"), ("50x gains", "certificate_gains_50x")):
        c = result[key]
        lines += [
            "",
            f"certificate, {label}: alpha1 = {c['alpha1_printed']} (printed) -> "
            f"feasible {c['lmi_feasible_printed']} ({c['status_printed']})",
            f"  alpha1 = {c['alpha1']} -> feasible {c['lmi_feasible']}, alpha2 = {c['alpha2']}, "
            f"{c['status']}, max certified alpha1 = {c['max_certified_alpha1']}",
        ]
    return "\n".join(lines)
