"""Reproduction of the LYAP-OPT toolbox ([LYAP-OPT]): CLF–CBF filter, backstepping, CPF.

Source: the LYAP-OPT talk, slides "Stabilization and Safety using QPs", "Lyapunov based
trajectory tracking of an underactuated vehicle" (after Aguiar & Hespanha, IEEE TAC 2007),
"Cooperative Path Following" and "Logic/event-based communications".

``reproduce()`` runs every case from each of the perturbed starts
(``evaluation.spread.PerturbedStarts``: episode seeds, initial positions jittered) and returns

* ``{"clf_cbf": {run: metrics}, "path_following": {run: metrics}, "lyapunov": {case:
  metrics}}``: per run the median over the starts of each figure (the earlier one-run keys);
* ``"spread"``: ``spread[figure][run]`` = median, min, max over the starts;
* ``"claims"``: the rate (starts in which it holds) of each headline claim (``claims``).

``format_report`` prints one table per part, every cell median [min–max], then the claims.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

import auv_marl
from auv_marl.baselines import (  # noqa: F401
    cbf,
    go_to_goal,
    lyapunov,
    path_following,
    point_stabilization,
)
from auv_marl.baselines.policy import make_policy
from auv_marl.envs import core
from auv_marl.evaluation.spread import PerturbedStarts, format_spread, rate, spread
from auv_marl.rollout import run_episode

GOALS = {"auv_1": [60.0, 33.0, -5.0], "auv_2": [60.0, 33.0, -5.0]}
"""Shared rendezvous beyond the box of scenario B (the straight lines cross the box)."""

OBSTACLE_CLEARANCE = 1.0
"""[m] d_o of scenario B (``baseline.safe_distance`` = obstacle radius margin R_o)."""
VEHICLE_CLEARANCE = 1.0
"""[m] collision radius of scenario B (vehicle–vehicle)."""
GOAL_PROGRESS = 20.0
"""[m] distance each follower must gain towards its goal: safety alone is trivial (zero is
safe), the filtered nominal must also move on."""
GOAL_RADIUS = 1.5
"""[m] "goal reached": both followers end within this distance of the shared goal (they share
it and the vehicle CBF keeps them d_v = 1.2 m apart, so at best one sits on it)."""
PINNED_TOLERANCE = 0.05
"""Relative tolerance of ‖e‖ = ‖δ‖ for the vehicle pinned to the leader (nominal plant)."""
PROPORTIONALITY = 1.25
"""Largest max/min ratio of (team mean ‖e‖)/‖δ‖ over ``PROPORTIONAL_DELTAS`` that counts as
∝ ‖δ‖."""
PROPORTIONAL_DELTAS = (0.5, 1.0, 2.0)
"""[m] δ of the proportionality claim: the three followers not pinned to the leader keep a
residual ‖e_δ‖ ≈ 0.25 m that does not depend on δ (it comes from their leader estimates over
the chain graph), which dominates the team mean at δ = 0.2 m."""


def _cbf_cases() -> dict[str, tuple[str, dict]]:
    """Run label → (policy name, parameters) in scenario B."""
    return {
        "go_to_goal": ("go_to_goal", {"goals": GOALS}),
        "clf_cbf(go_to_goal)": ("clf_cbf", {"nominal": "go_to_goal",
                                            "nominal_params": {"goals": GOALS}}),
        "formation_pd": ("formation_pd", {}),
        "clf_cbf(formation_pd)": ("clf_cbf", {"nominal": "formation_pd"}),
    }


def cbf_run(policy_name: str, params: dict, seed: int, jitter: float,
            steps: int | None = None) -> dict[str, Any]:
    """One run of scenario B (``empc_obstacles``) from a perturbed start; the CBF figures.

    ``goal_progress``: min over followers of (initial − final) distance to ``GOALS``;
    ``final_goal_distance``: max over followers of the final distance.
    """
    env = auv_marl.make_env("empc_obstacles", initial_position_jitter=jitter)
    env.reset(seed=seed)
    start = np.asarray(core.positions(env.spec_core, env.core_state, np))
    m = run_episode(env, make_policy(policy_name, **params), seed=seed, steps=steps)
    goal = np.array([GOALS[a] for a in env.possible_agents])
    final = np.asarray(core.positions(env.spec_core, env.core_state, np))
    st = m["policy_stats"]
    return {
        "collisions": m["collisions"], "min_obstacle_clearance": m["min_clearance"],
        "min_inter_vehicle_distance": m["min_inter_vehicle_distance"],
        "formation_rmse": m["formation_rmse"],
        "goal_progress": float(np.min(np.linalg.norm(start - goal, axis=1)
                                      - np.linalg.norm(final - goal, axis=1))),
        "final_goal_distance": float(np.max(np.linalg.norm(final - goal, axis=1))),
        "qp_median_us": st.get("qp_time_median_us"), "qp_p95_us": st.get("qp_time_p95_us"),
        "filter_active_steps": st.get("filter_active_steps"),
        "infeasible_steps": st.get("infeasible_steps"),
    }


PF_CASES = {
    "periodic(1)": {"periodic": 1}, "periodic(10)": {"periodic": 10},
    "event(0.05)": {"threshold": 0.05}, "event(0.1)": {"threshold": 0.1},
    "event(0.3)": {"threshold": 0.3},
    "uncoordinated": {"periodic": 1, "k_coord": 0.0, "k_wait": 0.0},
}
"""Cooperative path following runs; ``uncoordinated`` (k_coord = k_wait = 0) is the control."""


def pf_run(params: dict, seed: int, jitter: float, steps: int | None = None) -> dict[str, Any]:
    """One ``coop_path_following`` run from a perturbed start; messages and errors."""
    env = auv_marl.make_env("coop_path_following", initial_position_jitter=jitter)
    policy = make_policy("coop_path_following", **params)
    m = run_episode(env, policy, seed=seed, steps=steps)
    st = policy.stats()
    return {"messages": st["messages"],
            "coordination_rms_after_20s": st["coordination_rms_after_transient"],
            "final_coordination_error": st["final_coordination_error"],
            "final_formation_error": m["final_formation_error"]}


LYAP_DELTAS = {False: (0.2, 0.5, 1.0, 2.0), True: (0.2, 1.0)}
"""δ sweep per plant (disturbed: PT-ADRC's disturbance on)."""


def lyap_case(disturbed: bool, delta: float) -> str:
    """Row label of a δ sweep point."""
    return f"{'PT-ADRC disturbance' if disturbed else 'nominal plant'}, |delta|={delta:.2f}"


def lyap_run(disturbed: bool, delta: float, seed: int, jitter: float,
             steps: int) -> dict[str, Any]:
    """δ sweep point: the tracked point δ ahead converges, so the vehicle's error → ‖δ‖."""
    scenario = auv_marl.load_scenario("pt_adrc_spiral_dive")
    if not disturbed:
        team = tuple(dataclasses.replace(g, disturbance=None) for g in scenario.team)
        scenario = dataclasses.replace(scenario, team=team)
    env = auv_marl.make_env(scenario, max_steps=steps, initial_position_jitter=jitter)
    policy = make_policy("lyapunov_backstepping", delta=(delta, 0.0, 0.0))
    m = run_episode(env, policy, seed=seed)
    st = policy.stats()
    final = st["final_tracking_error"]
    return {
        "final_error_auv_1": final["auv_1"],
        "final_error_mean": float(np.mean(list(final.values()))),
        "mean_error_last_half": st["mean_tracking_error_tail"],
        "point_error_last_half": st["mean_point_error_tail"],
        "final_formation_error_true_max": m["final_formation_error"],
        "ball_radius_delta": delta,
        "numerical_failure": m["numerical_failure"],
    }


POINT_TOLERANCE_M = 0.01
"""Point stabilization converged: final position error below 1 cm."""
V_INCREASE_TOLERANCE = 1e-9
"""Largest allowed one-step increase of V, relative to V at the start (RK4 rounding)."""


def ps_run(policy_name: str, seed: int, jitter: float, steps: int | None = None) -> dict:
    """One ``point_stabilization_auv5`` run: final pose error and the Lyapunov function V.

    V = ½(νᵀMν + eᵀK_P e) with the nominal M and the point_stabilization K_P, for the
    ``zero`` control too (the same V, so the two runs are measured alike).
    """
    env = auv_marl.make_env("point_stabilization_auv5", initial_position_jitter=jitter)
    gains = point_stabilization.PointStabilization().k_p
    mass = np.asarray(env.spec_core.groups[0].params_nominal.mass_diagonal, float)
    target = np.array([*env.scenario.leader.reference["start"], 0.0, 0.0])
    values: list[float] = []

    def record(env: Any, infos: dict) -> None:
        state = env.core_state.groups[0][0]
        values.append(point_stabilization.lyapunov_value(state, target, gains, mass))

    env.reset(seed=seed)
    start = point_stabilization.lyapunov_value(env.core_state.groups[0][0], target, gains, mass)
    m = run_episode(env, make_policy(policy_name), seed=seed, steps=steps, hooks=[record])
    increases = np.diff(np.concatenate([[start], values]))
    final = env.core_state.groups[0][0]
    return {"final_position_error": float(np.linalg.norm(final[:3] - target[:3])),
            "final_heading_error": float(abs(point_stabilization.pose_error(
                final[:5], target)[4])),
            "largest_V_increase_rel": float(max(increases.max(), 0.0) / start),
            "V_final_rel": float(values[-1] / start),
            "saturated_fraction": m["saturated_fraction"],
            "numerical_failure": m["numerical_failure"]}


PS_CASES = ("point_stabilization", "zero")

ECONOMIC_WEIGHTS = {"mpc": {}, "economic mpc (w_e 5, k_c 10)": {"energy": 5.0,
                                                                 "energy_kc": 10.0}}
"""Economic MPC runs: MPC on scenario A without and with the energy term of the OCP."""


def economic_run(weights: dict, seed: int, jitter: float, steps: int | None = None) -> dict:
    """One MPC run of ``empc_obstacle_free`` with OCP ``weights``; effort and accuracy."""
    env = auv_marl.make_env("empc_obstacle_free", initial_position_jitter=jitter)
    m = run_episode(env, make_policy("mpc", weights=weights), seed=seed, steps=steps)
    return {"control_effort": m["control_effort"],
            "path_length": float(sum(m["path_length"].values())),
            "formation_rmse": m["formation_rmse"],
            "final_formation_error": m["final_formation_error"]}


def claims(per_start: dict[str, dict[str, list[dict]]]) -> dict[str, dict]:
    """Claim rates over the starts (``spread.rate``); paired per start where runs are compared.

    * ``filter_removes_collisions(N)``: in the same start the nominal N collides and
      clf_cbf(N) does not (N = go_to_goal, formation_pd);
    * ``filtered_clearances``: both filtered runs keep obstacle clearance ≥ d_o and vehicle
      distance ≥ the collision radius; ``no_infeasible_qp``: no QP of either needed the slack;
    * ``filtered_goal_progress``: clf_cbf(go_to_goal) brings each follower ≥ ``GOAL_PROGRESS``
      closer to its goal; ``filtered_reaches_goal``: both end within ``GOAL_RADIUS`` of it;
    * ``event_coordinates`` / ``periodic_coordinates``: coordination RMS after 20 s below
      0.15 (event(0.1), about the trigger threshold) / 0.05 (periodic(1));
      ``event_saves_messages``: event(0.1) sends < 20 % of periodic(1)'s messages;
      ``uncoordinated_apart``: without coordination the RMS stays > 1;
    * ``pinned_error_is_delta``: on the nominal plant the pinned vehicle ends at ‖δ‖ (within
      ``PINNED_TOLERANCE``) for every δ; ``error_proportional_to_delta``: over
      ``PROPORTIONAL_DELTAS`` the team mean grows with δ and (mean/δ) varies by a factor
      below ``PROPORTIONALITY``; ``no_numerical_failure``;
    * ``point_stabilization_converges``: the final position error is below
      ``POINT_TOLERANCE_M``; ``lyapunov_nonincreasing``: V never grows by more than
      ``V_INCREASE_TOLERANCE`` · V(0) in a step; ``zero_input_stays_away``: the zero control
      ends farther than 1 m from the target (the claim depends on the law);
    * ``economic_term_saves_effort`` / ``economic_term_costs_accuracy``: in the same start,
      MPC with the energy term uses less control effort / ends with a larger formation error
      than without it (the economic trade-off).
    """
    c, p, ly = per_start["clf_cbf"], per_start["path_following"], per_start["lyapunov"]
    n = len(next(iter(c.values())))
    filtered = ("clf_cbf(go_to_goal)", "clf_cbf(formation_pd)")

    def le(value: Any, bound: float) -> bool:
        return value is not None and value < bound

    out = {}
    for nominal in ("go_to_goal", "formation_pd"):
        out[f"filter_removes_collisions({nominal})"] = rate([
            c[nominal][i]["collisions"] > 0 and c[f"clf_cbf({nominal})"][i]["collisions"] == 0
            for i in range(n)])
    out["filtered_clearances"] = rate([all(
        c[f][i]["min_obstacle_clearance"] >= OBSTACLE_CLEARANCE
        and c[f][i]["min_inter_vehicle_distance"] >= VEHICLE_CLEARANCE for f in filtered)
        for i in range(n)])
    out["no_infeasible_qp"] = rate([all(c[f][i]["infeasible_steps"] == 0 for f in filtered)
                                    for i in range(n)])
    out["filtered_goal_progress"] = rate([r["goal_progress"] >= GOAL_PROGRESS
                                          for r in c["clf_cbf(go_to_goal)"]])
    out["filtered_reaches_goal"] = rate([r["final_goal_distance"] <= GOAL_RADIUS
                                         for r in c["clf_cbf(go_to_goal)"]])
    out["event_coordinates"] = rate([le(r["coordination_rms_after_20s"], 0.15)
                                     for r in p["event(0.1)"]])
    out["periodic_coordinates"] = rate([le(r["coordination_rms_after_20s"], 0.05)
                                        for r in p["periodic(1)"]])
    out["event_saves_messages"] = rate([
        p["event(0.1)"][i]["messages"] < 0.2 * p["periodic(1)"][i]["messages"]
        for i in range(n)])
    out["uncoordinated_apart"] = rate([r["coordination_rms_after_20s"] is not None
                                       and r["coordination_rms_after_20s"] > 1.0
                                       for r in p["uncoordinated"]])
    nominal = list(LYAP_DELTAS[False])
    out["pinned_error_is_delta"] = rate([all(
        abs(ly[lyap_case(False, d)][i]["final_error_auv_1"] - d) <= PINNED_TOLERANCE * d
        for d in nominal) for i in range(n)])

    def proportional(i: int) -> bool:
        means = np.array([ly[lyap_case(False, d)][i]["final_error_mean"]
                          for d in PROPORTIONAL_DELTAS])
        ratios = means / np.array(PROPORTIONAL_DELTAS)
        return bool(np.all(np.diff(means) > 0) and ratios.max() / ratios.min() < PROPORTIONALITY)

    out["error_proportional_to_delta"] = rate([proportional(i) for i in range(n)])
    out["no_numerical_failure"] = rate([all(runs[i]["numerical_failure"] == ""
                                            for runs in ly.values()) for i in range(n)])
    ps = per_start["point_stabilization"]
    out["point_stabilization_converges"] = rate([
        r["final_position_error"] < POINT_TOLERANCE_M for r in ps["point_stabilization"]])
    out["lyapunov_nonincreasing"] = rate([
        r["largest_V_increase_rel"] <= V_INCREASE_TOLERANCE for r in ps["point_stabilization"]])
    out["zero_input_stays_away"] = rate([r["final_position_error"] > 1.0 for r in ps["zero"]])
    econ = list(per_start["economic_mpc"].values())
    out["economic_term_saves_effort"] = rate([
        e["control_effort"] < m["control_effort"] for m, e in zip(econ[0], econ[1])])
    out["economic_term_costs_accuracy"] = rate([
        e["final_formation_error"] > m["final_formation_error"]
        for m, e in zip(econ[0], econ[1])])
    return out


def reproduce(quick: bool = False, plots_dir: str | None = None, seed: int = 0,
              starts: PerturbedStarts | None = None) -> dict:
    """Run the three LYAP-OPT demonstrations over perturbed starts (no plots are made).

    ``starts``: ``evaluation.spread.PerturbedStarts`` (default 10 starts from ``seed``, 2 with
    ``quick``). ``quick`` shortens the runs (B 120 steps, CPF 150, backstepping 100), so the
    claims that need the full horizon (coordination after 20 s, the δ ball) fail there.
    """
    del plots_dir
    if starts is None:
        starts = PerturbedStarts(n=2, first_seed=seed) if quick else PerturbedStarts(
            first_seed=seed)
    seeds, jitter = list(starts.seeds), starts.jitter
    lyap_steps = 100 if quick else 1500
    per_start = {
        "clf_cbf": {label: [cbf_run(name, params, s, jitter, 120 if quick else None)
                            for s in seeds]
                    for label, (name, params) in _cbf_cases().items()},
        "path_following": {label: [pf_run(params, s, jitter, 150 if quick else None)
                                   for s in seeds] for label, params in PF_CASES.items()},
        "lyapunov": {lyap_case(disturbed, d): [lyap_run(disturbed, d, s, jitter, lyap_steps)
                                               for s in seeds]
                     for disturbed, deltas in LYAP_DELTAS.items() for d in deltas},
        "point_stabilization": {name: [ps_run(name, s, jitter, 300 if quick else None)
                                       for s in seeds] for name in PS_CASES},
        "economic_mpc": {label: [economic_run(weights, s, jitter, 80 if quick else None)
                                 for s in seeds] for label, weights in ECONOMIC_WEIGHTS.items()},
    }
    return summarize(per_start, starts)


def summarize(per_start: dict[str, dict[str, list[dict]]], starts: Any) -> dict:
    """The result of ``reproduce`` from the runs (part → run label → one record per start)."""
    result: dict[str, Any] = {"starts": {"n": starts.n, "jitter": starts.jitter,
                                         "seeds": list(starts.seeds)}, "spread": {}}
    for part, cases in per_start.items():
        result[part] = {}
        for label, records in cases.items():
            row = {}
            for key in records[0]:
                if key == "numerical_failure":
                    row[key] = sorted({r[key] for r in records})
                    continue
                entry = spread(r[key] for r in records)
                result["spread"].setdefault(key, {})[label] = entry
                row[key] = entry["median"]
            result[part][label] = row
    result["claims"] = claims(per_start)
    return result


_SHOWN = {
    "clf_cbf": ("collisions", "min_obstacle_clearance", "min_inter_vehicle_distance",
                "formation_rmse", "goal_progress", "final_goal_distance", "qp_median_us",
                "qp_p95_us",
                "filter_active_steps", "infeasible_steps"),
    "path_following": ("messages", "coordination_rms_after_20s", "final_coordination_error",
                       "final_formation_error"),
    "lyapunov": ("final_error_auv_1", "final_error_mean", "mean_error_last_half",
                 "point_error_last_half", "final_formation_error_true_max"),
    "point_stabilization": ("final_position_error", "final_heading_error",
                            "largest_V_increase_rel", "V_final_rel", "saturated_fraction"),
    "economic_mpc": ("control_effort", "path_length", "formation_rmse",
                     "final_formation_error"),
}


def _table(title: str, rows: dict[str, dict], keys: tuple[str, ...], table: dict) -> str:
    lines = [title, " | ".join(["run", *keys])]
    for label in rows:
        cells = []
        for key in keys:
            entry = table.get(key, {}).get(label)
            if entry is None or entry["median"] is None:
                cells.append("-")
            elif entry["min"] == entry["max"]:
                cells.append(f"{entry['median']:.4g}")
            else:
                cells.append(format_spread(entry, ".4g"))
        lines.append(" | ".join([label, *cells]))
    return "\n".join(lines)


def format_report(result: dict) -> str:
    """The three tables (cells: median [min–max] over the starts, one value if all equal)."""
    st = result["starts"]
    head = (f"{st['n']} perturbed starts (seeds {st['seeds'][0]}–{st['seeds'][-1]}, initial "
            f"positions +-{st['jitter']:g} m); cells: median [min–max] over the starts")
    claims_text = ["claims (starts in which the claim holds):"] + [
        f"  {name:42s} {r['holds']} of {r['n']}" for name, r in result["claims"].items()]
    return "\n\n".join([
        head,
        _table("CLF-CBF filter, scenario B (empc_obstacles)", result["clf_cbf"],
               _SHOWN["clf_cbf"], result["spread"]),
        _table("Cooperative path following (coop_path_following)", result["path_following"],
               _SHOWN["path_following"], result["spread"]),
        _table("Lyapunov backstepping, pt_adrc_spiral_dive", result["lyapunov"],
               _SHOWN["lyapunov"], result["spread"]),
        _table("Point stabilization, point_stabilization_auv5 (errors [m, rad], V relative "
               "to V(0))", result["point_stabilization"], _SHOWN["point_stabilization"],
               result["spread"]),
        _table("Economic MPC, empc_obstacle_free (effort: mean of the squared normalized "
               "inputs; lengths and errors [m])", result["economic_mpc"],
               _SHOWN["economic_mpc"], result["spread"]),
        "\n".join(claims_text),
    ])
