"""CLF–CBF safety filter (SPEC §5): the QP solver, and "the filter turns a nominal that
collides in scenario B into one that does not" on a shortened run."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

import auv_marl
from auv_marl.baselines import cbf, go_to_goal  # noqa: F401  (registers the policies)
from auv_marl.baselines.policy import make_policy
from auv_marl.baselines.qp import solve_projection_qp
from auv_marl.cli import run_episode

GOALS = {"auv_1": [60.0, 33.0, -5.0], "auv_2": [60.0, 33.0, -5.0]}  # beyond the box of B
STEPS = 300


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


def test_qp_reports_infeasibility():
    result = solve_projection_qp(np.zeros(2), np.ones(2), np.array([[1.0, 0], [-1.0, 0]]),
                                 np.array([1.0, 0.0]))
    assert not result.feasible


@pytest.fixture(scope="module")
def runs():
    env = auv_marl.make_env("empc_obstacles")
    out = {}
    for label, policy in (
        ("nominal", make_policy("go_to_goal", goals=GOALS)),
        ("filtered", make_policy("clf_cbf", nominal="go_to_goal",
                                 nominal_params={"goals": GOALS})),
        ("zero_filtered", make_policy("clf_cbf", nominal="zero", use_clf=False)),
    ):
        record: dict = {}
        metrics = run_episode(env, policy, seed=0, steps=STEPS, record=record)
        metrics["final_positions"] = np.asarray(record["positions"][-1])
        out[label] = metrics
    return out


def test_nominal_collides_and_filter_does_not(runs):
    assert runs["nominal"]["collisions"] > 0 and runs["nominal"]["min_clearance"] < 0
    filtered = runs["filtered"]
    assert filtered["collisions"] == 0
    assert filtered["min_clearance"] >= 1.0 - 0.05  # d_o = safe_distance = R_o = 1 m
    assert filtered["min_inter_vehicle_distance"] >= 1.0
    assert filtered["policy_stats"]["filter_active_steps"] > 0


def test_filter_still_makes_progress_and_zero_does_not(runs):
    """Safety alone is trivial (a zero input is safe); the filtered nominal must also move on."""
    start = np.array([[1.0, 10.0, -7.0], [1.0, -7.0, -2.0]])
    goal = np.array([GOALS["auv_1"], GOALS["auv_2"]])

    def progress(label):
        final = runs[label]["final_positions"]
        return np.linalg.norm(start - goal, axis=1) - np.linalg.norm(final - goal, axis=1)

    assert np.all(progress("filtered") > 20.0)
    assert not np.all(progress("zero_filtered") > 20.0)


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
    """With the current env, formation_pd enters an obstacle of B within 12 s; filtered, not."""
    env = auv_marl.make_env("empc_obstacles")
    nominal = run_episode(env, make_policy("formation_pd"), seed=0, steps=120)
    filtered = run_episode(env, make_policy("clf_cbf", nominal="formation_pd"), seed=0, steps=120)
    assert nominal["collisions"] > 0
    assert filtered["collisions"] == 0 and filtered["min_clearance"] >= 0.95
    assert filtered["formation_rmse"] < 1.1 * nominal["formation_rmse"]
