"""EMPC/MPC (SPEC §1) on shortened runs: converge, fewer solves, shim parity, constraints,
the stage-structured OCP (fatrop = IPOPT), dual mode, the failure fallback and its pre-checks,
and the plan channel (``messaging.PolicyChannel``) against the plain channel transition."""

import dataclasses
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

import auv_marl
import auv_marl.baselines.empc  # noqa: F401
from auv_marl.baselines import make_policy, messaging
from auv_marl.baselines.casadi_ns import BufferedFunction, casadi_model_rhs
from auv_marl.baselines.empc_assumed import (
    TerminalRollout,
    compatibility_conflicts,
    terminal_control,
)
from auv_marl.baselines.empc_ocp import FollowerOCP, OCPLayout, OCPWeights
from auv_marl.baselines.messaging import PolicyChannel
from auv_marl.baselines.obstacle_constraints import (
    ObstacleParams,
    ObstacleSlots,
    RangeMonitor,
    bounding_boxes,
    obstacle_conflicts,
    obstacle_params,
    obstacle_values,
    slots_for,
)
from auv_marl.cli import run_episode
from auv_marl.comm import ChannelSpec, channel_step, init_channel_state, sample_channel_noise
from auv_marl.comm.delay import FixedDelay, NoDelay
from auv_marl.comm.graph import Graph
from auv_marl.comm.loss import BernoulliLoss, NoLoss
from auv_marl.dynamics import get_model
from auv_marl.world.obstacles import make_obstacles

STEPS = 40
SHORT = {"horizon_steps": 10, "max_iter": 60}
SETTLE_STEPS = 80  # t ≥ 8 s: "after convergence" (evaluation/reproduce_empc.SETTLE_S)


def _small_ocp(solver, n=6, field=None):
    """A small OCP instance; ``field``: an ObstacleField whose obstacles get slots (active)."""
    model = get_model("kinematic_auv")
    slots = ObstacleSlots() if field is None else slots_for(field)
    layout = OCPLayout(n=n, dt=0.1, n_neighbors=1, slots=slots)
    ocp = FollowerOCP(model, model.presets["empc"], layout, np.array([2.0, 2.0, 2.0, 1.0]), 1.0,
                      OCPWeights(), solver=solver, tol=1e-6)
    m = np.arange(n + 1)[:, None] * 0.1
    p_des = np.array([1.0, 0.5, 0.2]) + np.array([1.0, 1.0, 0.5]) * m
    values = {
        "x0": np.array([0.0, 0.0, 0.0, 0.3]), "p_des": p_des.T, "psi_des": np.array([0.7]),
        "u_des": np.tile([1.4, 0.0, 0.5, 0.0], (n, 1)).T, "u_prev": np.zeros(4),
        "tube": 2.0 * 0.5 / (np.arange(1, n + 1) * 0.1),
        # one neighbour whose assumed trajectory passes 1.2 m beside the reference
        "p_nb": (p_des + np.array([0.0, 1.2, 0.0])).T, "d_nb": np.zeros((3, 1)),
        "nb_form": np.zeros(1), "nb_margin": np.array([1.0]),
        "p_own": np.tile([0.0, 0.0, 0.0], (n + 1, 1)).T, "compat": np.array([1e3]),
        "obstacles": (np.zeros(0) if field is None else
                      ObstacleParams(field, slots)(np.ones(field.n_obstacles, dtype=bool))),
    }
    xs = np.tile(values["x0"], (n + 1, 1))
    us = np.zeros((n, 4))
    return ocp, layout.pack(values), ocp.join(xs, us, np.full(n, 5.0))


def test_fatrop_solves_the_stage_ordered_ocp_like_ipopt():
    """The manual fatrop structure (dynamics first, per-stage slacks) is accepted and gives
    IPOPT's optimum, with the dynamics, bounds and the neighbour constraint satisfied."""
    results, costs = {}, {}
    for solver in ("fatrop", "ipopt"):
        ocp, params, guess = _small_ocp(solver)
        ok, w, info = ocp.solve(params, guess)
        assert ok, (solver, info)
        results[solver], costs[solver] = ocp.split(w), info["cost"]
    assert costs["fatrop"] == pytest.approx(costs["ipopt"], rel=1e-3)
    (xf, uf), (xi, ui) = results["fatrop"], results["ipopt"]
    assert np.allclose(xf, xi, atol=1e-3) and np.allclose(uf, ui, atol=1e-2)
    model = get_model("kinematic_auv")
    params = model.presets["empc"]

    def f(x, u):  # the plant's numpy model, RK4 written out here (independent of the OCP)
        return model.derivative(x[None], u[None], np.zeros((1, 4)), np.zeros((1, 3)), params,
                                np)[0]

    for k in range(len(uf)):
        x, u = xf[k], uf[k]
        k1 = f(x, u)
        k2 = f(x + 0.05 * k1, u)
        k3 = f(x + 0.05 * k2, u)
        k4 = f(x + 0.1 * k3, u)
        assert np.allclose(x + 0.1 / 6 * (k1 + 2 * k2 + 2 * k3 + k4), xf[k + 1], atol=1e-6)
    assert np.all(np.abs(uf) <= np.array([2.0, 2.0, 2.0, 1.0]) + 1e-6)
    m = np.arange(len(xf))[:, None] * 0.1
    neighbour = np.array([1.0, 1.7, 0.2]) + np.array([1.0, 1.0, 0.5]) * m
    assert np.min(np.linalg.norm(xf[1:, :3] - neighbour[1:], axis=1)) >= 1.0 - 1e-4


def test_a_guess_violating_an_inequality_starts_fatrop_from_a_larger_barrier():
    """The guess test behind the barrier choice (empc_ocp.INFEASIBLE_START_MU_INIT): 0 for a
    guess inside every inequality row, the collision row's excess for one on the neighbour's
    path; either start reaches the same optimum (the same NLP and tolerance)."""
    ocp, params, guess = _small_ocp("fatrop")
    assert ocp.start_violation(params, guess) == 0.0
    xs, us = ocp.split(guess)
    on_path = xs.copy()
    m = np.arange(len(xs))[:, None] * 0.1
    on_path[:, :3] = np.array([1.0, 1.7, 0.2]) + np.array([1.0, 1.0, 0.5]) * m  # the neighbour
    bad = ocp.join(on_path, us, np.full(len(us), 5.0))
    # ‖p_k − p̂_j,k‖² − margin² = −1 at every stage k ≥ 1 (margin 1 m).
    assert ocp.start_violation(params, bad) == pytest.approx(1.0)
    solutions = {}
    for name, start in (("feasible", guess), ("infeasible", bad)):
        ok, w, info = ocp.solve(params, start)
        assert ok, (name, info)
        assert info["infeasible_start"] == (name == "infeasible")
        solutions[name] = (ocp.split(w), info["cost"])
    ((xf, uf), cf), ((xb, ub), cb) = solutions["feasible"], solutions["infeasible"]
    assert cb == pytest.approx(cf, rel=1e-3)  # as fatrop against IPOPT above
    assert np.allclose(xf, xb, atol=1e-3) and np.allclose(uf, ub, atol=1e-2)


def test_no_failed_warm_attempt_in_scenario_a():
    """Scenario A's solves (steps 0–20, default N = 20): none fails its first attempt.

    Before the barrier choice of ``FollowerOCP.solve``, auv_2's event at step 10 (its
    shifted plan inside the 2 m margin around the leader's new prediction) ran 101 fatrop
    iterations from the warm start, failed and was retried from the terminal controller's
    rollout (41 more): 142 iterations, about a tenth of EMPC's whole run in A.
    """
    env = auv_marl.make_env("empc_obstacle_free", max_steps=25)
    m = run_episode(env, make_policy("empc"), 0)
    stats = m["policy_stats"]
    assert sum(stats["ocp_solves"].values()) >= 6
    assert sum(stats["retries"].values()) == 0, stats["retries"]
    assert sum(stats["failures"].values()) == 0
    assert sum(stats["infeasible_starts"].values()) >= 1  # the larger barrier was used
    iterations = [i for its in stats["solve_iterations"].values() for i in its]
    assert max(iterations) < 60, iterations  # 142 before (101 failed + 41)
    assert sum(iterations) < 250, iterations  # 303 before, 194 after (measured)


def test_compatibility_conflict_means_the_ocp_is_infeasible():
    """The pre-check that skips eq. (35) is sound: where it reports a conflict, fatrop cannot
    solve the OCP with the compatibility constraint; without a conflict the same OCP solves."""
    ocp, params, guess = _small_ocp("fatrop")
    layout = ocp.layout
    blocks = layout.blocks()
    offsets = np.cumsum([0] + [int(np.prod(b)) for b in blocks.values()])
    at = dict(zip(blocks, offsets[:-1]))
    n1 = layout.n + 1
    neighbour = params[at["p_nb"]:at["p_nb"] + 3 * n1].reshape(n1, 3)
    margin = params[at["nb_margin"]:at["nb_margin"] + 1]
    ok, w, _ = ocp.solve(params, guess)  # compatibility off: its optimum is a feasible plan
    assert ok
    plan = ocp.split(w)[0][:, :3]
    for own, conflict in ((neighbour + [0.0, -0.3, 0.0], True), (plan, False)):
        assert compatibility_conflicts(own, [neighbour], margin, 0.4) is conflict
        trial = params.copy()
        trial[at["p_own"]:at["p_own"] + 3 * n1] = own.reshape(-1)
        trial[at["compat"]] = 0.4
        ok, _, _ = ocp.solve(trial, guess)
        assert ok is not conflict


def test_obstacle_conflict_means_the_ocp_is_infeasible():
    """The second pre-check is sound too: an own assumed trajectory whose compatibility ball
    lies inside an R_o-inflated obstacle at some stage makes the OCP unsolvable with eq. (35);
    the OCP's own optimum (which clears the obstacle) reports no conflict and solves."""
    m = np.arange(7)[:, None] * 0.1
    reference = np.array([1.0, 0.5, 0.2]) + np.array([1.0, 1.0, 0.5]) * m  # _small_ocp's p_d
    field = make_obstacles([{"type": "sphere", "center": tuple(reference[3] + [0.0, -0.3, 0.0]),
                             "radius": 0.3}])
    ocp, params, guess = _small_ocp("fatrop", field=field)
    blocks = ocp.layout.blocks()
    offsets = np.cumsum([0] + [int(np.prod(b)) for b in blocks.values()])
    at = dict(zip(blocks, offsets[:-1]))
    ok, w, _ = ocp.solve(params, guess)  # compatibility off
    assert ok
    plan = ocp.split(w)[0][:, :3]
    assert np.min(field.signed_distance(plan[1:])) >= 1.0 - 1e-4
    for own, conflict in ((reference, True), (plan, False)):
        assert obstacle_conflicts(field, own, 1.0, 0.4) is conflict
        trial = params.copy()
        trial[at["p_own"]:at["p_own"] + own.size] = own.reshape(-1)
        trial[at["compat"]] = 0.4
        ok, _, _ = ocp.solve(trial, guess)
        assert ok is not conflict
    assert not obstacle_conflicts(make_obstacles([]), reference, 1.0, 0.4)


def test_obstacle_conflict_prefilter_gives_the_exact_answer():
    """The bounding-box shortcut of ``obstacle_conflicts`` never changes its answer (random
    trajectories around scenario B's obstacles, with and without conflicts)."""
    field = auv_marl.make_env("empc_obstacles").spec_core.obstacles
    boxes = bounding_boxes(field)
    rng = np.random.default_rng(5)
    answers = []
    for _ in range(300):
        o = rng.integers(len(boxes[0]))  # around one obstacle's bounding box, ± 3 m
        start = boxes[0][o] + rng.uniform(-1.0, 1.0, 3) * (boxes[1][o] + 3.0)
        own = start + np.cumsum(rng.normal(scale=0.2, size=(21, 3)), axis=0)
        radius = float(rng.uniform(0.0, 1.5))
        exact = obstacle_conflicts(field, own, 1.0, radius)
        assert obstacle_conflicts(field, own, 1.0, radius, boxes) is exact
        answers.append(exact)
    assert 0.2 < np.mean(answers) < 0.8


@pytest.mark.parametrize("delay, loss", [(NoDelay(), NoLoss()), (FixedDelay(2), NoLoss()),
                                         (FixedDelay(1), BernoulliLoss(0.3))])
def test_plan_channel_equals_channel_step_on_every_step(delay, loss, monkeypatch):
    """``PolicyChannel`` (the EMPC plan channel) skips ``channel_step`` only where it would
    change nothing: its state equals a plain ``channel_step`` loop with the same noise at
    every step, with and without delays (messages in flight) and losses."""
    graph = Graph.complete(2, pinned=(1, 2))
    spec = ChannelSpec("state", graph, payload_dim=4, delay=delay, loss=loss)
    env = SimpleNamespace(spec_core=SimpleNamespace(channels=[spec], dt=0.1, n_followers=2))
    channel = PolicyChannel(env, 6, name="plans")
    channel.reset(3)
    calls = []

    def counted(*args):
        calls.append(args[2])
        return channel_step(*args)

    monkeypatch.setattr(messaging, "channel_step", counted)
    plain = dataclasses.replace(spec, name="plans", payload_dim=6)
    state, rng = init_channel_state(plain, 3, np, dt=0.1), np.random.default_rng(3 + 7919)
    traffic = np.random.default_rng(0)
    for k in range(100):
        transmit = traffic.random(3) < 0.05
        payloads, positions = traffic.normal(size=(3, 6)), traffic.normal(size=(3, 3))
        channel.step(k, transmit, payloads, positions)
        state = channel_step(plain, state, k, 0.1, transmit, payloads, positions,
                             sample_channel_noise(rng, 3), np)
        for f in dataclasses.fields(state):
            assert np.array_equal(getattr(channel.state, f.name), getattr(state, f.name)), (k, f)
        held = channel.held(1)
        assert np.array_equal(held.senders, [0, 2])
        assert np.array_equal(held.payload, state.held_payload[1, [0, 2]])
        assert np.array_equal(held.valid, state.held_send_step[1, [0, 2]] >= 0)
    skipped = 100 - len(calls)
    assert 100 - skipped >= 10  # and the channel did carry traffic
    assert (skipped > 10) if isinstance(loss, NoLoss) else (skipped == 0)


def test_terminal_rollout_matches_a_numpy_rk4_loop():
    """The compiled closed-loop rollout of −K_i is the plant model + RK4 + terminal_control."""
    model = get_model("kinematic_auv")
    params = model.presets["empc"]
    limits = np.array([2.0, 2.0, 2.0, 1.0])
    n, dt = 8, 0.1
    rollout = TerminalRollout(model, params, n, dt, 3.0, 1.5, limits)
    rng = np.random.default_rng(3)

    def f(x, u):
        return model.derivative(x[None], u[None], np.zeros((1, 4)), np.zeros((1, 3)), params,
                                np)[0]

    for _ in range(5):
        p_des = rng.normal(size=(n + 1, 3)) * 3
        v_d, psi_d = rng.normal(size=3), float(rng.normal() * 3)
        plan, shift = rng.normal(size=(n + 1, 4)), int(rng.integers(0, n + 3))
        head = plan[min(shift, n):]
        rows, inputs = list(head), []
        while len(rows) < n + 1:
            x = rows[-1]
            u = terminal_control(x, p_des[len(rows) - 1], v_d, psi_d, 3.0, 1.5, limits)
            k1 = f(x, u)
            k2 = f(x + 0.5 * dt * k1, u)
            k3 = f(x + 0.5 * dt * k2, u)
            k4 = f(x + dt * k3, u)
            rows.append(x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
            inputs.append(u)
        xs, us = rollout.assumed(plan, shift, p_des, v_d, psi_d)
        assert np.allclose(xs, np.asarray(rows), atol=1e-12)
        assert np.allclose(us, np.asarray(inputs).reshape(-1, 4), atol=1e-12)
        assert np.all(np.abs(us) <= limits + 1e-12)


def test_range_monitor_matches_exact_signed_distances():
    """eq. (7) flags from the Lipschitz-cached monitor equal the exact SDF test at every step,
    with far fewer exact evaluations; the OCP's obstacle block carries those flags."""
    field = auv_marl.make_env("empc_obstacles").spec_core.obstacles
    monitor = RangeMonitor(field, 15.0)
    rng = np.random.default_rng(0)
    point, seen = np.array([0.0, 0.0, 8.0]), set()
    for _ in range(400):
        point = point + rng.uniform(-0.1, 0.3, 3)
        exact = field.signed_distance(point[None])[0] <= 15.0
        assert np.array_equal(monitor(point), exact)
        seen.add(tuple(exact))
    assert len(seen) >= 3  # the path crosses range boundaries
    assert 0 < monitor.evaluations < 100
    slots = slots_for(field)
    block = obstacle_params(field, slots, point, 15.0)
    flag_at = np.cumsum([5] * slots.spheres + [6] * slots.cylinders + [7] * slots.boxes) - 1
    assert block.size == slots.param_size
    assert np.array_equal(block[flag_at][field.column_order], exact.astype(float))


def test_buffered_function_matches_the_function_call():
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    fun = ca.Function("f", [x, p], [ca.sumsqr(x) * p[0], x * p[1]])
    buffered = BufferedFunction(fun)
    buffered.inputs[0][:], buffered.inputs[1][:] = [1.0, 2.0, 3.0], [2.0, 3.0]
    value, scaled = buffered.evaluate()
    assert value[0] == 28.0 and np.array_equal(scaled, [3.0, 6.0, 9.0])
    sparse = ca.Function("s", [x], [ca.SX(ca.Sparsity.diag(3))])
    with pytest.raises(ValueError, match="not dense"):
        BufferedFunction(sparse)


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


def _settled_run(name, steps, **params):
    """Scenario A for ``steps``: (policy stats, formation errors (steps, 2), path length)."""
    env = auv_marl.make_env("empc_obstacle_free", max_steps=steps)
    policy = make_policy(name, **SHORT, **params)
    env.reset(seed=0)
    policy.reset(env, 0)
    errors = []
    while env.agents:
        _, _, _, _, infos = env.step(policy.act(env.local_views()))
        errors.append([infos[a]["formation_error"] for a in sorted(infos)])
    length = sum(env.episode_metrics()["path_length"].values())
    return policy.stats(), np.asarray(errors), length


@pytest.fixture(scope="module")
def settled():
    return {name: _settled_run(name, 120) for name in ("empc", "mpc")}


def test_empc_solves_fewer_ocps_than_mpc(runs):
    e = sum(runs["empc"]["policy_stats"]["ocp_solves"].values())
    m = sum(runs["mpc"]["policy_stats"]["ocp_solves"].values())
    assert m == 2 * STEPS
    assert m >= 4 * e


def test_empc_matches_mpc_after_convergence(settled):
    """Issue 3: EMPC's formation RMSE after convergence within 10 % of MPC's, path length
    at most MPC's + 5 %, with ≥ 4× fewer solves (Algorithm 1 step 3: −K_i inside Ω_i)."""
    (e_stats, e_err, e_len), (m_stats, m_err, m_len) = settled["empc"], settled["mpc"]
    rmse = {k: float(np.sqrt(np.mean(err[SETTLE_STEPS:] ** 2)))
            for k, err in (("empc", e_err), ("mpc", m_err))}
    assert rmse["mpc"] < 0.1  # MPC has converged: the comparison is meaningful
    assert rmse["empc"] <= 1.1 * rmse["mpc"], rmse
    assert e_len <= 1.05 * m_len
    assert sum(m_stats["ocp_solves"].values()) >= 4 * sum(e_stats["ocp_solves"].values())
    assert min(e_stats["terminal_events"].values()) >= 1
    assert sum(m_stats["terminal_events"].values()) == 0  # MPC: the OCP at every sample


def test_terminal_mode_needs_the_invariant_set():
    """With Ω_i empty (δ = 0) every event solves the OCP: the switch is what saves solves."""
    stats, _, _ = _settled_run("empc", STEPS, invariant_radius=0.0)
    assert sum(stats["terminal_events"].values()) == 0
    assert sum(stats["ocp_solves"].values()) == sum(stats["triggers"].values())


def test_failed_solves_fall_back_and_are_counted():
    """An iteration cap of 1 makes the solves fail: counted, fallback applied, no crash."""
    env = auv_marl.make_env("empc_obstacle_free")
    m = run_episode(env, make_policy("mpc", horizon_steps=10, max_iter=1), 0, steps=12)
    stats = m["policy_stats"]
    assert sum(stats["failures"].values()) >= 12
    assert sum(stats["ocp_solves"].values()) == 24
    assert np.isfinite(m["final_formation_error"])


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
        ratios = result[scenario]["empc"]["mpc_over_empc"]
        assert set(ratios) == {"ocp_solves", "wall_time", "policy_time"}
        for policy in ("empc", "mpc"):
            run = result[scenario][policy]
            assert 0 < run["policy_wall_time_s"] < run["wall_time_s"]
            assert run["env_wall_time_s"] == pytest.approx(
                run["wall_time_s"] - run["policy_wall_time_s"])
    assert "Scenario B" in format_report(result)


def _trigger_steps_with_injected_plan(steps, inject_at=None):
    """auv_1's event steps in scenario A; at ``inject_at`` auv_2's broadcast is replaced by a
    plan 3 m off its own (as auv_1 receives it; auv_2 itself is unaffected)."""
    env = auv_marl.make_env("empc_obstacle_free", max_steps=steps)
    policy = make_policy("empc", **SHORT)
    env.reset(seed=0)
    policy.reset(env, 0)
    channel_step = policy.channel.step

    def step(k, transmit, payloads, positions):
        if k == inject_at:
            transmit, payloads = transmit.copy(), payloads.copy()
            transmit[2] = True
            payloads[2] = (np.tile(positions[2], policy.n + 1)
                           + np.tile([0.0, -3.0, 0.0], policy.n + 1))
        channel_step(k, transmit, payloads, positions)

    policy.channel.step = step
    while env.agents:
        env.step(policy.act(env.local_views()))
    return policy.stats()["trigger_steps"]["auv_1"]


def test_trigger_reacts_to_a_received_neighbour_plan():
    """Issue 3 "Speed" note: a re-plan received from a neighbour requests an event (after the
    link delay, within σ), also when the own deviation stays below ρ(σ)."""
    window = 8  # delay + σ (5 steps) with margin
    baseline = _trigger_steps_with_injected_plan(120)
    quiet = next(s for s in range(60, 120 - window)
                 if not any(s < t <= s + window for t in baseline))
    steps = _trigger_steps_with_injected_plan(quiet + window + 1, quiet)
    assert any(quiet < t <= quiet + window for t in steps), (quiet, steps)
