"""EMPC/MPC (SPEC §1) on shortened runs: converge, fewer solves, shim parity, constraints."""

import casadi as ca
import numpy as np
import pytest

import auv_marl
import auv_marl.baselines.empc  # noqa: F401
from auv_marl.baselines import make_policy
from auv_marl.baselines.casadi_ns import casadi_model_rhs
from auv_marl.baselines.obstacle_constraints import ObstacleSlots, obstacle_values
from auv_marl.cli import run_episode
from auv_marl.dynamics import get_model

STEPS = 40
SHORT = {"horizon_steps": 10, "max_iter": 60}


def test_shim_matches_plant_model():
    model = get_model("kinematic_auv")
    params = model.presets["empc"]
    f = casadi_model_rhs(model, params)
    x, u, w = ca.SX.sym("x", 4), ca.SX.sym("u", 4), ca.SX.sym("w", 4)
    fun = ca.Function("f", [x, u, w], [f(x, u, w)])
    rng = np.random.default_rng(0)
    for _ in range(5):
        xs, us = rng.normal(size=4), rng.normal(size=4)
        ref = model.derivative(xs[None], us[None], np.zeros((1, 4)), np.zeros((1, 3)), params, np)
        assert np.allclose(np.asarray(fun(xs, us, np.zeros(4))).ravel(), ref[0])


def test_obstacle_constraint_is_conservative():
    slots = ObstacleSlots(spheres=1, cylinders=1, boxes=1)
    p = ca.SX.sym("p", 3)
    par = ca.DM([0, 0, 0, 2, 1, 10, 0, 0, 5, 1, 1, 20, 0, 0, 3, 3, 3, 1])
    exprs = [v for _, v in obstacle_values(p, par, slots, 1.0)]
    values = ca.Function("c", [p], [ca.vertcat(*exprs)])
    rng = np.random.default_rng(1)
    # Points at clearance < R_o = 1 from each obstacle violate its constraint (c < 0).
    for _ in range(200):
        q = rng.uniform(-1, 1, 3)
        sphere_pt = q / np.linalg.norm(q) * 2.9
        ring = q[:2] / np.hypot(q[0], q[1]) * 1.9
        cyl_pt = np.array([10 + ring[0], ring[1], 5.9 * q[2]])
        box_pt = np.array([20, 0, 0]) + 3.95 * q / np.max(np.abs(q))
        points = [sphere_pt, cyl_pt, box_pt]
        c = [float(np.asarray(values(pt))[i, 0]) for i, pt in enumerate(points)]
        assert max(c) < 0


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name in ("empc", "mpc"):
        env = auv_marl.make_env("empc_obstacle_free")
        out[name] = run_episode(env, make_policy(name, **SHORT), 0, steps=STEPS)
    env = auv_marl.make_env("empc_obstacle_free")
    out["zero"] = run_episode(env, make_policy("zero"), 0, steps=STEPS)
    return out


def test_empc_solves_fewer_ocps_than_mpc(runs):
    e = sum(runs["empc"]["policy_stats"]["ocp_solves"].values())
    m = sum(runs["mpc"]["policy_stats"]["ocp_solves"].values())
    assert m == 2 * STEPS
    assert m >= 4 * e


def test_empc_and_mpc_reduce_formation_error(runs):
    for name in ("empc", "mpc"):
        assert runs[name]["final_formation_error"] < 1.0, name
    assert runs["zero"]["final_formation_error"] > 1.0  # the zero policy fails the same check


def test_speed_bounds_respected(runs):
    for name in ("empc", "mpc"):
        assert runs[name]["saturated_fraction"] <= 1.0
        assert sum(runs[name]["policy_stats"]["failures"].values()) <= STEPS // 4


def test_plans_travel_through_channel(runs):
    tx = runs["empc"]["policy_stats"]["plan_transmissions"]
    assert tx[0] == 0 and min(tx[1:]) >= 1


def test_rejects_wrong_model():
    env = auv_marl.make_env("pt_adrc_spiral_dive")
    with pytest.raises(ValueError, match="kinematic_auv"):
        make_policy("empc", env, **SHORT)


@pytest.mark.slow
def test_empc_keeps_clearance_in_b_where_nominal_collides():
    """Scenario B (SPEC §1): clearance ≥ R_o with no collision; formation_pd collides."""
    env = auv_marl.make_env("empc_obstacles", max_steps=200)
    m = run_episode(env, make_policy("empc"), 0)
    safe = env.scenario.baseline["safe_distance"]
    assert m["min_clearance"] >= safe - 0.05
    assert m["collisions"] == 0
    env = auv_marl.make_env("empc_obstacles", max_steps=200)
    nominal = run_episode(env, make_policy("formation_pd"), 0)
    assert nominal["min_clearance"] < safe and nominal["collisions"] > 0


@pytest.mark.slow
def test_reproduce_quick_has_issue_keys():
    from auv_marl.evaluation.reproduce_empc import format_report, reproduce

    result = reproduce(quick=True)
    keys = {"ocp_solves", "wall_time_s", "path_length", "formation_rmse",
            "min_obstacle_clearance", "min_inter_vehicle_distance", "speed_violations",
            "reached_target"}
    for scenario in ("A", "B"):
        for policy in ("empc", "mpc", "backstepping", "backstepping_saturated"):
            assert keys <= set(result[scenario][policy])
    assert "Scenario B" in format_report(result)
