"""Reproduction of [LMI] (Yue et al., LMI): delayed dual-topology consensus, 5 followers.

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
α₁ = 0.136 (with the proof that no gains reach it), the flipped-sign reading (a growth
bound; that it explains the printed α₁ and α₂ is a conjecture), α₁ = 0.002 (α₂,
Corollary 1 bound on h_i), the largest certified rate, and the rejected 50× configuration.

Every closed-loop run is repeated from each of the perturbed starts
(``evaluation.spread.PerturbedStarts``: episode seeds, initial positions jittered, which also
changes the loss draws of ``loss_20pct``): each figure is reported as median [min–max] over
them (``result["spread"]``) and each claim as the number of starts in which it holds
(``claims``). The certificates, the synthesis and the modes are computations on fixed
matrices: deterministic, reported once.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any

import numpy as np

import auv_marl
from auv_marl.baselines.consensus import LMIConsensus
from auv_marl.envs import core
from auv_marl.evaluation.spread import PerturbedStarts, format_spread, rate, spread
from auv_marl.rollout import run_episode
from auv_marl.scenario import load_scenario

REPORT_TIMES = (100.0, 250.0, 500.0, 1000.0)
DECAY_WINDOW_S = (500.0, 1000.0)
"""The measured slowest-mode rate is ln(e(500 s)/e(1000 s))/500 s (e: max over followers)."""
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


def run_consensus(scenario: Any, steps: int, seed: int, jitter: float = 0.0,
                  **policy_params: Any) -> dict[str, Any]:
    """One closed-loop run of ``steps`` sampling periods T; error summary and counters.

    With an env step dt = T / R (``lmi_spiral_delay_auv5``) it runs ``steps · R`` env steps
    and records the error at the sampling instants, so every time axis is in periods of T.
    ``jitter`` [m] is the scenario's ``initial_position_jitter`` (a perturbed start, drawn
    from ``seed``; 0 = the scenario's initial states exactly).
    """
    env = auv_marl.make_env(scenario, initial_position_jitter=jitter)
    policy = LMIConsensus(**policy_params)
    env.reset(seed=seed)  # the start and the sampling ratio (run_episode resets to the same)
    policy.reset(env, seed)
    ratio = policy.sampling_steps
    first = _error_vectors(env)
    history, altitudes = [np.linalg.norm(first, axis=1)], [-np.inf]

    def record(env: Any, infos: dict) -> None:
        if env.core_state.step % ratio == 0:
            history.append(np.linalg.norm(_error_vectors(env), axis=1))
        altitudes.append(np.max(core.positions(env.spec_core, env.core_state, np)[:, 2]))

    run_episode(env, policy, seed, steps * ratio, hooks=[record])
    max_altitude = float(max(altitudes))
    errors = np.asarray(history)  # (steps + 1, N)
    dt = policy.period
    at = {f"{t:g}": float(errors[int(round(t / dt))].max())
          for t in REPORT_TIMES if int(round(t / dt)) < len(errors)}
    relative = {f"{t:g}": float(np.max(errors[int(round(t / dt))] / errors[0]))
                for t in REPORT_TIMES
                if int(round(t / dt)) < len(errors) and np.all(errors[0] > 0)}
    z = initial_error_vector(first)
    late = [int(round(t / dt)) for t in DECAY_WINDOW_S]
    decay = (float(np.log(errors[late[0]].max() / errors[late[1]].max())
                   / (DECAY_WINDOW_S[1] - DECAY_WINDOW_S[0]))
             if late[1] < len(errors) and errors[late[1]].max() > 0
             and errors[late[0]].max() > 0 else None)
    return {
        "converged_time_s": _settling(errors, 0.01, dt),
        "converged_5pct_time_s": _settling(errors, 0.05, dt),
        "decay_rate_per_s": decay,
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


RUNS = ("paper", "paper_ff", "gains_50x", "loss_20pct", "auv5_full", "auv5_held",
        "synthesized")
"""The closed-loop runs, in report order (``synthesized`` only when Theorem 2 gives gains)."""

FIGURES = ("converged_time_s", "converged_5pct_time_s", "relative_error_500s", "final_error",
           "decay_rate_per_s", "input_set_violations", "projection_active", "max_raw_norm",
           "max_z")
"""Per-run figures reported as a spread over the perturbed starts (``result["spread"]``)."""


def _run_cases(synthesis: dict[str, Any]) -> dict[str, tuple[Any, dict]]:
    """Run label → (scenario, policy parameters)."""
    ff = {"leader_feedforward": True}
    cases = {
        "paper": ("lmi_spiral_delay", {}),
        "paper_ff": ("lmi_spiral_delay", ff),
        "gains_50x": ("lmi_spiral_delay", {"k_p": 0.1, "k_v": 4.0, **ff}),
        "loss_20pct": (with_loss(0.2), ff),
        "auv5_full": ("lmi_spiral_delay_auv5", ff),
        "auv5_held": (full_auv_held_torque(), ff),
    }
    if synthesis["k_p"] is not None:
        cases["synthesized"] = ("lmi_spiral_delay",
                                {"k_p": synthesis["k_p"], "k_v": synthesis["k_v"], **ff})
    return cases


def _figure(run: dict[str, Any], name: str) -> float | None:
    if name == "relative_error_500s":
        return run["relative_error_at"].get("500")
    return run[name]


def median_or_none(values: list[float | None]) -> float | None:
    """Median with ``None`` ordered above every number ("never"): None if the median is one."""
    ordered = sorted(values, key=lambda v: (v is None, 0.0 if v is None else v))
    n = len(ordered)
    middle = ordered[(n - 1) // 2: n // 2 + 1]
    if any(v is None for v in middle):
        return None
    return float(np.mean(middle))


def claims(per_start: dict[str, list[dict]]) -> dict[str, dict]:
    """Claim rates over the starts (``spread.rate``), each evaluated per start.

    * ``paper_ff_rel500_below_10pct`` (the headline): with the leader feed-forward, at 500 s
      the residual max_i e_i(500)/e_i(0) is below 10 % (the paper's "≈ 500 s" read as a
      visual tolerance on its ±100 m plots); ``paper_ff_1pct``: every follower's error stays
      below 1 % of its initial value from some t ≤ 1000 s on (our stricter criterion, not
      the paper's);
    * ``paper_never_1pct``: eq. (18) as printed (no leader input) never reaches 1 %;
      ``feedforward_lowers_final_error``: paired per start, paper_ff ends below paper;
    * ``no_input_outside_U``: no command of any run leaves U;
    * ``gains_50x_grows``: the error at the end is above the one at 500 s (the rejected
      configuration is unstable in simulation too);
    * ``loss_20pct_1pct``, ``auv5_full_1pct``: they converge to 1 %; ``auv5_held_never_5pct``:
      the held torque never reaches 5 %;
    * ``synthesized_1pct_by_500s``: the Theorem 2 gains reach 1 % by 500 s with S_U active.
    """
    def each(label: str, test) -> dict | None:
        return rate([test(r) for r in per_start[label]]) if label in per_start else None

    n = len(next(iter(per_start.values())))
    out = {
        "paper_ff_rel500_below_10pct": each(
            "paper_ff", lambda r: r["relative_error_at"].get("500", np.inf) < 0.10),
        "paper_ff_1pct": each("paper_ff", lambda r: r["converged_time_s"] is not None),
        "paper_never_1pct": each("paper", lambda r: r["converged_time_s"] is None),
        "feedforward_lowers_final_error": rate([
            per_start["paper_ff"][i]["final_error"] < per_start["paper"][i]["final_error"]
            for i in range(n)]),
        "no_input_outside_U": rate([
            all(runs[i]["input_set_violations"] == 0 for runs in per_start.values())
            for i in range(n)]),
        "gains_50x_grows": each(
            "gains_50x", lambda r: "500" in r["error_at"]
            and r["final_error"] > r["error_at"]["500"]),
        "loss_20pct_1pct": each("loss_20pct", lambda r: r["converged_time_s"] is not None),
        "auv5_full_1pct": each("auv5_full", lambda r: r["converged_time_s"] is not None),
        "auv5_held_never_5pct": each("auv5_held",
                                     lambda r: r["converged_5pct_time_s"] is None),
        "synthesized_1pct_by_500s": each(
            "synthesized", lambda r: r["converged_time_s"] is not None
            and r["converged_time_s"] <= 500.0 and r["projection_active"] > 0),
    }
    return {k: v for k, v in out.items() if v is not None}


def reproduce(quick: bool = False, plots_dir: str | None = None, seed: int = 0,
              starts: PerturbedStarts | None = None) -> dict:
    """Run the LMI reproduction (``quick``: 300 steps instead of 2000) over perturbed starts.

    ``starts`` (``evaluation.spread.PerturbedStarts``; default 10 starts from ``seed``, 2 with
    ``quick``): every closed-loop run is repeated from each start; ``result["spread"][figure]
    [run]`` is the spread of each of ``FIGURES`` and ``result["claims"]`` the claim rates
    (``claims``). ``result["runs"]`` holds the full record of the first start (plots, error
    histories); the headline keys are medians over the starts. The certificates, the synthesis
    and the modal figures are LMI/eigenvalue computations on fixed matrices: deterministic, no
    start dependence, computed once.
    """
    if starts is None:
        starts = PerturbedStarts(n=2, first_seed=seed) if quick else PerturbedStarts(
            first_seed=seed)
    steps = 300 if quick else 2000
    synthesis = synthesized_gains()
    per_start = {
        label: [run_consensus(scenario, steps, s, jitter=starts.jitter, **params)
                for s in starts.seeds]
        for label, (scenario, params) in _run_cases(synthesis).items()
    }
    result = summarize(per_start, starts, steps, synthesis)
    if plots_dir is not None:
        _plots(result, plots_dir)
    return result


def summarize(per_start: dict[str, list[dict]], starts: Any, steps: int,
              synthesis: dict[str, Any]) -> dict:
    """The result of ``reproduce`` from the runs (run label → one record per start)."""
    runs = {label: records[0] for label, records in per_start.items()}
    table = {name: {label: spread(_figure(r, name) for r in records)
                    for label, records in per_start.items()} for name in FIGURES}
    table["error_at"] = {label: {f"{t:g}": spread(r["error_at"].get(f"{t:g}") for r in records)
                                 for t in REPORT_TIMES}
                         for label, records in per_start.items()}
    head = per_start["paper_ff"]
    max_z = median_or_none([r["max_z"] for r in head])
    certificate = certificate_summary(max_z)
    from auv_marl.baselines.lmi import paper_problem

    modes = slowest_modes(paper_problem())
    result = {
        "steps": steps,
        "starts": {"n": starts.n, "jitter": starts.jitter, "seeds": list(starts.seeds)},
        "runs": runs,
        "spread": table,
        "claims": claims(per_start),
        "certificate": certificate,
        "synthesis": synthesis,
        "modes": modes,
        "deterministic": ["certificate", "synthesis", "modes"],
        "converged_time_s": median_or_none([r["converged_time_s"] for r in head]),
        "relative_error_500s": median_or_none([r["relative_error_at"].get("500")
                                               for r in head]),
        "input_set_violations": sum(r["input_set_violations"]
                                    for records in per_start.values() for r in records),
        "projection_active": {k: table["projection_active"][k]["median"] for k in per_start},
        "lmi_feasible": certificate["lmi_feasible"],
        "alpha2": certificate["alpha2"],
        "max_z": max_z,
        "loss_20pct_converged_time_s": median_or_none(
            [r["converged_time_s"] for r in per_start["loss_20pct"]]),
    }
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
    """The reproduction as text tables: every closed-loop figure as median [min–max]."""
    st, table = result["starts"], result["spread"]
    lines = [f"LMI reproduction (lmi_spiral_delay, {result['steps']} steps of 0.5 s), "
             f"{st['n']} perturbed starts (seeds {st['seeds'][0]}–{st['seeds'][-1]}, initial "
             f"positions +-{st['jitter']:g} m); cells: median [min–max] over the starts", ""]

    def cell(entry: dict, fmt: str, scale: float = 1.0, none: str = "-") -> str:
        """Median [min–max]; ``none`` names a start without a value ("never" settled)."""
        if entry["median"] is None:
            return none
        scaled = dict(entry, **{k: entry[k] * scale for k in ("median", "min", "max")})
        text = format_spread(scaled, fmt)
        return text.replace(f", {entry['n_none']} of {entry['n']} none",
                            f" ({entry['n_none']} {none})")

    def block(title: str, columns: list[tuple[str, Any]]) -> None:
        rows = [[label] + [render(label) for _, render in columns] for label in result["runs"]]
        head = ["run"] + [name for name, _ in columns]
        widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
        lines.append(title)
        for r in [head, *rows]:
            lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
        lines.append("")

    rel500 = table["relative_error_500s"].get("paper_ff")
    visual = result["claims"].get("paper_ff_rel500_below_10pct")
    if rel500 is not None and rel500["median"] is not None and visual is not None:
        conv5 = table["converged_5pct_time_s"]["paper_ff"]
        conv1 = table["converged_time_s"]["paper_ff"]
        lines += [
            "headline ([LMI] §5, Fig. 6-7: errors 'approach zero after 500 s', a visual "
            "statement, no threshold printed), read as a visual tolerance:",
            f"  paper_ff leaves {cell(rel500, '.2f', 100.0)} % of its initial error at 500 s "
            f"(below 10 % in {visual['holds']} of {visual['n']} starts); 5 % is reached at "
            f"{cell(conv5, '.1f', none='never')} s, 1 % (our criterion, stricter than the "
            f"paper's) at {cell(conv1, '.1f', none='never')} s",
            "  max z (table below): the paper's max_j z_j = 43.07 is improbable from the "
            "printed initial ranges, not unreachable (docs/baselines/lmi_consensus.md)", ""]

    block("consensus error max_i ||zeta_i|| [m]", [
        (f"e({t:g}s)", lambda k, t=t: cell(table["error_at"][k][f"{t:g}"], ".3f"))
        for t in REPORT_TIMES] + [("final", lambda k: cell(table["final_error"][k], ".3f"))])
    block("decay (rel500: max_i e_i(500 s)/e_i(0) [%]; conv1%/conv5%: time after which every "
          "e_i stays below 1 %/5 % of e_i(0) [s]; rate: ln(e(500)/e(1000))/500 s [1/s])", [
        ("rel500 [%]", lambda k: cell(table["relative_error_500s"][k], ".2f", 100.0)),
        ("conv1% [s]", lambda k: cell(table["converged_time_s"][k], ".1f", none="never")),
        ("conv5% [s]", lambda k: cell(table["converged_5pct_time_s"][k], ".1f",
                                      none="never")),
        ("rate [1/s]", lambda k: cell(table["decay_rate_per_s"][k], ".5f")),
    ])
    block("input set (viol.: commands outside U; S_U act.: commands S_U changed)", [
        ("viol.", lambda k: cell(table["input_set_violations"][k], ".0f")),
        ("S_U act.", lambda k: cell(table["projection_active"][k], ".0f")),
        ("max|pi|", lambda k: cell(table["max_raw_norm"][k], ".3f")),
        ("max z", lambda k: cell(table["max_z"][k], ".2f")),
    ])
    lines.append("claims (starts in which the claim holds):")
    for name, r in result["claims"].items():
        lines.append(f"  {name:32s} {r['holds']} of {r['n']}")
    lines += ["", "certificates, synthesis and modes below: deterministic (LMI feasibility and "
              "eigenvalues of fixed matrices), no spread over starts", ""]
    c, s, m = result["certificate"], result["synthesis"], result["modes"]
    h = c["corollary1_h_lower_bound"]
    delayed = m["delayed_one_percent_bound_s"]
    lines += [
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
        f"{c['growth_reading_feasible']}, alpha2 = {c['growth_reading_alpha2']} (conjecture, "
        f"not shown: that the printed alpha1 = 0.136, alpha2 = 2 come from this sign flip)",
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
