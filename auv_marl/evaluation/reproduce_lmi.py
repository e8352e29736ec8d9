"""Reproduction of SPEC §2 (Yue et al., LMI): delayed dual-topology consensus, 5 followers.

``auv-marl reproduce lmi`` runs ``lmi_spiral_delay`` (T = 0.5 s, 2000 steps, the paper's
topologies, delays, gains) with the ``lmi_consensus`` policy and prints, per run: the consensus
error (max over followers of ‖ξ_i − ξ_0 − Δ_i‖, the 10-state error) at t = 100, 250, 500,
1000 s; the time after which every follower's error stays below 1 % (and 5 %) of its initial
value; inputs outside U (must be 0), steps where S_U changed u and the largest ‖π_i‖; and
max_j z_j of Definition 2 / Corollary 1 (the initial consensus errors). Runs:

* ``paper``: eq. (18) as printed (no leader input); ``paper_ff``: eq. (18) plus the planned
  leader input u_0(k) (the feed-forward that makes eq. (24) exact; the headline run);
* ``gains_50x``: a configuration the certificate rejects, in simulation;
* ``loss_20pct``: 20 % Bernoulli packet loss on both channels on top of the delays;
* ``synthesized``: gains from the Theorem 2 synthesis (``lmi_synthesis``), where S_U is active;
* ``auv5_full``: the same law on the nonlinear 5-DOF AUV (``lmi_spiral_delay_auv5``): the
  consensus samples every T = 0.5 s, the computed-torque inner loop runs every env step
  dt = T/10 from the vehicle's own state;
* ``auv5_held``: the same without the inner loop (env step T, torque held over T).

Every run also reports max_i e_i(t)/e_i(0) at the report times (``relative_error_at``; the
headline's value at 500 s is ``relative_error_500s``). ``slowest_modes`` gives the modal
reason why 1 % takes about 870 s with the paper's gains. Then the certificates: the printed
α₁ = 0.136 (with the proof that no gains reach it), the paper's sign reading that does
reproduce α₂ ≈ 2 (a growth bound), α₁ = 0.002 (α₂, Corollary 1 bound on h_i), the largest
certified rate, and the rejected 50× configuration.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any

import numpy as np

import auv_marl
from auv_marl.baselines.consensus import LMIConsensus
from auv_marl.envs import core
from auv_marl.scenario import load_scenario

REPORT_TIMES = (100.0, 250.0, 500.0, 1000.0)
SYNTHESIS_ALPHA1 = 0.005  # twice the paper gains' largest certified rate (0.00233)


def _error_vectors(env: Any) -> np.ndarray:
    """(N, 10) ζ_i = ξ_i − ξ_0 − Δ_i (true states; pitch and yaw differences wrapped)."""
    spec, state = env.spec_core, env.core_state
    leader = np.asarray(core.leader_message(state, np))
    followers = np.asarray(core.group_messages(spec, state, np))
    offsets = spec.formation.offsets(state.step * spec.dt, 0.0, np)
    target = leader[None, :] + np.concatenate([offsets, np.zeros((len(offsets), 7))], axis=1)
    error = followers - target
    angles = np.arctan2(np.sin(error[:, 3:5]), np.cos(error[:, 3:5]))
    return np.concatenate([error[:, :3], angles, error[:, 5:]], axis=1)


def initial_error_vector(errors: np.ndarray) -> np.ndarray:
    """The z of Definition 2 / Corollary 1: (2n,) [‖ζ1_1‖, ‖ζ2_1‖, …, ‖ζ1_n‖, ‖ζ2_n‖] at k = 0.

    Definition 2 takes the sup over k ∈ [−M, 0]; the env has no history before k = 0 (the
    initial function is constant), so it is the error at k = 0.
    """
    return np.stack([np.linalg.norm(errors[:, :5], axis=1),
                     np.linalg.norm(errors[:, 5:], axis=1)], axis=1).reshape(-1)


def _settling(errors: np.ndarray, fraction: float, dt: float) -> float | None:
    """First time after which every follower's error stays ≤ fraction · its initial error."""
    below = np.all(errors <= fraction * errors[0][None, :], axis=1)
    above = np.flatnonzero(~below)
    if above.size and above[-1] == len(below) - 1:
        return None
    return 0.0 if above.size == 0 else float((above[-1] + 1) * dt)


def run_consensus(scenario: Any, steps: int, seed: int, **policy_params: Any) -> dict[str, Any]:
    """One closed-loop run of ``steps`` sampling periods T; error summary and counters.

    With an env step dt = T / R (``lmi_spiral_delay_auv5``) it runs ``steps · R`` env steps
    and records the error at the sampling instants, so every time axis is in periods of T.
    """
    env = auv_marl.make_env(scenario)
    policy = LMIConsensus(**policy_params)
    env.reset(seed=seed)
    policy.reset(env, seed)
    ratio = policy.sampling_steps
    first = _error_vectors(env)
    history, max_altitude = [np.linalg.norm(first, axis=1)], -np.inf
    for _ in range(steps * ratio):
        if not env.agents:
            break
        env.step(policy.act(env.local_views()))
        if env.core_state.step % ratio == 0:
            history.append(np.linalg.norm(_error_vectors(env), axis=1))
        altitude = np.max(core.positions(env.spec_core, env.core_state, np)[:, 2])
        max_altitude = max(max_altitude, float(altitude))
    errors = np.asarray(history)  # (steps + 1, N)
    dt = policy.period
    at = {f"{t:g}": float(errors[int(round(t / dt))].max())
          for t in REPORT_TIMES if int(round(t / dt)) < len(errors)}
    relative = {f"{t:g}": float(np.max(errors[int(round(t / dt))] / errors[0]))
                for t in REPORT_TIMES
                if int(round(t / dt)) < len(errors) and np.all(errors[0] > 0)}
    z = initial_error_vector(first)
    return {
        "converged_time_s": _settling(errors, 0.01, dt),
        "converged_5pct_time_s": _settling(errors, 0.05, dt),
        "error_at": at,
        "relative_error_at": relative,
        "final_error": float(errors[-1].max()),
        "initial_error": float(errors[0].max()),
        "error_history": errors.max(axis=1).tolist(),
        "dt": dt,
        "z": z.tolist(),
        "max_z": float(z.max()),
        "max_initial_component": float(np.abs(first).max()),
        "max_altitude": max_altitude,
        "numerical_failure": env.episode_metrics()["numerical_failure"],
        **policy.stats(),
    }


def with_loss(probability: float, scenario: str = "lmi_spiral_delay"):
    """``scenario`` with Bernoulli loss ``probability`` on every channel (on top of delays)."""
    base = load_scenario(scenario)
    channels = tuple(dataclasses.replace(c, loss={"type": "bernoulli", "p": probability})
                     for c in base.comm.channels)
    return dataclasses.replace(base, comm=dataclasses.replace(base.comm, channels=channels))


def full_auv_held_torque():
    """``lmi_spiral_delay`` with the 5-DOF AUV and the computed torque held over T.

    The env steps at T = 0.5 s, so the torque is evaluated once per sample from the state at
    the sampling instant (no inner loop): the comparison row for ``lmi_spiral_delay_auv5``.
    """
    scenario = load_scenario("lmi_spiral_delay")
    group = scenario.team[0]
    rows = []
    for row in group.initial_states:
        pose = list(row[:5])
        rows.append(tuple(pose + [0.5, 0.0, 0.0, 0.0, 0.0]))  # surge 0.5 m/s, as the paper
    full = dataclasses.replace(group, model="auv5_full", preset="wl2", initial_states=tuple(rows))
    return dataclasses.replace(scenario, team=(full,))


def slowest_modes(problem: Any) -> dict[str, Any]:
    """Why the 1 % level takes ≥ ~870 s with the paper's gains: the slowest closed-loop mode.

    ``delay_free_pole``: the rightmost continuous-equivalent pole s = ln(λ)/T of the
    delay-free error dynamics (eq. 24 with H = I, one axis), its time constant −1/Re s, and
    ln(100)·τ, the time a generic initial error needs to decay to 1 % along that mode.
    ``delayed_rate``: the same bound per ``lmi.rate_upper_bound`` (worst constant delays in
    [m, M]). ``same_graph_pole``: the counterfactual (not the paper's) with one graph, L_P,
    on both channels, which shows that the slow mode is the dual topology's coupling.
    """
    from auv_marl.baselines.lmi import rate_upper_bound

    A, A_p, A_v = problem.stacked_dynamics()
    T = problem.T

    def rightmost(matrix: np.ndarray) -> complex:
        poles = np.log(np.linalg.eigvals(matrix).astype(complex)) / T
        return complex(poles[np.argmax(poles.real)])

    pole = rightmost(A + A_p + A_v)
    same = dataclasses.replace(problem, L_v=problem.L_p, L_v0=problem.L_p0)
    same_pole = rightmost(sum(same.stacked_dynamics()))
    delayed = rate_upper_bound(problem) / T
    ln100 = float(np.log(100.0))
    return {
        "delay_free_pole": [pole.real, abs(pole.imag)],
        "time_constant_s": -1.0 / pole.real,
        "one_percent_bound_s": ln100 / -pole.real,
        "delayed_rate_per_s": delayed,
        "delayed_one_percent_bound_s": ln100 / delayed if delayed > 0 else None,
        "same_graph_pole": [same_pole.real, abs(same_pole.imag)],
        "same_graph_one_percent_bound_s": ln100 / -same_pole.real,
    }


def best_decay_rate_over_gains(problem: Any) -> tuple[float, float, float]:
    """Max over a (k_p, k_v) grid (10⁻⁴…10 × 10⁻³…10) of the necessary rate bound.

    Returns (rate, k_p, k_v). No certificate of any kind (any functional, any solver) can
    certify a per-step rate above ``lmi.rate_upper_bound`` for those gains.
    """
    from auv_marl.baselines.lmi import rate_upper_bound

    best = (-np.inf, np.nan, np.nan)
    for a in np.geomspace(1e-4, 10.0, 21):
        for b in np.geomspace(1e-3, 10.0, 21):
            rate = rate_upper_bound(dataclasses.replace(problem, k_p=float(a), k_v=float(b)))
            best = max(best, (rate, float(a), float(b)))
    return best


def certificate_summary(max_z: float) -> dict[str, Any]:
    """Certificates for the paper's parameters (see module docstring)."""
    from auv_marl.baselines.lmi import (
        certify,
        certify_growth_reading,
        max_certified_rate,
        paper_problem,
        rate_upper_bound,
    )

    printed = paper_problem()
    at_printed = certify(printed)
    best_rate, best_kp, best_kv = best_decay_rate_over_gains(printed)
    growth = certify_growth_reading(printed)
    slow = dataclasses.replace(printed, alpha1=0.002)
    at_slow = certify(slow)
    large = dataclasses.replace(printed, k_p=50 * printed.k_p, k_v=50 * printed.k_v, alpha1=0.0)
    at_large = certify(large, precheck=False)
    n = printed.n_followers
    # Corollary 1: ρ̲ / (√10 (2n − 1) σ δ α₂ max_j z_j) ≤ h_i(k) ≤ 1, σ = δ = 1 (§5).
    h_bound = (printed.rho_lower / (np.sqrt(10) * (2 * n - 1) * at_slow.alpha2 * max_z)
               if at_slow.feasible else None)
    return {
        "alpha1_printed": printed.alpha1,
        "lmi_feasible_printed": at_printed.feasible,
        "status_printed": at_printed.status,
        "rate_bound_paper_gains": rate_upper_bound(printed),
        "best_rate_any_gains": best_rate,
        "best_rate_gains": [best_kp, best_kv],
        "growth_reading_feasible": growth.feasible,
        "growth_reading_alpha2": growth.alpha2,
        "alpha1": slow.alpha1,
        "lmi_feasible": at_slow.feasible,
        "alpha2": at_slow.alpha2,
        "status": at_slow.status,
        "solve_time_s": at_slow.solve_time_s,
        "max_certified_alpha1": max_certified_rate(printed)[0],
        "corollary1_h_lower_bound": h_bound,
        "gains_50x_feasible": at_large.feasible,
        "gains_50x_status": at_large.status,
        "gains_50x_rate_bound": rate_upper_bound(large),
    }


def synthesized_gains(alpha1: float = SYNTHESIS_ALPHA1) -> dict[str, Any]:
    """Theorem 2 synthesis (``lmi_synthesis.synthesize_gains``) for the paper's problem."""
    from auv_marl.baselines.lmi import paper_problem
    from auv_marl.baselines.lmi_synthesis import synthesize_gains

    result = synthesize_gains(paper_problem(alpha1=alpha1))
    cert = result.certificate
    return {"alpha1": alpha1, "k_p": result.k_p, "k_v": result.k_v, "status": result.status,
            "steps": result.iterations, "time_s": result.solve_time_s,
            "alpha2": cert.alpha2 if cert is not None and cert.feasible else None}


def reproduce(quick: bool = False, plots_dir: str | None = None, seed: int = 0) -> dict:
    """Run the LMI reproduction (``quick``: 300 steps instead of 2000)."""
    steps = 300 if quick else 2000
    synthesis = synthesized_gains()
    runs = {
        "paper": run_consensus("lmi_spiral_delay", steps, seed),
        "paper_ff": run_consensus("lmi_spiral_delay", steps, seed, leader_feedforward=True),
        "gains_50x": run_consensus("lmi_spiral_delay", steps, seed, k_p=0.1, k_v=4.0,
                                   leader_feedforward=True),
        "loss_20pct": run_consensus(with_loss(0.2), steps, seed, leader_feedforward=True),
        "auv5_full": run_consensus("lmi_spiral_delay_auv5", steps, seed,
                                   leader_feedforward=True),
        "auv5_held": run_consensus(full_auv_held_torque(), steps, seed,
                                   leader_feedforward=True),
    }
    if synthesis["k_p"] is not None:
        runs["synthesized"] = run_consensus("lmi_spiral_delay", steps, seed,
                                            k_p=synthesis["k_p"], k_v=synthesis["k_v"],
                                            leader_feedforward=True)
    head = runs["paper_ff"]
    certificate = certificate_summary(head["max_z"])
    from auv_marl.baselines.lmi import paper_problem

    modes = slowest_modes(paper_problem())
    result = {
        "steps": steps,
        "runs": runs,
        "certificate": certificate,
        "synthesis": synthesis,
        "modes": modes,
        "converged_time_s": head["converged_time_s"],
        "relative_error_500s": head["relative_error_at"].get("500"),
        "input_set_violations": sum(r["input_set_violations"] for r in runs.values()),
        "projection_active": {k: r["projection_active"] for k, r in runs.items()},
        "lmi_feasible": certificate["lmi_feasible"],
        "alpha2": certificate["alpha2"],
        "max_z": head["max_z"],
        "loss_20pct_converged_time_s": runs["loss_20pct"]["converged_time_s"],
    }
    if plots_dir is not None:
        _plots(result, plots_dir)
    return result


def _plots(result: dict, plots_dir: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(plots_dir, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 4))
    for key, run in result["runs"].items():
        t = np.arange(len(run["error_history"])) * run["dt"]
        ax.semilogy(t, np.maximum(run["error_history"], 1e-6), label=key)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("max_i ‖ζ_i‖")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(plots_dir, "lmi_consensus_error.png"), dpi=120)
    plt.close(fig)


def format_report(result: dict) -> str:
    """The reproduction as text tables."""
    lines = [f"LMI reproduction (lmi_spiral_delay, {result['steps']} steps of 0.5 s)", ""]
    header = f"{'run':12s} " + " ".join(f"e({t:g}s)".rjust(9) for t in REPORT_TIMES)
    header += (f" {'final':>7s} {'rel500':>6s} {'conv1%':>7s} {'conv5%':>7s} {'viol.':>5s}"
               f" {'S_U act.':>8s} {'max|pi|':>7s} {'max z':>6s}")
    lines.append(header)
    for key, r in result["runs"].items():
        cells = " ".join(
            (f"{r['error_at'][f'{t:g}']:9.3f}" if f"{t:g}" in r["error_at"] else f"{'-':>9s}")
            for t in REPORT_TIMES
        )
        conv = ["never" if r[k] is None else f"{r[k]:.1f}"
                for k in ("converged_time_s", "converged_5pct_time_s")]
        rel = r["relative_error_at"].get("500")
        rel = "-" if rel is None else f"{100 * rel:.1f}%"
        lines.append(
            f"{key:12s} {cells} {r['final_error']:7.3f} {rel:>6s} {conv[0]:>7s} {conv[1]:>7s} "
            f"{r['input_set_violations']:5d} {r['projection_active']:8d} "
            f"{r['max_raw_norm']:7.3f} {r['max_z']:6.2f}"
        )
    c, s, m = result["certificate"], result["synthesis"], result["modes"]
    h = c["corollary1_h_lower_bound"]
    delayed = m["delayed_one_percent_bound_s"]
    lines += [
        "rel500: max over followers of e_i(500 s) / e_i(0); conv1%/conv5%: time after which "
        "every e_i stays below 1 %/5 % of e_i(0)",
        "",
        f"slowest closed-loop mode, paper gains, no delay: s = {m['delay_free_pole'][0]:.5f} "
        f"+- {m['delay_free_pole'][1]:.5f}j 1/s, time constant {m['time_constant_s']:.0f} s, "
        f"so 1 % of a generic initial error needs about {m['one_percent_bound_s']:.0f} s",
        f"  worst constant delays in [m, M]: rate {m['delayed_rate_per_s']:.5f} 1/s, 1 % needs "
        f"about {'-' if delayed is None else f'{delayed:.0f}'} s; counterfactual one graph "
        f"(L_P) on both channels: s = {m['same_graph_pole'][0]:.4f} 1/s, 1 % in about "
        f"{m['same_graph_one_percent_bound_s']:.0f} s",
        "",
        f"certificate, alpha1 = {c['alpha1_printed']} (printed): feasible "
        f"{c['lmi_feasible_printed']} ({c['status_printed']})",
        f"  necessary bound for the paper's gains {c['rate_bound_paper_gains']:.5f}; best over "
        f"any (k_p, k_v) grid {c['best_rate_any_gains']:.5f} at k_p = "
        f"{c['best_rate_gains'][0]:.3g}, k_v = {c['best_rate_gains'][1]:.3g}",
        f"  sign reading V(k+1) <= e^(+2 alpha1) V(k) (growth bound, not stability): feasible "
        f"{c['growth_reading_feasible']}, alpha2 = {c['growth_reading_alpha2']}",
        f"certificate, alpha1 = {c['alpha1']}: feasible {c['lmi_feasible']}, alpha2 = "
        f"{c['alpha2']}, solve {c['solve_time_s']:.2f} s; largest certified alpha1 = "
        f"{c['max_certified_alpha1']:.5f}",
        f"  Corollary 1 with max_j z_j = {result['max_z']:.2f}: h_i(k) >= "
        f"{'-' if h is None else f'{h:.3e}'}",
        f"certificate, 50x gains (alpha1 = 0, LMI decides): feasible {c['gains_50x_feasible']} "
        f"({c['gains_50x_status']}); necessary bound {c['gains_50x_rate_bound']:.4f}"
        + (" < 0: a constant-delay loop is unstable, so no certificate can exist"
           if c["gains_50x_rate_bound"] < 0 else ""),
        f"Theorem 2 synthesis for alpha1 = {s['alpha1']}: {s['status']}; k_p = {s['k_p']}, "
        f"k_v = {s['k_v']}, alpha2 = {s['alpha2']} ({s['time_s']:.1f} s)",
    ]
    return "\n".join(lines)
