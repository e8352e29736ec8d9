"""``auv-marl reproduce empc``: EMPC vs MPC vs backstepping on A and B, over perturbed starts.

Wang et al., "Multiple Autonomous Underwater Vehicle Formation Obstacle Avoidance Control
Using Event-Triggered Model Predictive Control" (JMSE): scenario A = ``empc_obstacle_free``
(§5.1), B = ``empc_obstacles`` (§5.2).  For each
scenario and policy (``empc``, ``mpc``, ``backstepping`` — run with raised plant limits so the
unsaturated command is applied, see ``backstepping.unbounded_env`` — ``backstepping_saturated``
and its literal-§5.1 variant) one episode is run from every perturbed start of ``starts``
(episode seed s, the followers' initial positions moved by ``starts.jitter``, see
``evaluation.spread``), and these metrics are measured per start:

- ``ocp_solves`` (per follower), ``failures``, ``wall_time_s`` (whole run),
- ``policy_wall_time_s``: the time spent inside ``policy.act``, and ``env_wall_time_s`` = the
  rest (environment step, views, the bookkeeping of this loop),
- ``path_length`` (sum over followers, m) and ``path_length_per_agent``,
- ``formation_rmse`` — RMS formation error over t ≥ ``SETTLE_S`` (after convergence; ``None``
  on runs shorter than that),
- ``convergence_time_s`` (env metric: error < 0.5 m for good; ``None``: never) and
  ``settling_<b>m_s`` for the tighter bands ``SETTLING_BANDS_M`` (the same definition: first
  time after which every follower's error stays below b; the paper prints no threshold),
  ``min_obstacle_clearance``, ``min_inter_vehicle_distance`` (leader included), ``collisions``
  (agent-steps),
- ``speed_violations`` — agent-steps whose applied input exceeds the paper's bounds
  (|u|, |v|, |w| ≤ 2 m/s, |r| ≤ 1 rad/s),
- ``reached_target`` — every follower ends within ``TARGET_TOL_M`` of its formation slot.

Result: ``result[label][policy][metric]`` is the **median over the starts** (per follower for
the dicts; ``mpc_over_empc`` under ``empc``: MPC/EMPC ratios of ``ocp_solves``, ``wall_time``
and ``policy_time``, paired per start); ``result["spread"][figure]["A/empc"]`` the
``spread`` (median, min, max, values) of each headline figure; ``result["rates"][claim]`` the
``rate`` of each claim, paired per start (``CLAIMS``).  Wall-clock ratios depend on the machine
and its load: they are reported with their spread, never claimed.  ``result["random_fields"]``:
EMPC and ``formation_pd`` on ``random_obstacle_field`` fields (seeds = the start seeds), with
the clearance also measured on a fine time grid between the env's samples
(``run_random_field``).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

import auv_marl
import auv_marl.baselines.backstepping as bs
import auv_marl.baselines.empc  # noqa: F401  (registers empc, mpc)
from auv_marl.baselines import make_policy
from auv_marl.dynamics.integrators import integrate_model
from auv_marl.envs import core
from auv_marl.evaluation.spread import PerturbedStarts, format_spread, rate, spread
from auv_marl.rollout import run_episode
from auv_marl.world.obstacles import make_obstacles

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
SOLVE_RATIO = 4.0  # the paper's claim: EMPC solves far fewer OCPs (here: ≥ 4× fewer)
RMSE_RATIO = 1.1  # EMPC's formation RMSE after settling within 10 % of MPC's
SAFE_DISTANCE = 1.0  # R_o of both scenarios (``baseline.safe_distance``)
SETTLING_BANDS_M = (0.2, 0.1, 0.05)  # besides the env's 0.5 m (``convergence_time_s``)
ABOUT_4_S = (3.5, 4.5)  # "about 4 s" ([EMPC] §5.1, Fig. 7b) read as 4 ± 0.5 s

# The paper's figures ([EMPC] §5.1, §5.2), printed next to ours: whole-simulation durations
# (MATLAB; A: MPC 156.58 s, EMPC 34.69 s; B: MPC 156.58 s, EMPC 45.32 s), MPC's time to follow
# the desired trajectory in A (Fig. 7b, "about 4 s"); the path and B-convergence claims are
# qualitative (Fig. 12, 19; "the formation convergence rate is faster" with EMPC).
PAPER = {
    "A": {"mpc_run_s": 156.58, "empc_run_s": 34.69, "mpc_convergence_s": 4.0,
          "path": "EMPC shorter than MPC (Fig. 12; lengths not printed)",
          "convergence": "MPC about 4 s (Fig. 7b; EMPC faster, no figure)"},
    "B": {"mpc_run_s": 156.58, "empc_run_s": 45.32, "mpc_convergence_s": None,
          "path": "EMPC shorter than MPC (Fig. 19; lengths not printed)",
          "convergence": "EMPC converges faster than MPC (no figure)"},
}

# Figures reported with their spread: (figure, metric key or None for derived, policies).
FIGURES = ("ocp_solves", "formation_rmse", "convergence_time_s",
           *(f"settling_{b:g}m_s" for b in SETTLING_BANDS_M), "min_obstacle_clearance",
           "min_inter_vehicle_distance", "collisions", "path_length", "speed_violations",
           "wall_time_s", "policy_wall_time_s", "env_wall_time_s")
CLAIMS = {
    "empc_solves_4x_fewer_ocps": "MPC solves ≥ 4× as many OCPs as EMPC (paired per start)",
    "empc_safe": "EMPC: 0 collisions and min obstacle clearance ≥ R_o",
    "mpc_safe": "MPC: 0 collisions and min obstacle clearance ≥ R_o",
    "empc_rmse_within_10pct_of_mpc": "EMPC formation RMSE after settling ≤ 1.1 × MPC's",
    "empc_reaches_target": "EMPC: every follower ends within 1 m of its slot",
    "empc_within_speed_bounds": "EMPC: 0 speed violations",
    "empc_path_shorter_than_mpc": "paper: EMPC's path shorter than MPC's",
    "mpc_converges_in_about_4s": "paper (A): MPC converges in about 4 s (0.5 m settling "
                                 "time in [3.5, 4.5] s)",
    "empc_converges_faster_in_b": "paper (B): EMPC converges faster than MPC (0.5 m settling "
                                  "time, paired per start)",
    "backstepping_violates_bounds": "unsaturated backstepping exceeds the speed bounds",
    "literal_saturation_misses_target": "backstepping, §5.1's saturation read literally, "
                                        "misses the target",
}
PAPER_CLAIMS = ("empc_path_shorter_than_mpc", "mpc_converges_in_about_4s",
                "empc_converges_faster_in_b")
"""Claims of the paper itself: printed with a status (reproduced / not / mixed) per scenario."""
SCENARIO_CLAIMS = {"mpc_converges_in_about_4s": "A", "empc_converges_faster_in_b": "B"}
"""Claims the paper makes for one scenario only."""


def settling_time(errors: np.ndarray, times: np.ndarray, band: float) -> float | None:
    """First time after which every follower's error stays below ``band``.

    The env metric's definition (``envs.metrics``): the sample after the last one at or above
    ``band``; 0.0 if none is; ``None`` if the last sample is (never settled).  ``errors``:
    (steps, n) after each step, ``times``: (steps,) their times.
    """
    above = np.flatnonzero(np.asarray(errors).max(axis=1) >= band)
    if above.size == 0:
        return 0.0
    last = int(above[-1])
    if last == len(times) - 1:
        return None
    return float(times[last + 1])


def _episode(scenario: str, policy_name: str, seed: int, steps: int | None,
             jitter: float = 0.0) -> dict[str, Any]:
    """One seeded episode (initial positions jittered by ``jitter`` m) and its metrics."""
    overrides: dict[str, Any] = {"initial_position_jitter": jitter}
    if steps is not None:
        overrides["max_steps"] = steps
    if policy_name == "backstepping":
        env = bs.unbounded_env(scenario, **overrides)
    else:
        env = auv_marl.make_env(scenario, **overrides)
    registered, params = VARIANTS.get(policy_name, (policy_name, {}))
    policy = make_policy(registered, **params)
    errors, positions, speeds, times = [], [], [], []
    violations = 0

    def record(env: Any, infos: dict) -> None:
        nonlocal violations
        applied = np.concatenate(env.core_state.applied)
        violations += int(np.sum(np.any(np.abs(applied) > PAPER_BOUNDS + 1e-9, axis=1)))
        errors.append([infos[a]["formation_error"] for a in sorted(infos)])
        positions.append(core.positions(env.spec_core, env.core_state, np))
        speeds.append(applied)
        times.append(env.core_state.step * env.spec_core.dt)

    metrics = run_episode(env, policy, seed, hooks=[record])
    wall, policy_wall = metrics["wall_time_s"], metrics["policy_wall_time_s"]
    errors = np.asarray(errors)
    t = np.asarray(times)
    late = errors[t >= SETTLE_S]
    stats = policy.stats()
    solves = stats.get("ocp_solves", {a: 0 for a in env.spec_core.agent_names})
    return {
        "ocp_solves": solves,
        "failures": stats.get("failures", {}),
        "clearance_events": stats.get("clearance_events", {}),
        "triggers": stats.get("trigger_steps", {}),
        "wall_time_s": wall,
        "policy_wall_time_s": policy_wall,
        "env_wall_time_s": wall - policy_wall,
        "path_length": float(sum(metrics["path_length"].values())),
        "path_length_per_agent": metrics["path_length"],
        "formation_rmse": float(np.sqrt(np.mean(late**2))) if late.size else None,
        "convergence_time_s": metrics["convergence_time_s"],
        **{f"settling_{b:g}m_s": settling_time(errors, t, b) for b in SETTLING_BANDS_M},
        "min_obstacle_clearance": metrics["min_clearance"],
        "min_inter_vehicle_distance": metrics["min_inter_vehicle_distance"],
        "collisions": metrics["collisions"],
        "speed_violations": violations,
        "reached_target": bool(errors[-1].max() <= TARGET_TOL_M),
        "_series": {"t": t, "positions": np.asarray(positions), "speeds": np.asarray(speeds)},
    }


def _safe(run: dict, safe: float) -> bool:
    """0 collisions and clearance ≥ R_o (inf without obstacles)."""
    return run["collisions"] == 0 and run["min_obstacle_clearance"] >= safe


def _total(solves: dict) -> int:
    return int(sum(solves.values()))


def claim_holds(runs: dict[str, dict], safe: float = SAFE_DISTANCE,
                scenario: str | None = None) -> dict[str, bool]:
    """Each claim of ``CLAIMS`` on one start's runs (``runs[policy]``, one scenario).

    A claim needing a policy that was not run is left out, and so is a claim of
    ``SCENARIO_CLAIMS`` when ``scenario`` names another one (``None``: every claim).  The
    solve-count claim needs EMPC to have actually flown the formation
    (``empc_reaches_target`` is part of it), so a policy that solves nothing and does nothing
    fails it.  A convergence claim fails where a run never settled.
    """
    out: dict[str, bool] = {}
    e, m = runs.get("empc"), runs.get("mpc")
    if e is not None:
        out["empc_safe"] = _safe(e, safe)
        out["empc_reaches_target"] = e["reached_target"]
        out["empc_within_speed_bounds"] = e["speed_violations"] == 0
    if m is not None:
        out["mpc_safe"] = _safe(m, safe)
    if e is not None and m is not None:
        out["empc_solves_4x_fewer_ocps"] = bool(
            e["reached_target"] and _total(m["ocp_solves"]) >= SOLVE_RATIO
            * max(_total(e["ocp_solves"]), 1))
        if e["formation_rmse"] is not None and m["formation_rmse"] is not None:
            out["empc_rmse_within_10pct_of_mpc"] = (e["formation_rmse"]
                                                    <= RMSE_RATIO * m["formation_rmse"])
        out["empc_path_shorter_than_mpc"] = e["path_length"] < m["path_length"]
        e_conv, m_conv = e["convergence_time_s"], m["convergence_time_s"]
        out["empc_converges_faster_in_b"] = (e_conv is not None and m_conv is not None
                                             and e_conv < m_conv)
    if m is not None:
        conv = m["convergence_time_s"]
        out["mpc_converges_in_about_4s"] = (conv is not None
                                            and ABOUT_4_S[0] <= conv <= ABOUT_4_S[1])
    if "backstepping" in runs:
        out["backstepping_violates_bounds"] = runs["backstepping"]["speed_violations"] > 0
    if "backstepping_saturated_literal" in runs:
        out["literal_saturation_misses_target"] = \
            not runs["backstepping_saturated_literal"]["reached_target"]
    if scenario is not None:
        out = {k: v for k, v in out.items() if SCENARIO_CLAIMS.get(k, scenario) == scenario}
    return out


def _median(values: list) -> Any:
    """Median of numbers (``None`` if none); per-key medians of dicts of numbers."""
    first = values[0]
    if isinstance(first, dict):
        return {k: _median([v[k] for v in values]) for k in first}
    finite = [v for v in values if v is not None]
    if not finite or isinstance(first, (list, bool)):
        return None if not finite else first
    return float(np.median(finite))


def _figure(run: dict, figure: str) -> float | None:
    value = run[figure]
    if figure == "ocp_solves":
        return float(_total(value))
    if value is None or (isinstance(value, float) and math.isinf(value)):
        return None  # never settled / no obstacle in the scenario
    return float(value)


def reproduce(quick: bool = False, plots_dir: str | None = None, seed: int = 0,
              starts: PerturbedStarts | None = None) -> dict:
    """Run scenarios A and B with every policy from every start; ``quick``: 30 steps.

    Args:
        quick: shorten every run to 30 steps (and the random-field runs too).
        plots_dir: write trajectory / trigger plots of the first start there.
        seed: first seed of the default start set.
        starts: the perturbed starts (``None``: 10 starts from ``seed``, 2 when ``quick``).

    """
    if starts is None:
        starts = PerturbedStarts(n=2 if quick else 10, first_seed=seed)
    steps = 30 if quick else None
    result: dict[str, Any] = {"spread": {f: {} for f in FIGURES}, "rates": {},
                              "starts": {"n": starts.n, "jitter": starts.jitter,
                                         "seeds": list(starts.seeds)}}
    for extra in ("mpc_over_empc_ocp_solves", "mpc_over_empc_wall_time",
                  "mpc_over_empc_policy_time", "empc_path_excess_over_mpc_pct"):
        result["spread"][extra] = {}
    first_series = {}
    for label, scenario in SCENARIOS.items():
        per_start = {name: [_episode(scenario, name, s, steps, starts.jitter)
                            for s in starts.seeds] for name in POLICIES}
        first_series[label] = {name: runs[0]["_series"] | {"triggers": runs[0]["triggers"]}
                               for name, runs in per_start.items()}
        holds: dict[str, list[bool]] = {}
        for i in range(starts.n):
            for claim, ok in claim_holds({n: r[i] for n, r in per_start.items()},
                                         scenario=label).items():
                holds.setdefault(claim, []).append(ok)
        for claim, oks in holds.items():
            result["rates"].setdefault(claim, {})[label] = rate(oks)
        result[label] = {}
        for name, runs in per_start.items():
            summary = {key: _median([r[key] for r in runs]) for key in runs[0]
                       if key not in ("_series", "triggers")}
            summary["reached_target"] = rate([r["reached_target"] for r in runs])["holds"] \
                == starts.n
            result[label][name] = summary
            for figure in FIGURES:
                result["spread"][figure][f"{label}/{name}"] = spread(
                    [_figure(r, figure) for r in runs])
        e_runs, m_runs = per_start["empc"], per_start["mpc"]
        ratios = {
            "ocp_solves": [_total(m["ocp_solves"]) / max(_total(e["ocp_solves"]), 1)
                           for e, m in zip(e_runs, m_runs)],
            "wall_time": [m["wall_time_s"] / e["wall_time_s"] for e, m in zip(e_runs, m_runs)],
            "policy_time": [m["policy_wall_time_s"] / e["policy_wall_time_s"]
                            for e, m in zip(e_runs, m_runs)],
        }
        result[label]["empc"]["mpc_over_empc"] = {k: float(np.median(v))
                                                  for k, v in ratios.items()}
        for k, v in ratios.items():
            result["spread"][f"mpc_over_empc_{k}"][label] = spread(v)
        result["spread"]["empc_path_excess_over_mpc_pct"][label] = spread(
            [100.0 * (e["path_length"] / m["path_length"] - 1.0)
             for e, m in zip(e_runs, m_runs)])
    result["random_fields"] = random_fields_report(starts, steps)
    if plots_dir is not None:
        _plots(first_series, plots_dir)
    return result


# ---------------------------------------------------------------- random obstacle fields
FIELD_SCENARIO = "empc_obstacles"
FIELD_STEPS = 220
FIELD_KINDS = ("sphere",) * 3 + ("cylinder",) * 3
_LEADER_START = np.array([0.0, 0.0, 8.0])  # scenario B's leader line (empc_obstacles.yaml)
_LEADER_VELOCITY = np.array([0.8, 1.2, 0.7])


@functools.lru_cache(maxsize=1)
def _field_geometry() -> tuple[np.ndarray, np.ndarray]:
    """Scenario B's formation slots (world-frame offsets) and the followers' initial positions."""
    env = auv_marl.make_env(FIELD_SCENARIO, max_steps=1)
    heading = math.atan2(_LEADER_VELOCITY[1], _LEADER_VELOCITY[0])
    slots = np.asarray(env.spec_core.formation.offsets(0.0, heading))
    env.reset(seed=0)
    return slots, np.asarray(env.core_state.groups[0])[:, :3].copy()


def random_obstacle_field(seed: int, kinds: tuple = FIELD_KINDS,
                          t_range: tuple[float, float] = (3.0, 18.0),
                          spread_m: float = 1.5, leader_clear: float = 2.5,
                          start_clear: float = 3.0) -> list[dict]:
    """Random spheres / vertical cylinders on scenario B's formation slots (an obstacles list).

    Each obstacle is centred within ``spread_m`` (uniform per axis) of one follower's formation
    slot at a uniform time in ``t_range`` along B's leader line (0, 0, 8) + t (0.8, 1.2, 0.7)
    and heading, so a follower that held its slot would hit it; radii: spheres 1–2.5 m,
    cylinders 0.75–2 m with a half height of 3–8 m.  Drawn again until its surface is at least
    ``leader_clear`` from the leader's line (the leader does not avoid obstacles) and
    ``start_clear`` from the followers' initial positions.  A field of no config: the format of
    ``make_env(FIELD_SCENARIO, obstacles=...)``.
    """
    slots, initial = _field_geometry()
    line = _LEADER_START + np.linspace(0.0, 60.0, 601)[:, None] * _LEADER_VELOCITY
    rng = np.random.default_rng(seed)

    out: list[dict] = []
    for kind in kinds:
        for _ in range(10_000):
            t = rng.uniform(*t_range)
            centre = (_LEADER_START + t * _LEADER_VELOCITY + slots[rng.integers(len(slots))]
                      + rng.uniform(-spread_m, spread_m, 3))
            if kind == "sphere":
                item = {"type": "sphere", "center": centre.tolist(),
                        "radius": float(rng.uniform(1.0, 2.5))}
            else:
                half = float(rng.uniform(3.0, 8.0))
                item = {"type": "cylinder", "center_xy": centre[:2].tolist(),
                        "z_min": float(centre[2] - half), "z_max": float(centre[2] + half),
                        "radius": float(rng.uniform(0.75, 2.0))}
            field = make_obstacles([item])
            if (float(field.signed_distance(line).min()) >= leader_clear
                    and float(field.signed_distance(initial).min()) >= start_clear):
                out.append(item)
                break
        else:  # pragma: no cover - the constraints above leave ample room
            raise RuntimeError(f"random_obstacle_field({seed}): no admissible {kind}")
    return out


def run_random_field(field_seed: int, policy_name: str = "empc", steps: int = FIELD_STEPS,
                     substeps: int = 10, jitter: float = 0.0, obstacles: list | None = None,
                     **params: Any) -> dict[str, Any]:
    """One episode of scenario B on a random field; the clearance also between the samples.

    ``obstacles``: the field (``None``: ``random_obstacle_field(field_seed)``); the episode
    seed is ``field_seed``; ``params`` go to the policy.

    Besides the env's metrics (clearance at the samples), every step is re-integrated from
    the sampled state over ``substeps`` RK4 substeps with the applied input and the held
    disturbance (the plant's zero-order hold), and the clearance is taken on that fine grid
    too (``fine_min_clearance``); ``fine_grid_error`` is the largest distance between the
    re-integrated end of a step and the env's next state (RK4 over dt vs. over dt/substeps).
    """
    if obstacles is None:
        obstacles = random_obstacle_field(field_seed)
    env = auv_marl.make_env(FIELD_SCENARIO, obstacles=obstacles,
                            max_steps=steps, initial_position_jitter=jitter)
    policy = make_policy(policy_name, **params)
    env.reset(seed=field_seed)
    policy.reset(env, field_seed)
    spec = env.spec_core
    field, group = spec.obstacles, spec.groups[0]
    starts, inputs, disturbances, currents, ends = [], [], [], [], []
    while env.agents:
        before = env.core_state
        t = before.step * spec.dt
        env.step(policy.act(env.local_views()))
        starts.append(np.array(before.groups[0]))
        inputs.append(np.array(env.core_state.applied[0]))
        disturbances.append(np.zeros((group.count, group.model.disturbance_dim))
                            if group.disturbance is None
                            else core._rows(group.disturbance.value(t, np), group.count, np))
        currents.append(core._rows(before.current, group.count, np))
        ends.append(np.array(env.core_state.groups[0]))
    # every step at once: (steps · n, 4) states, substeps of dt / substeps
    x = np.concatenate(starts)
    args = [np.concatenate(a) for a in (inputs, disturbances, currents)]
    points = []
    for _ in range(substeps):
        x = integrate_model(group.model, x, spec.dt / substeps, 1, "rk4", *args,
                            env.episode_params[0], np)
        points.append(x[:, :3])
    fine = float(field.signed_distance(np.concatenate(points)).min())
    grid_error = float(np.abs(x[:, :3] - np.concatenate(ends)[:, :3]).max())
    metrics = env.episode_metrics()
    stats = policy.stats()
    return {
        "min_clearance": metrics["min_clearance"], "fine_min_clearance": fine,
        "fine_grid_error": grid_error, "collisions": metrics["collisions"],
        "final_formation_error": metrics["final_formation_error"],
        "ocp_solves": _total(stats.get("ocp_solves", {})),
        "failures": _total(stats.get("failures", {})),
        "clearance_events": _total(stats.get("clearance_events", {})),
    }


def random_fields_report(starts: PerturbedStarts, steps: int | None = None) -> dict:
    """EMPC and ``formation_pd`` on one random field per start seed (``run_random_field``)."""
    steps = FIELD_STEPS if steps is None else steps
    out: dict[str, Any] = {"fields": list(starts.seeds), "steps": steps, "spread": {},
                           "rates": {}}
    for name in ("empc", "formation_pd"):
        runs = [run_random_field(s, name, steps, jitter=starts.jitter) for s in starts.seeds]
        out["spread"][name] = {key: spread([float(r[key]) for r in runs])
                               for key in runs[0]}
        out["rates"][name] = {
            "safe_between_samples": rate([r["collisions"] == 0 and r["fine_min_clearance"]
                                          >= SAFE_DISTANCE for r in runs]),
            "reaches_formation": rate([r["final_formation_error"] <= TARGET_TOL_M
                                       for r in runs]),
        }
    return out


# ---------------------------------------------------------------- plots and report
def _plots(series: dict, plots_dir: str) -> None:
    import os

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(plots_dir, exist_ok=True)
    for label, per in series.items():
        fig = plt.figure(figsize=(14, 4))
        for i, name in enumerate(("empc", "mpc", "backstepping_saturated")):
            ax = fig.add_subplot(1, 4, i + 1, projection="3d")
            pos = per[name]["positions"]
            for k in range(pos.shape[1]):
                ax.plot(pos[:, k, 0], pos[:, k, 1], pos[:, k, 2])
            ax.set_title(f"{label}: {name}")
        ax = fig.add_subplot(1, 4, 4)
        for name in ("empc", "mpc"):
            for agent, steps in per[name]["triggers"].items():
                ax.plot(steps, [f"{name} {agent}"] * len(steps), "|")
        ax.set_xlabel("step")
        ax.set_title("trigger instants (first start)")
        fig.tight_layout()
        fig.savefig(os.path.join(plots_dir, f"empc_{label}.png"), dpi=90)
        plt.close(fig)


_ROWS = (("OCP solves (sum)", "ocp_solves", ".4g"), ("path m", "path_length", ".5g"),
         ("RMSE m (t >= 8 s)", "formation_rmse", ".3f"),
         ("conv s (0.5 m)", "convergence_time_s", ".3g"),
         *((f"settle s ({b:g} m)", f"settling_{b:g}m_s", ".3g") for b in SETTLING_BANDS_M),
         ("min obstacle m", "min_obstacle_clearance", ".4f"),
         ("min vehicle m", "min_inter_vehicle_distance", ".3f"),
         ("collisions", "collisions", ".3g"), ("speed violations", "speed_violations", ".3g"),
         ("wall s", "wall_time_s", ".3g"), ("policy s", "policy_wall_time_s", ".3g"))


def claim_status(holds: int, n: int) -> str:
    """A paper claim's status from its rate.

    Reproduced in ≥ 90 % of the starts, not reproduced in ≤ 10 %, mixed otherwise.
    """
    if holds >= 0.9 * n:
        return "reproduced"
    return "not reproduced" if holds <= 0.1 * n else "mixed"


def _paper_lines(result: dict, label: str) -> list[str]:
    """The paper's figures for scenario ``label`` ([EMPC] §5.1/§5.2) next to ours."""
    paper, sp = PAPER[label], result["spread"]

    def ours(policy: str) -> str:
        bands = [("0.5", "convergence_time_s"),
                 *((f"{b:g}", f"settling_{b:g}m_s") for b in SETTLING_BANDS_M)]
        return ", ".join(f"{b} m {format_spread(sp[key][f'{label}/{policy}'])}"
                         for b, key in bands)

    ratio = paper["mpc_run_s"] / paper["empc_run_s"]
    return [
        f"paper vs ours ([EMPC] {'§5.1' if label == 'A' else '§5.2'}):",
        f"  MPC/EMPC whole-run time: paper {ratio:.2f}x ({paper['mpc_run_s']:g} s / "
        f"{paper['empc_run_s']:g} s, MATLAB); ours wall "
        f"{format_spread(sp['mpc_over_empc_wall_time'][label])}x, policy "
        f"{format_spread(sp['mpc_over_empc_policy_time'][label])}x",
        f"  convergence: paper {paper['convergence']}; ours settling time [s] MPC "
        f"{ours('mpc')}; EMPC {ours('empc')}",
        f"  path: paper {paper['path']}; ours EMPC vs MPC "
        f"{format_spread(sp['empc_path_excess_over_mpc_pct'][label], '+.2f')} %",
    ]


def format_report(result: dict) -> str:
    """The report: per scenario each figure as median [min–max] (columns: policies), then rates.

    Below the figures: the MPC/EMPC ratios per scenario and the paper's figures next to ours
    (``PAPER``), every claim's rate (starts in which it holds; the paper's own claims with a
    status, ``claim_status``), and the random-field section.
    """
    n = result["starts"]["n"]
    lines = [f"{n} perturbed starts (seeds {result['starts']['seeds'][0]}–"
             f"{result['starts']['seeds'][-1]}, initial positions ± {result['starts']['jitter']:g}"
             " m); every cell: median [min–max]", ""]
    for label, scenario in SCENARIOS.items():
        per = result[label]
        names = list(per)
        lines.append(f"Scenario {label} ({scenario})")
        lines.append(f"{'figure':20s} " + " ".join(f"{nm[:26]:>26s}" for nm in names))
        for title, figure, fmt in _ROWS:
            cells = [format_spread(result["spread"][figure][f"{label}/{nm}"], fmt)
                     for nm in names]
            lines.append(f"{title:20s} " + " ".join(f"{c:>26s}" for c in cells))
        targets = [f"{nm}: {per[nm]['reached_target']}" for nm in names]
        lines.append("reached target in every start: " + ", ".join(targets))
        sp = result["spread"]
        lines.append(
            f"MPC/EMPC: OCP solves {format_spread(sp['mpc_over_empc_ocp_solves'][label])}x, "
            f"wall time {format_spread(sp['mpc_over_empc_wall_time'][label])}x, policy time "
            f"{format_spread(sp['mpc_over_empc_policy_time'][label])}x (machine-dependent); "
            f"EMPC path vs MPC "
            f"{format_spread(sp['empc_path_excess_over_mpc_pct'][label], '+.2f')} %")
        lines += _paper_lines(result, label)
        lines.append("")
    lines.append("Claims (starts in which the claim holds; the paper's claims with a status):")
    for claim, text in CLAIMS.items():
        per_label = result["rates"].get(claim, {})
        cells = (", ".join(
            f"{lb} {r['holds']}/{r['n']}"
            + (f" ({claim_status(r['holds'], r['n'])})" if claim in PAPER_CLAIMS else "")
            for lb, r in per_label.items()) or "not measured (runs too short)")
        lines.append(f"  {text}: {cells}")
    fields = result.get("random_fields")
    if fields:
        lines.append("")
        lines.append(f"Random obstacle fields on B's path ({len(fields['fields'])} fields, "
                     f"{fields['steps']} steps; clearance at the samples / on a fine grid "
                     "between them):")
        for name, figs in fields["spread"].items():
            rates = fields["rates"][name]
            lines.append(
                f"  {name:13s} min clearance {format_spread(figs['min_clearance'], '.4f')} / "
                f"{format_spread(figs['fine_min_clearance'], '.4f')} m, collisions "
                f"{format_spread(figs['collisions'])}, OCP solves "
                f"{format_spread(figs['ocp_solves'])}; safe between samples "
                f"{rates['safe_between_samples']['holds']}/{rates['safe_between_samples']['n']}"
                f", reaches formation {rates['reaches_formation']['holds']}/"
                f"{rates['reaches_formation']['n']}")
    return "\n".join(lines)
