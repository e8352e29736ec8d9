"""Reproduction of DRPSC's Tables 4–5 (SPEC §4; Liu et al. 2025, §5.2).

Runs DRPSC (METM), FTSMC and SMC (relative trigger) on ``drpsc_auv_usv`` with the paper's
disturbances and with every disturbance ×5, and measures per agent and axis the convergence
time, SD of the control inputs, RMSE of the tracking errors (Table 4) and per control channel
the transmissions, their share of the samples and the minimum inter-event time (Table 5),
plus the PTSO estimation error at T_ob.

Each controller's two disturbance levels run in one compiled closed loop
(``baselines.drpsc.fast_loop``: the policy's pure controller step and the env's pure
transition in a jitted ``lax.scan``; checked against FormationEnv + policy by the tests);
the three controllers go to a process pool.

Errors (evaluation only, against the *true* leader): USV axes x, y, ψ = pose − (leader +
β); AUV ρ = ‖p − p_d‖ and the controller's LOS angles θ_L, φ_L. Convergence time = the
first time after which |e| stays ≤ ``BAND`` (0.05 m or rad) for the rest of the run.
Transmissions are counted on the normal-disturbance run; the SD of the control inputs is
that of the applied (saturated, ±300) actuator inputs of that run.

``trigger_ablation`` and ``disturbance_variation_events`` (and ``python -m
auv_marl.evaluation.reproduce_drpsc``) give the transmission analysis of
docs/baselines/drpsc.md: laws × triggers × eq. (46) variants, disturbance on/off, the
continuous loop, and the events needed just to follow the disturbance.
"""

from __future__ import annotations

import dataclasses
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

CONTROLLERS = ("drpsc", "ftsmc", "smc")
LEVELS = (1.0, 5.0)
BAND = 0.05
QUICK_STEPS = 700
SCENARIO = "drpsc_auv_usv"
_POLICY = {"drpsc": ("drpsc", "memory"), "drpsc_memoryless": ("drpsc", "relative"),
           "ftsmc": ("ftsmc", "relative"), "smc": ("smc", "relative")}


def make_scenario_env(disturbance_scale: float = 1.0, max_steps: int | None = None,
                      pitch_yaw: bool = False):
    """Build the DRPSC env with every group's disturbance scaled by ``disturbance_scale``.

    ``pitch_yaw=True``: the AUV disturbance's literal reading f_q = f_r = f_u
    (``world.ocean.drpsc_auv_disturbance``).
    """
    import auv_marl

    scenario = auv_marl.load_scenario(SCENARIO)
    team = []
    for group in scenario.team:
        disturbance = dict(group.disturbance)
        if disturbance_scale != 1.0:
            disturbance["scale"] = disturbance_scale
        if pitch_yaw and disturbance.get("type") == "drpsc_auv":
            disturbance["pitch_yaw"] = True
        team.append(dataclasses.replace(group, disturbance=disturbance))
    scenario = dataclasses.replace(scenario, team=tuple(team))
    if max_steps is not None:
        scenario = dataclasses.replace(scenario, max_steps=max_steps)
    return auv_marl.make_env(scenario)


def run_controller(controller: str, steps: int, seed: int,
                   levels: tuple = LEVELS) -> dict[str, Any]:
    """Both disturbance levels of one controller; traces and trigger statistics per level."""
    import auv_marl.baselines.drpsc  # noqa: F401  (registers the policies)
    from auv_marl.baselines.drpsc.fast_loop import simulate
    from auv_marl.baselines.drpsc.policy import team_controller

    env = make_scenario_env(1.0, steps)
    spec = env.spec_core
    law, trigger = _POLICY[controller]
    team = team_controller(spec, law, trigger)
    runs = []
    for level in levels:
        (_, ctrl), trace = simulate(env, team, steps, scale=level, seed=seed)
        transmissions, gaps = {}, {}
        for grp, trig in zip(team.groups, ctrl.trigger):
            names = grp.spec.model.input_names
            count, gap = np.asarray(trig.count), grp.trigger.min_inter_event_s(trig)
            for k, agent in enumerate(grp.spec.agent_names):
                transmissions[agent] = {c: int(count[k, j]) for j, c in enumerate(names)}
                gaps[agent] = {c: float(gap[k, j]) for j, c in enumerate(names)}
        initial = team.observer.initial
        est0 = initial if initial is not None else np.asarray(ctrl.observer.estimate)
        lead0 = np.asarray(env.core_state.leader)
        diff0 = est0 - lead0
        diff0[:, 3] = _wrap(diff0[:, 3])
        limits = np.concatenate([np.broadcast_to(np.asarray(g.input_limit, float), (g.count, 3))
                                 for g in spec.groups])
        runs.append({"errors": trace.errors,
                     "applied": np.clip(trace.commands, -limits, limits),
                     "est_err": trace.estimate_error,
                     "est_err0": np.linalg.norm(diff0, axis=1),
                     "stats": {"transmissions": transmissions, "min_inter_event_s": gaps},
                     "agents": list(spec.agent_names),
                     "channels": {a: list(v) for a, v in transmissions.items()},
                     "dt": spec.dt, "steps": steps})
    return {"levels": list(levels), "runs": runs}


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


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
        workers: Process-pool size (default: one process per controller if more than one
            CPU, else 1).

    """
    steps = steps or (QUICK_STEPS if quick else 35_000)
    if workers is None:
        workers = len(CONTROLLERS) if (os.cpu_count() or 1) > 1 else 1
    if workers > 1:
        with ProcessPoolExecutor(min(workers, len(CONTROLLERS))) as pool:
            out = list(pool.map(run_controller, CONTROLLERS, [steps] * len(CONTROLLERS),
                                [seed] * len(CONTROLLERS)))
    else:
        out = [run_controller(c, steps, seed) for c in CONTROLLERS]
    by = {(c, level): run for c, o in zip(CONTROLLERS, out)
          for level, run in zip(o["levels"], o["runs"])}
    runs = [by[(CONTROLLERS[0], LEVELS[0])]]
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
                ch: float(np.std(normal["applied"][:, i, j])) for j, ch in enumerate(chans)}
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


ABLATION = (("drpsc", "memory", True, True), ("drpsc", "memory", True, False),
            ("drpsc", "relative", True, True), ("drpsc", "memory", False, True),
            ("drpsc", "relative", False, True), ("ftsmc", "relative", False, True),
            ("ftsmc", "relative", True, True), ("ftsmc", "memory", False, True),
            ("smc", "relative", False, True), ("smc", "relative", True, True),
            ("smc", "memory", False, True))
"""(law, trigger, eq. 46 shaping, eq. 46 Θ offsets) combinations of the transmission ablation."""

STEADY_FROM_S = 20.0
"""Start of the "steady" window of the ablation [s] (after every transient of the run)."""


def trigger_ablation(steps: int = 5000, seed: int = 0, scale: float = 1.0,
                     continuous: bool = False, variants: tuple = ABLATION,
                     gains: dict | None = None, pitch_yaw: bool = False) -> list[dict[str, Any]]:
    """Transmission % per channel for each (law, trigger, shaping, Θ) of ``variants``.

    Per row: the AUV's channels and the USVs' mean per channel over the whole run
    (``auv_pct``, ``usv_mean_pct``, from the trigger counters) and after ``STEADY_FROM_S``
    (``*_steady_pct``: samples at which the held command changed).

    Args:
        steps: Samples per run.
        seed: Episode seed.
        scale: Disturbance factor (0 switches the disturbances off).
        continuous: Set ξ₁ = ξ₂ = 0 (every sample transmits, a continuous loop) and also
            report the median per-sample change of τ̄ after ``STEADY_FROM_S`` divided by the
            median §5.1 threshold ξ₁|τ̄| + ξ₂ (``*_change_over_threshold``): below 1 the
            command itself moves less than the threshold per sample.
        variants: (law, trigger, shaped, Θ offsets) rows to run (default ``ABLATION``).
        gains: ``GroupGains`` overrides applied to every row, both vehicle types (e.g.
            ``{"upsilon": 0.3}``; sensitivity only).
        pitch_yaw: Apply the AUV surge disturbance to pitch and yaw as well (the literal
            reading of §5.1's f_ƛ,A, see ``make_scenario_env``).

    """
    import auv_marl.baselines.drpsc  # noqa: F401
    from auv_marl.baselines.drpsc.fast_loop import simulate
    from auv_marl.baselines.drpsc.policy import team_controller

    env = make_scenario_env(1.0, steps, pitch_yaw=pitch_yaw)
    start = int(round(STEADY_FROM_S / env.spec_core.dt))
    rows = []
    for law, trigger, shaped, theta in variants:
        team = team_controller(env.spec_core, law, trigger, shaped, theta_terms=theta,
                               gains=gains)
        xi1 = np.concatenate([g.trigger.xi1 for g in team.groups])
        xi2 = np.concatenate([g.trigger.xi2 for g in team.groups])
        if continuous:
            for g in team.groups:
                g.trigger.xi1[:], g.trigger.xi2[:] = 0.0, 0.0
        (_, ctrl), trace = simulate(env, team, steps, scale=scale, seed=seed)
        auv = [i for g in team.groups if g.auv
               for i in range(g.spec.start, g.spec.start + g.spec.count)]
        pct = 100.0 * np.concatenate([np.asarray(t.count) for t in ctrl.trigger]) / steps
        change = np.abs(np.diff(trace.commands[start:], axis=0))
        steady = 100.0 * (change > 0).mean(axis=0)
        usv = [i for i in range(pct.shape[0]) if i not in auv]
        row = {"law": law, "trigger": trigger, "shaped": shaped, "theta": theta,
               "auv_pct": pct[auv].mean(axis=0).tolist(),
               "usv_mean_pct": pct[usv].mean(axis=0).tolist(),
               "auv_steady_pct": steady[auv].mean(axis=0).tolist(),
               "usv_mean_steady_pct": steady[usv].mean(axis=0).tolist()}
        if continuous:
            thr = xi1 * np.abs(trace.commands[start:-1]) + xi2
            ratio = np.median(change, axis=0) / np.median(thr, axis=0)
            row["auv_change_over_threshold"] = ratio[auv].mean(axis=0).tolist()
            row["usv_change_over_threshold"] = ratio[usv].mean(axis=0).tolist()
        rows.append(row)
    return rows


def disturbance_variation_events(steps: int = 35_000, scale: float = 1.0,
                                 held: dict[str, np.ndarray] | None = None) -> dict[str, Any]:
    """Transmissions needed only to follow the disturbance on each actuated channel.

    Between two events |τ̄ − τ_E| < ξ₁|τ_E| + ξ₂, so a command that cancels a disturbance
    f(t) needs at least TV(f) / (ξ₁ max|τ_E| + ξ₂) events, TV(f) = Σ_k |f(t_{k+1}) − f(t_k)|
    the total variation over the run. Returned per group: TV(f) per channel [N, N·m] and
    that number of events as % of ``steps``, for ``held`` = typical |τ_E| per channel
    (default 0, i.e. the threshold ξ₂ alone is the largest possible bound).
    """
    import auv_marl.baselines.drpsc  # noqa: F401
    from auv_marl.baselines.drpsc.params import AUV_GAINS, USV_GAINS

    env = make_scenario_env(scale, steps)
    t = np.arange(steps + 1) * env.spec_core.dt
    out: dict[str, Any] = {}
    for group in env.spec_core.groups:
        auv = group.model.name == "auv5"
        f = np.asarray(group.disturbance.value(t, np))[:, [0, 3, 4] if auv else [0, 1, 2]]
        tv = np.abs(np.diff(f, axis=0)).sum(axis=0)
        g = AUV_GAINS if auv else USV_GAINS
        mag = np.zeros(3) if held is None else np.asarray(held[group.model.name], float)
        events = tv / (g.xi1 * mag + g.xi2)
        out[group.model.name] = {"channels": list(group.model.input_names),
                                 "total_variation": tv.tolist(),
                                 "events_pct": (100.0 * events / steps).tolist()}
    return out


def _main() -> None:
    """``python -m auv_marl.evaluation.reproduce_drpsc``: the ablation tables of the docs."""
    import argparse

    parser = argparse.ArgumentParser(description=_main.__doc__)
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--scale", type=float, default=1.0, help="disturbance factor")
    parser.add_argument("--upsilon", type=float, help="override Υ (every law, both types)")
    parser.add_argument("--continuous", action="store_true",
                        help="ξ₁ = ξ₂ = 0; print per-sample change / §5.1 threshold")
    parser.add_argument("--pitch-yaw", action="store_true",
                        help="AUV disturbance also on q and r (literal f_ƛ,A of §5.1)")
    args = parser.parse_args()
    gains = {"upsilon": args.upsilon} if args.upsilon is not None else None
    print(f"{args.steps} samples, disturbance x{args.scale}"
          f"{' (AUV also on q, r)' if args.pitch_yaw else ''}, gains {gains or 'of §5.1'}; "
          f"whole run | after {STEADY_FROM_S:.0f} s")
    keys = ("auv_pct", "usv_mean_pct", "auv_steady_pct", "usv_mean_steady_pct")
    if args.continuous:
        keys = ("auv_change_over_threshold", "usv_change_over_threshold")
    print(f"{'law':6}{'trigger':10}{'shaped':8}{'theta':7}" + "".join(f"{k:>28}" for k in keys))
    for r in trigger_ablation(args.steps, scale=args.scale, continuous=args.continuous,
                              gains=gains, pitch_yaw=args.pitch_yaw):
        cells = [" / ".join(f"{v:.3g}" for v in r[k]) for k in keys]
        print(f"{r['law']:6}{r['trigger']:10}{r['shaped']!s:8}{r['theta']!s:7}"
              + "".join(f"{c:>28}" for c in cells))


if __name__ == "__main__":
    _main()
