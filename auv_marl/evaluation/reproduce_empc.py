"""``auv-marl reproduce empc``: EMPC vs MPC vs backstepping on SPEC §1 scenarios A and B.

For each scenario (A = ``empc_obstacle_free``, B = ``empc_obstacles``) and policy (``empc``,
``mpc``, ``backstepping`` — run with raised plant limits so the unsaturated command is applied,
see ``backstepping.unbounded_env`` — and ``backstepping_saturated``) one seeded episode is run
and these metrics are reported (JSON: ``scenario → policy → metric``):

- ``ocp_solves`` (per follower), ``failures``, ``wall_time_s`` (whole run),
- ``policy_wall_time_s``: the time spent inside ``policy.act`` (the policy's share of
  ``wall_time_s``), and ``env_wall_time_s`` = the rest (environment step, views, the metric
  bookkeeping of this loop); for ``empc``: ``mpc_over_empc`` = MPC/EMPC ratios of
  ``ocp_solves``, ``wall_time`` and ``policy_time``,
- ``path_length`` (sum over followers, m) and ``path_length_per_agent``,
- ``formation_rmse`` — RMS formation error over t ≥ ``SETTLE_S`` (after convergence),
- ``convergence_time_s`` (env metric: error < 0.5 m for good), ``min_obstacle_clearance``,
  ``min_inter_vehicle_distance`` (leader included), ``collisions`` (agent-steps),
- ``speed_violations`` — agent-steps whose applied input exceeds the paper's bounds
  (|u|, |v|, |w| ≤ 2 m/s, |r| ≤ 1 rad/s),
- ``reached_target`` — every follower ends within ``TARGET_TOL_M`` of its formation slot.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

SCENARIOS = {"A": "empc_obstacle_free", "B": "empc_obstacles"}
POLICIES = ("empc", "mpc", "backstepping", "backstepping_saturated",
            "backstepping_saturated_literal")
# Report rows that are a registered policy with parameters: the literal reading of §5.1's
# saturation sentence (backstepping.py, ``saturation="literal"``).
VARIANTS = {"backstepping_saturated_literal": ("backstepping_saturated",
                                               {"saturation": "literal"})}
SETTLE_S = 8.0
TARGET_TOL_M = 1.0
PAPER_BOUNDS = np.array([2.0, 2.0, 2.0, 1.0])


def _episode(scenario: str, policy_name: str, seed: int, steps: int | None) -> dict[str, Any]:
    """One seeded episode and its metrics."""
    import auv_marl
    import auv_marl.baselines.backstepping as bs
    import auv_marl.baselines.empc  # noqa: F401  (registers empc, mpc)
    from auv_marl.baselines import make_policy

    overrides = {} if steps is None else {"max_steps": steps}
    if policy_name == "backstepping":
        env = bs.unbounded_env(scenario, **overrides)
    else:
        env = auv_marl.make_env(scenario, **overrides)
    registered, params = VARIANTS.get(policy_name, (policy_name, {}))
    policy = make_policy(registered, **params)
    env.reset(seed=seed)
    policy.reset(env, seed)
    errors, positions, speeds, times = [], [], [], []
    violations = 0
    policy_wall = 0.0
    start = time.perf_counter()
    while env.agents:
        views = env.local_views()
        acting = time.perf_counter()
        actions = policy.act(views)
        policy_wall += time.perf_counter() - acting
        _, _, _, _, infos = env.step(actions)
        applied = np.concatenate(env.core_state.applied)
        violations += int(np.sum(np.any(np.abs(applied) > PAPER_BOUNDS + 1e-9, axis=1)))
        errors.append([infos[a]["formation_error"] for a in sorted(infos)])
        from auv_marl.envs import core

        positions.append(core.positions(env.spec_core, env.core_state, np))
        speeds.append(applied)
        times.append(env.core_state.step * env.spec_core.dt)
    wall = time.perf_counter() - start
    metrics = env.episode_metrics()
    errors = np.asarray(errors)
    t = np.asarray(times)
    late = errors[t >= SETTLE_S]
    stats = policy.stats()
    solves = stats.get("ocp_solves", {a: 0 for a in env.spec_core.agent_names})
    return {
        "ocp_solves": solves,
        "failures": stats.get("failures", {}),
        "triggers": stats.get("trigger_steps", {}),
        "wall_time_s": wall,
        "policy_wall_time_s": policy_wall,
        "env_wall_time_s": wall - policy_wall,
        "path_length": float(sum(metrics["path_length"].values())),
        "path_length_per_agent": metrics["path_length"],
        "formation_rmse": float(np.sqrt(np.mean(late**2))) if late.size else math.nan,
        "convergence_time_s": metrics["convergence_time_s"],
        "min_obstacle_clearance": metrics["min_clearance"],
        "min_inter_vehicle_distance": metrics["min_inter_vehicle_distance"],
        "collisions": metrics["collisions"],
        "speed_violations": violations,
        "reached_target": bool(errors[-1].max() <= TARGET_TOL_M),
        "_series": {"t": t, "positions": np.asarray(positions), "speeds": np.asarray(speeds)},
    }


def reproduce(quick: bool = False, plots_dir: str | None = None, seed: int = 0) -> dict:
    """Run scenarios A and B with every policy; ``quick`` shortens the runs to 30 steps."""
    steps = 30 if quick else None
    result: dict[str, Any] = {}
    for label, scenario in SCENARIOS.items():
        result[label] = {}
        for name in POLICIES:
            result[label][name] = _episode(scenario, name, seed, steps)
        e, m = result[label]["empc"], result[label]["mpc"]
        e["mpc_over_empc"] = {
            "ocp_solves": sum(m["ocp_solves"].values()) / max(sum(e["ocp_solves"].values()), 1),
            "wall_time": m["wall_time_s"] / e["wall_time_s"],
            "policy_time": m["policy_wall_time_s"] / e["policy_wall_time_s"],
        }
    if plots_dir is not None:
        _plots(result, plots_dir)
    for per in result.values():
        for metrics in per.values():
            metrics.pop("_series", None)
    return result


def _plots(result: dict, plots_dir: str) -> None:
    import os

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(plots_dir, exist_ok=True)
    for label, per in result.items():
        fig = plt.figure(figsize=(14, 4))
        for i, name in enumerate(("empc", "mpc", "backstepping_saturated")):
            ax = fig.add_subplot(1, 4, i + 1, projection="3d")
            pos = per[name]["_series"]["positions"]
            for k in range(pos.shape[1]):
                ax.plot(pos[:, k, 0], pos[:, k, 1], pos[:, k, 2])
            ax.set_title(f"{label}: {name}")
        ax = fig.add_subplot(1, 4, 4)
        for name in ("empc", "mpc"):
            for agent, steps in per[name]["triggers"].items():
                ax.plot(steps, [f"{name} {agent}"] * len(steps), "|")
        ax.set_xlabel("step")
        ax.set_title("trigger instants")
        fig.tight_layout()
        fig.savefig(os.path.join(plots_dir, f"empc_{label}.png"), dpi=90)
        plt.close(fig)


def format_report(result: dict) -> str:
    """One table per scenario (rows: policies)."""
    lines = []
    head = (f"{'policy':30s} {'OCP solves':>14s} {'wall s':>8s} {'path m':>8s} {'RMSE m':>8s} "
            f"{'conv s':>7s} {'min obs':>8s} {'min veh':>8s} {'coll':>5s} {'speed viol':>10s} "
            f"{'target':>6s}")
    for label, per in result.items():
        lines += [f"Scenario {label} ({SCENARIOS[label]})", head, "-" * len(head)]
        for name, m in per.items():
            solves = "/".join(str(v) for v in m["ocp_solves"].values())
            conv = m["convergence_time_s"]
            lines.append(
                f"{name:30s} {solves:>14s} {m['wall_time_s']:8.2f} {m['path_length']:8.2f} "
                f"{m['formation_rmse']:8.3f} {('-' if conv is None else f'{conv:.1f}'):>7s} "
                f"{m['min_obstacle_clearance']:8.2f} {m['min_inter_vehicle_distance']:8.2f} "
                f"{m['collisions']:5d} {m['speed_violations']:10d} {str(m['reached_target']):>6s}"
            )
        e, mp = per["empc"], per["mpc"]
        ratio = e["mpc_over_empc"]
        lines.append(f"MPC/EMPC: OCP solves {ratio['ocp_solves']:.2f}x, wall time "
                     f"{ratio['wall_time']:.2f}x, policy time (inside act) "
                     f"{ratio['policy_time']:.2f}x ({mp['policy_wall_time_s']:.2f} s / "
                     f"{e['policy_wall_time_s']:.2f} s; the rest, environment: "
                     f"{mp['env_wall_time_s']:.2f} s / {e['env_wall_time_s']:.2f} s)")
        lines.append("")
    return "\n".join(lines)
