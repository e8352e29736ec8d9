"""Reproduction of DRPSC's Tables 4–5 (SPEC §4; Liu et al. 2025, §5.2).

Runs DRPSC (METM), FTSMC and SMC (relative trigger) on ``drpsc_auv_usv`` with the paper's
disturbances and with every disturbance ×5, and measures per agent and axis the convergence
time, SD of the control inputs, RMSE of the tracking errors (Table 4) and per control channel
the transmissions, their share of the samples and the minimum inter-event time (Table 5),
plus the PTSO estimation error at T_ob. Runs go to a process pool (one per controller ×
disturbance level).

Errors (evaluation only, against the *true* leader): USV axes x, y, ψ = pose − (leader +
β); AUV ρ = ‖p − p_d‖ and the controller's LOS angles θ_L, φ_L. Convergence time = the
first time after which |e| stays ≤ ``BAND`` (0.05 m or rad) for the rest of the run.
"""

from __future__ import annotations

import dataclasses
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

CONTROLLERS = ("drpsc", "ftsmc", "smc")
BAND = 0.05
QUICK_STEPS = 700
SCENARIO = "drpsc_auv_usv"


def make_scenario_env(disturbance_scale: float = 1.0, max_steps: int | None = None):
    """Build the DRPSC env with every group's disturbance scaled by ``disturbance_scale``."""
    import auv_marl

    scenario = auv_marl.load_scenario(SCENARIO)
    if disturbance_scale != 1.0:
        team = tuple(dataclasses.replace(g, disturbance={**g.disturbance,
                                                         "scale": disturbance_scale})
                     for g in scenario.team)
        scenario = dataclasses.replace(scenario, team=team)
    if max_steps is not None:
        scenario = dataclasses.replace(scenario, max_steps=max_steps)
    return auv_marl.make_env(scenario)


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def run_one(controller: str, scale: float, steps: int, seed: int) -> dict[str, Any]:
    """One episode; returns the per-step error/command traces and the trigger statistics."""
    import auv_marl.baselines.drpsc  # noqa: F401  (registers the policies)
    from auv_marl.baselines.policy import make_policy
    from auv_marl.envs import core

    env = make_scenario_env(scale, steps)
    policy = make_policy(controller)
    env.reset(seed=seed)
    policy.reset(env, seed)
    spec = env.spec_core
    n = spec.n_followers
    errors = np.zeros((steps, n, 3))
    commands = np.zeros((steps, n, 3))
    est_err = np.zeros((steps, n))
    auv_rows = [g.start for g in spec.groups if g.model.name == "auv5"]
    for k in range(steps):
        env.step(policy.act(env.local_views()))
        state = env.core_state
        lead = np.asarray(state.leader)
        t = state.step * spec.dt
        offsets = core.formation_offsets(spec, t, np.full(n, lead[3]), np)
        for grp, pol_grp, x in zip(spec.groups, policy._groups, state.groups):
            rows = slice(grp.start, grp.start + grp.count)
            commands[k, rows] = pol_grp.trigger.held
            if grp.model.name == "auv5":
                errors[k, rows, 0] = np.linalg.norm(x[:, :3] - lead[:3] - offsets[rows], axis=1)
                errors[k, rows, 1:] = pol_grp.errors[:, 1:]
            else:
                errors[k, rows, :2] = x[:, :2] - lead[:2] - offsets[rows, :2]
                errors[k, rows, 2] = _wrap(x[:, 2] - lead[3])
        truth = np.concatenate([lead[:4], lead[4:]])
        diff = policy.observer.estimate - truth
        diff[:, 3] = _wrap(diff[:, 3])
        est_err[k] = np.linalg.norm(diff, axis=1)
    initial = policy.observer._initial
    diff0 = (initial if initial is not None else policy.observer.estimate) - truth
    stats = policy.stats()
    return {"errors": errors, "commands": commands, "est_err": est_err,
            "est_err0": np.linalg.norm(_wrap_heading(diff0, lead), axis=1),
            "stats": stats, "agents": list(spec.agent_names), "auv_rows": auv_rows,
            "channels": {a: list(v) for a, v in stats["transmissions"].items()},
            "dt": spec.dt, "steps": steps}


def _wrap_heading(diff, lead):
    out = diff.copy()
    out[:, 3] = _wrap(out[:, 3])
    return out


def _axes(agent: str) -> tuple[str, ...]:
    return ("rho", "theta_L", "phi_L") if agent.startswith("auv") else ("x", "y", "psi")


def _convergence(e: np.ndarray, dt: float) -> float:
    out = np.flatnonzero(np.abs(e) > BAND)
    return 0.0 if out.size == 0 else float((out[-1] + 1) * dt)


def reproduce(quick: bool = False, plots_dir: str | None = None, seed: int = 0,
              steps: int | None = None, workers: int | None = None) -> dict:
    """Run the comparison; returns the JSON-able result dict (keys in the module docstring).

    Args:
        quick: Shortened runs (``QUICK_STEPS`` samples) for tests.
        plots_dir: If given, error plots are written there.
        seed: Episode seed (same for every controller).
        steps: Samples per run (default 35,000, or ``QUICK_STEPS`` if quick).
        workers: Process-pool size (default: CPU count, at most 6).

    """
    steps = steps or (QUICK_STEPS if quick else 35_000)
    jobs = [(c, s) for c in CONTROLLERS for s in (1.0, 5.0)]
    workers = workers or min(len(jobs), os.cpu_count() or 1)
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            runs = list(pool.map(run_one, *zip(*[(c, s, steps, seed) for c, s in jobs])))
    else:
        runs = [run_one(c, s, steps, seed) for c, s in jobs]
    by = {(c, s): r for (c, s), r in zip(jobs, runs)}
    result: dict[str, Any] = {k: {} for k in (
        "convergence_time_s", "control_sd", "rmse_normal", "rmse_large", "transmissions",
        "transmission_pct", "min_inter_event_s", "ptso_error_ratio_at_t_ob")}
    result["steps"], result["dt"], result["seed"] = steps, runs[0]["dt"], seed
    t_ob = int(round(5.0 / runs[0]["dt"])) - 1
    for c in CONTROLLERS:
        normal, large = by[(c, 1.0)], by[(c, 5.0)]
        for key in result:
            if isinstance(result[key], dict):
                result[key][c] = {}
        for i, agent in enumerate(normal["agents"]):
            axes, chans = _axes(agent), normal["channels"][agent]
            e_n, e_l = normal["errors"][:, i], large["errors"][:, i]
            result["convergence_time_s"][c][agent] = {
                a: _convergence(e_n[:, j], normal["dt"]) for j, a in enumerate(axes)}
            result["rmse_normal"][c][agent] = {
                a: float(np.sqrt(np.mean(e_n[:, j] ** 2))) for j, a in enumerate(axes)}
            result["rmse_large"][c][agent] = {
                a: float(np.sqrt(np.mean(e_l[:, j] ** 2))) for j, a in enumerate(axes)}
            result["control_sd"][c][agent] = {
                ch: float(np.std(normal["commands"][:, i, j])) for j, ch in enumerate(chans)}
            tx = normal["stats"]["transmissions"][agent]
            result["transmissions"][c][agent] = dict(tx)
            result["transmission_pct"][c][agent] = {ch: 100.0 * v / steps for ch, v in tx.items()}
            result["min_inter_event_s"][c][agent] = {
                ch: (v if np.isfinite(v) else None)
                for ch, v in normal["stats"]["min_inter_event_s"][agent].items()}
            if steps > t_ob:
                ratio = normal["est_err"][t_ob, i] / max(normal["est_err0"][i], 1e-12)
                result["ptso_error_ratio_at_t_ob"][c][agent] = float(ratio)
    if plots_dir:
        _plot(by, plots_dir)
    return result


def _plot(by: dict, plots_dir: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(plots_dir, exist_ok=True)
    fig, axes = plt.subplots(2, 3, figsize=(12, 6), sharex=True)
    for c in CONTROLLERS:
        run = by[(c, 1.0)]
        t = np.arange(run["steps"]) * run["dt"]
        for j in range(3):
            axes[0, j].plot(t, run["errors"][:, 1, j], label=c)
            axes[1, j].plot(t, run["errors"][:, 0, j], label=c)
    axes[0, 0].set_title("USV 2: x, y, ψ error")
    axes[1, 0].set_title("AUV: ρ, θ_L, φ_L")
    axes[0, 0].legend()
    fig.savefig(os.path.join(plots_dir, "drpsc_errors.png"), dpi=100)
    plt.close(fig)


def format_report(result: dict) -> str:
    """Tables 4 and 5 analogues as text."""
    lines = [f"DRPSC reproduction: {result['steps']} samples at dt = {result['dt']} s, "
             f"seed {result['seed']}", "",
             "Table 4 analogue (DRPSC / FTSMC / SMC)",
             f"{'agent':8}{'axis':9}{'conv. time [s]':>24}{'RMSE normal':>28}{'RMSE 5x':>28}"]
    fmt = lambda vals, p: "/".join(f"{v:.{p}f}" for v in vals)  # noqa: E731
    agents = list(result["convergence_time_s"]["drpsc"])
    for agent in agents:
        for axis in result["convergence_time_s"]["drpsc"][agent]:
            conv = [result["convergence_time_s"][c][agent][axis] for c in CONTROLLERS]
            rn = [result["rmse_normal"][c][agent][axis] for c in CONTROLLERS]
            rl = [result["rmse_large"][c][agent][axis] for c in CONTROLLERS]
            lines.append(f"{agent:8}{axis:9}{fmt(conv, 2):>24}{fmt(rn, 4):>28}{fmt(rl, 4):>28}")
    lines += ["", "Control SD [N or N·m] and Table 5 analogue: transmissions (% of samples), "
              "min inter-event [s]", f"{'agent':8}{'channel':9}{'SD':>24}"
              f"{'DRPSC':>22}{'FTSMC':>22}{'SMC':>22}"]
    for agent in agents:
        for ch in result["transmissions"]["drpsc"][agent]:
            sd = [result["control_sd"][c][agent][ch] for c in CONTROLLERS]
            cells = []
            for c in CONTROLLERS:
                n = result["transmissions"][c][agent][ch]
                pct = result["transmission_pct"][c][agent][ch]
                gap = result["min_inter_event_s"][c][agent][ch]
                cells.append(f"{n} ({pct:.2f}%) {gap if gap is not None else '-'}")
            lines.append(f"{agent:8}{ch:9}{fmt(sd, 3):>24}" + "".join(f"{x:>22}" for x in cells))
    ratios = result["ptso_error_ratio_at_t_ob"].get("drpsc", {})
    if ratios:
        lines += ["", "PTSO ‖χ̃(T_ob)‖ / ‖χ̃(0)‖ (DRPSC run): "
                  + ", ".join(f"{a} {v:.2e}" for a, v in ratios.items())]
    return "\n".join(lines)
