"""Compare broadcast triggers (learned and scripted) on equal terms.

Every trigger drives the same base controller (``formation_pd``) on the same scenario and the
same held-out seeds (``EVAL_SEED_OFFSET + seed + e``; training runs in the batched JAX env with
JAX keys, never with these numpy seeds). Per trigger: transmission rate (per agent per step),
formation RMSE, minimum clearance, collisions — means with 95 % confidence intervals
(Student t over episodes).

``engine="ray"`` runs the same episodes as parallel Ray tasks (a local Ray instance, or a
cluster by ``address``; :mod:`auv_marl.evaluation.ray_engine`). Every episode depends only on
its trigger spec, scenario and seed (each policy is fully re-seeded at ``reset``), so both
engines give identical results.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auv_marl.baselines.broadcast_triggers import TriggeredPolicy
from auv_marl.registry import make_env
from auv_marl.rollout import run_episode

EVAL_SEED_OFFSET = 100_000
PERIODIC_SWEEP = (1, 2, 3, 4, 6, 8, 12)
DEVIATION_SWEEP = (0.02, 0.05, 0.1, 0.2, 0.4, 0.8)
METRICS = ("transmission_rate", "formation_rmse", "min_clearance", "collisions")


def make_trigger_policy(spec: str) -> Any:
    """Policy for a trigger spec: ``learned[:PATH]``, ``always``, ``periodic:K``, ``et:EPS``."""
    if spec == "learned" or spec.startswith("learned:"):
        from auv_marl.training.learned import LearnedTrigger

        path = spec.partition(":")[2] or None
        return LearnedTrigger(path)
    return TriggeredPolicy(spec)


def _mean_ci(values: list[float]) -> dict[str, float]:
    from scipy import stats

    array = np.asarray(values, dtype=float)
    finite = array[np.isfinite(array)]
    if finite.size == 0:
        return {"mean": float("inf"), "ci95": 0.0}
    mean = float(finite.mean())
    if finite.size < 2:
        return {"mean": mean, "ci95": float("nan")}
    half = stats.t.ppf(0.975, finite.size - 1) * finite.std(ddof=1) / math.sqrt(finite.size)
    return {"mean": mean, "ci95": float(half)}


def episode_seeds(episodes: int, seed: int) -> list[int]:
    """The held-out episode seeds of an evaluation."""
    return [EVAL_SEED_OFFSET + seed + e for e in range(episodes)]


def run_trigger_episodes(scenario: str, spec: str, seeds: list[int],
                         progress: Any = None) -> list[dict[str, float]]:
    """Run one held-out episode per seed under one trigger; the METRICS of each episode.

    ``progress``, if given, is called as ``progress(spec, done, total)`` after each episode.
    """
    policy = make_trigger_policy(spec)
    rows = []
    for done, episode_seed in enumerate(seeds, start=1):
        metrics = run_episode(make_env(scenario), policy, episode_seed)
        rows.append({m: float(metrics[m]) for m in METRICS})
        if progress is not None:
            progress(spec, done, len(seeds))
    return rows


def summarise(rows: list[dict[str, float]]) -> dict[str, Any]:
    """Means with 95 % CIs over the per-episode metrics of one trigger."""
    return {m: _mean_ci([row[m] for row in rows]) for m in METRICS} | {"episodes": len(rows)}


def evaluate_trigger(scenario: str, spec: str, episodes: int, seed: int) -> dict[str, Any]:
    """Run ``episodes`` held-out episodes of one trigger; metrics with 95 % CIs."""
    return summarise(run_trigger_episodes(scenario, spec, episode_seeds(episodes, seed)))


ENGINES = ("serial", "ray")


def evaluate(scenario: str, specs: list[str], episodes: int = 10, seed: int = 0,
             sweep: bool = False, engine: str = "serial", address: str | None = None,
             num_cpus: int | None = None, progress: Any = None) -> dict[str, Any]:
    """Evaluate every trigger spec (plus, with ``sweep``, the scripted parameter sweeps).

    Args:
        scenario: Scenario name or path.
        specs: Trigger specs (see :func:`make_trigger_policy`).
        episodes: Held-out episodes per trigger.
        seed: Offset of the held-out seeds.
        sweep: Add the scripted triggers' parameter sweeps.
        engine: ``"serial"`` (this process) or ``"ray"`` (parallel Ray tasks).
        address: Ray only: cluster to join (default: a local instance).
        num_cpus: Ray only: CPUs of the local instance (default: all).
        progress: Serial only: ``progress(spec, done, total)`` after each episode.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine: expected one of {ENGINES}, got {engine!r}")
    specs = list(specs)
    if sweep:
        specs += [f"periodic:{k}" for k in PERIODIC_SWEEP]
        specs += [f"et:{eps}" for eps in DEVIATION_SWEEP]
    specs = list(dict.fromkeys(specs))
    seeds = episode_seeds(episodes, seed)
    if engine == "ray":
        from auv_marl.evaluation.ray_engine import run_episodes_ray

        per_spec = run_episodes_ray(scenario, specs, seeds, address=address, num_cpus=num_cpus)
    else:
        per_spec = {spec: run_trigger_episodes(scenario, spec, seeds, progress)
                    for spec in specs}
    results = {spec: summarise(per_spec[spec]) for spec in specs}
    return {"scenario": scenario, "episodes": episodes, "seed": seed, "triggers": results,
            "dominating": dominated_by(results)}


def dominated_by(results: dict[str, Any]) -> dict[str, list[str]]:
    """For each trigger, the ones with lower rate AND lower RMSE beyond both 95 % CIs."""
    out = {}
    for name, mine in results.items():
        beaten = []
        for other, theirs in results.items():
            if other == name:
                continue
            rate_gap = mine["transmission_rate"]["mean"] - theirs["transmission_rate"]["mean"]
            rmse_gap = mine["formation_rmse"]["mean"] - theirs["formation_rmse"]["mean"]
            rate_ci = mine["transmission_rate"]["ci95"] + theirs["transmission_rate"]["ci95"]
            rmse_ci = mine["formation_rmse"]["ci95"] + theirs["formation_rmse"]["ci95"]
            if rate_gap > rate_ci and rmse_gap > rmse_ci:
                beaten.append(other)
        out[name] = beaten
    return out


def format_table(result: dict[str, Any]) -> str:
    """The comparison as a text table."""
    lines = [
        f"scenario {result['scenario']}, {result['episodes']} held-out episodes per trigger",
        f"{'trigger':22s} {'tx rate':>16s} {'formation RMSE [m]':>22s} {'min clear.':>10s} "
        f"{'collisions':>10s}  dominated by",
    ]
    for name, r in result["triggers"].items():
        rate, rmse = r["transmission_rate"], r["formation_rmse"]
        clear = r["min_clearance"]["mean"]
        clear_text = "inf" if not math.isfinite(clear) else f"{clear:.2f}"
        lines.append(
            f"{name:22s} {rate['mean']:8.3f} ± {rate['ci95']:.3f} "
            f"{rmse['mean']:12.3f} ± {rmse['ci95']:.3f} {clear_text:>10s} "
            f"{r['collisions']['mean']:10.1f}  {', '.join(result['dominating'][name]) or '-'}"
        )
    return "\n".join(lines)


def pareto_plot(result: dict[str, Any], path: str) -> None:
    """Transmission rate vs formation RMSE, scripted sweeps as lines, the rest as points."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    groups: dict[str, list] = {"periodic": [], "et": [], "other": []}
    for name, r in result["triggers"].items():
        key = name.split(":")[0] if name.split(":")[0] in ("periodic", "et") else "other"
        groups[key].append((name, r))
    for key, marker in (("periodic", "o-"), ("et", "s-")):
        rows = sorted(groups[key], key=lambda item: item[1]["transmission_rate"]["mean"])
        if rows:
            ax.plot([r["transmission_rate"]["mean"] for _, r in rows],
                    [r["formation_rmse"]["mean"] for _, r in rows], marker, label=key)
    for name, r in groups["other"]:
        ax.errorbar(r["transmission_rate"]["mean"], r["formation_rmse"]["mean"],
                    xerr=r["transmission_rate"]["ci95"], yerr=r["formation_rmse"]["ci95"],
                    fmt="*", markersize=12, label=name)
    ax.set_xlabel("transmission rate [per agent per step]")
    ax.set_ylabel("formation RMSE [m]")
    ax.set_title(f"triggers on {result['scenario']}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
