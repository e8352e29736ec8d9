"""CLF–CBF safety filter ([LYAP-OPT]): the QP solver, and "the filter turns a nominal that
collides in scenario B into one that does not" on a shortened run, as a rate over 10
perturbed starts (seeds 0–9, initial positions jittered by 1e-6 m)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.optimize import minimize

import auv_marl
from auv_marl.baselines import cbf, go_to_goal  # noqa: F401  (registers the policies)
from auv_marl.baselines.policy import make_policy
from auv_marl.baselines.qp import solve_projection_qp
from auv_marl.evaluation.spread import PerturbedStarts, rate
from auv_marl.rollout import TrajectoryRecorder, run_episode

GOALS = {"auv_1": [60.0, 33.0, -5.0], "auv_2": [60.0, 33.0, -5.0]}  # beyond the box of B
STEPS = 240  # the nominal first enters an obstacle at step 212 (seed 0)


def _slsqp(x0, w, a, b):
    return minimize(lambda x: 0.5 * np.sum(w * (x - x0) ** 2), np.zeros(x0.size),
                    jac=lambda x: w * (x - x0), method="SLSQP",
                    constraints=[{"type": "ineq", "fun": lambda x: a @ x - b,
                                  "jac": lambda x: a}], options={"ftol": 1e-12})


def test_qp_matches_slsqp_on_random_problems():
    rng = np.random.default_rng(3)
    for _ in range(40):
        n, m = int(rng.integers(2, 6)), int(rng.integers(1, 12))
        w, x0 = rng.uniform(0.5, 5, n), 3 * rng.normal(size=n)
        a = rng.normal(size=(m, n))
        b = a @ rng.normal(size=n) - rng.uniform(0, 1, m)
        result = solve_projection_qp(x0, w, a, b)
        ref = _slsqp(x0, w, a, b)
        assert result.feasible
        np.testing.assert_allclose(result.x, ref.x, atol=1e-5)


def _kkt_brute_force(x0, w, a, b, lower, upper):
    """Reference: the minimiser is the projection onto the face of some linearly independent
    subset S of constraints whose multipliers are ≥ 0 and which is feasible (KKT, unique by
    strict convexity); no such S means the feasible set is empty."""
    normals = [*a, *np.eye(x0.size)[np.isfinite(lower)], *-np.eye(x0.size)[np.isfinite(upper)]]
    targets = [*b, *lower[np.isfinite(lower)], *-upper[np.isfinite(upper)]]
    normals, targets = np.array(normals).reshape(-1, x0.size), np.array(targets)
    for k in range(x0.size + 1):
        for subset in itertools.combinations(range(len(targets)), k):
            n_s = normals[list(subset)]
            if k and np.linalg.matrix_rank(n_s) < k:
                continue
            gram = (n_s / w) @ n_s.T
            lam = np.linalg.solve(gram, targets[list(subset)] - n_s @ x0) if k else np.zeros(0)
            x = x0 + (n_s.T @ lam) / w
            if np.all(lam >= -1e-9) and np.all(normals @ x - targets >= -1e-9):
                return x
    return None


@pytest.mark.parametrize("seed", range(4))
def test_qp_matches_brute_force_kkt_with_bounds(seed, random_projection_qp):
    """The list-based solver (general rows + box bounds, one-row closed form included) finds
    the exact KKT point, and reports infeasibility exactly when there is none."""
    rng = np.random.default_rng(100 + seed)
    n_infeasible = 0
    for _ in range(40):
        x0, w, a, b, lower, upper = random_projection_qp(rng, max_n=5, max_m=4)
        ref = _kkt_brute_force(x0, w, a, b, lower, upper)
        result = solve_projection_qp(x0, w, a, b, lower, upper)
        assert result.feasible == (ref is not None)
        if ref is None:
            n_infeasible += 1
            continue
        np.testing.assert_allclose(result.x, ref, atol=1e-7)
        assert np.all(a @ result.x - b >= -1e-7)
        assert np.all(result.x >= lower - 1e-9) and np.all(result.x <= upper + 1e-9)
        assert np.all(result.multipliers >= 0)
    assert 0 < n_infeasible < 40  # both kinds occur in every sample


def test_qp_matches_clarabel_on_filter_like_problems():
    """CLF row + CBF rows + speed bounds, as the filter builds them, against clarabel (cvxpy)."""
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(7)
    limit = np.array([2.0, 2.0, 2.0, np.inf])
    w = np.array([1.0, 1.0, 1.0, 1.0])
    for _ in range(25):
        m = int(rng.integers(1, 5))
        a = np.hstack([rng.normal(size=(m, 3)), np.zeros((m, 1))])
        a[-1, 3] = 1.0  # the CLF row carries the relaxation δ
        b = rng.normal(size=m) * 2
        b[-1] = 20 * abs(b[-1])  # a demanding CLF row, as far from the goal
        x0 = np.append(rng.uniform(-2, 2, 3), 0.0)
        result = solve_projection_qp(x0, w, a, b, -limit, limit)
        x = cp.Variable(4)
        problem = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(x - x0)),
                             [a @ x >= b, x[:3] <= 2, x[:3] >= -2])
        problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
        if problem.status == "infeasible":
            assert not result.feasible
            continue
        assert result.feasible
        np.testing.assert_allclose(result.x, x.value, atol=1e-5)


def test_qp_reports_infeasibility():
    result = solve_projection_qp(np.zeros(2), np.ones(2), np.array([[1.0, 0], [-1.0, 0]]),
                                 np.array([1.0, 0.0]))
    assert not result.feasible


STARTS = PerturbedStarts()  # 10 episode seeds, initial positions jittered by 1e-6 m
START = np.array([[1.0, 10.0, -7.0], [1.0, -7.0, -2.0]])  # scenario B's followers
GOAL = np.array([GOALS["auv_1"], GOALS["auv_2"]])


def _over_starts(policy_fn, steps):
    """One run of B per perturbed start: collisions, clearances, progress towards GOALS."""
    env = auv_marl.make_env("empc_obstacles", **STARTS.overrides())
    out = []
    for seed in STARTS.seeds:
        trajectory = TrajectoryRecorder(env)
        metrics = run_episode(env, policy_fn(), seed=seed, steps=steps, hooks=[trajectory])
        final = np.asarray(trajectory.data["positions"][-1])
        metrics["progress"] = (np.linalg.norm(START - GOAL, axis=1)
                               - np.linalg.norm(final - GOAL, axis=1))
        out.append(metrics)
    return out


@pytest.fixture(scope="module")
def runs():
    return {
        "nominal": _over_starts(lambda: make_policy("go_to_goal", goals=GOALS),
                                STEPS),
        "filtered": _over_starts(lambda: make_policy(
            "clf_cbf", nominal="go_to_goal", nominal_params={"goals": GOALS}), STEPS),
        "zero": _over_starts(lambda: make_policy("zero"), STEPS),
    }


def _safe(m):
    """Scenario B's safety claim: no collision, obstacle clearance ≥ d_o = R_o = 1 m (up to
    5 cm for what the one-step rows neglect: the disturbance, the yaw change within the step),
    vehicles ≥ the 1 m collision radius apart."""
    return (m["collisions"] == 0 and m["min_clearance"] >= 1.0 - 0.05
            and m["min_inter_vehicle_distance"] >= 1.0)


def test_nominal_collides_and_filter_does_not(runs):
    """Paired per start: the unfiltered nominal collides and the filtered one is safe, in
    ≥ 9 of 10 perturbed starts; the nominal alone (negative control) is safe in ≤ 1."""
    paired = rate([n["collisions"] > 0 and n["min_clearance"] < 0 and _safe(f)
                   and f["policy_stats"]["filter_active_steps"] > 0
                   for n, f in zip(runs["nominal"], runs["filtered"])])
    assert paired["holds"] >= 9, paired
    assert rate([_safe(m) for m in runs["nominal"]])["holds"] <= 1


def test_filter_still_makes_progress_and_zero_does_not(runs):
    """Safety alone is trivial (a zero input is safe); the filtered nominal must also move on:
    each follower ≥ 20 m closer to its goal in ≥ 9 of 10 starts, the zero policy in ≤ 1."""
    filtered = rate([np.all(m["progress"] > 20.0) for m in runs["filtered"]])
    zero = rate([np.all(m["progress"] > 20.0) for m in runs["zero"]])
    assert filtered["holds"] >= 9, filtered
    assert zero["holds"] <= 1, zero


def test_infeasible_qp_is_reported_and_handled():
    env = auv_marl.make_env("empc_obstacles")
    env.reset(seed=0)
    policy = make_policy("clf_cbf", nominal="formation_pd", vehicle_clearance=30.0,
                         neighbor_range=100.0)  # every neighbour is "too close"
    policy.reset(env, 0)
    actions = policy.act(env.local_views())
    stats = policy.stats()
    assert stats["infeasible_steps"] > 0
    step, agent, sigma = stats["infeasible_events"][0]
    assert step == 0 and agent in actions and sigma > 0
    assert all(np.all(np.abs(a) <= 1.0) for a in actions.values())


def test_unsupported_model_raises_at_reset():
    env = auv_marl.make_env("pt_adrc_spiral_dive", max_steps=5)
    with pytest.raises(ValueError, match="kinematic_auv"):
        make_policy("clf_cbf").reset(env, 0)


def test_filter_makes_formation_pd_safe_in_b():
    """formation_pd enters an obstacle of B within 12 s, filtered it does not, at ≤ 10 % more
    formation RMSE: paired per start, in ≥ 9 of 10 perturbed starts."""
    nominal = _over_starts(lambda: make_policy("formation_pd"), 120)
    filtered = _over_starts(lambda: make_policy("clf_cbf", nominal="formation_pd"), 120)
    paired = rate([n["collisions"] > 0 and f["collisions"] == 0 and f["min_clearance"] >= 0.95
                   and f["formation_rmse"] < 1.1 * n["formation_rmse"]
                   for n, f in zip(nominal, filtered)])
    assert paired["holds"] >= 9, paired
    assert rate([n["collisions"] == 0 for n in nominal])["holds"] <= 1  # negative control
