"""EMPC/MPC (Wang et al., JMSE) on shortened runs: the headline claims as rates over 10
perturbed starts (fewer solves, no collision, clearance ≥ R_o, RMSE like MPC's), shim parity,
constraints, the stage-structured OCP (fatrop = IPOPT), dual mode, the failure fallback and
its pre-checks, the inter-sample margins, and the plan channel (``messaging.PolicyChannel``)
against the plain channel transition."""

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
    inter_sample_margin,
    obstacle_conflicts,
    obstacle_params,
    obstacle_values,
    one_step_deviation,
    slots_for,
)
from auv_marl.comm import ChannelSpec, channel_step, init_channel_state, sample_channel_noise
from auv_marl.comm.delay import FixedDelay, NoDelay
from auv_marl.comm.graph import Graph
from auv_marl.comm.loss import BernoulliLoss, NoLoss
from auv_marl.dynamics import get_model, rk4_step
from auv_marl.evaluation.reproduce_empc import (
    ABOUT_4_S,
    _episode,
    claim_holds,
    claim_status,
    settling_time,
)
from auv_marl.evaluation.spread import PerturbedStarts
from auv_marl.rollout import run_episode
from auv_marl.world.obstacles import make_obstacles

STEPS = 40
SHORT = {"horizon_steps": 10, "max_iter": 60}
STARTS = PerturbedStarts(n=10)  # seeds 0–9, initial positions ± 1e-6 m
A_STEPS = 120  # 12 s: A's solves are over by t = 2 s; RMSE over t ≥ 8 s (reproduce_empc)
B_STEPS = 200  # 20 s: the first sphere passage, where B's clearance is smallest
B_SETTLE_STEPS = 270  # 27 s: past the second passage, after which B's error stays < 0.5 m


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
    """Scenario A's solves (steps 0–25, default N = 20), in ≥ 9 of 10 perturbed starts: no
    retry and no failure, every solve < 60 iterations, < 250 in all, some with the larger
    barrier (``FollowerOCP.solve``'s choice by the guess).

    Before that choice, auv_2's event at step 10 (its shifted plan inside the 2 m margin
    around the leader's new prediction) ran 101 fatrop iterations from the warm start, failed
    and was retried from the terminal controller's rollout (41 more): 142 iterations, about a
    tenth of EMPC's whole run in A (docs/baselines/empc.md, "Barrier choice by the guess").
    """
    holds = []
    for seed in STARTS.seeds:
        env = auv_marl.make_env("empc_obstacle_free", max_steps=25, **STARTS.overrides())
        stats = run_episode(env, make_policy("empc"), seed)["policy_stats"]
        iterations = [i for its in stats["solve_iterations"].values() for i in its]
        holds.append(sum(stats["ocp_solves"].values()) >= 6
                     and sum(stats["retries"].values()) == 0
                     and sum(stats["failures"].values()) == 0
                     and sum(stats["infeasible_starts"].values()) >= 1
                     and max(iterations) < 60 and sum(iterations) < 250)
    assert sum(holds) >= 9, holds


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


def test_mpc_solves_at_every_sample(runs):
    """The comparator's solve count is structural: one OCP per follower and sample (a
    periodic trigger of one step, no dual mode), whatever the trajectory."""
    stats = runs["mpc"]["policy_stats"]
    assert stats["ocp_solves"] == {"auv_1": STEPS, "auv_2": STEPS}
    assert sum(stats["terminal_events"].values()) == 0


@pytest.fixture(scope="module")
def starts_a():
    """Scenario A, A_STEPS steps, from each perturbed start: EMPC, MPC and the zero policy."""
    return {name: [_episode("empc_obstacle_free", name, s, A_STEPS, STARTS.jitter)
                   for s in STARTS.seeds] for name in ("empc", "mpc", "zero")}


def test_empc_claims_in_a_hold_in_9_of_10_starts(starts_a):
    """Headline claims in A, paired per start, in ≥ 9 of 10 perturbed starts: MPC solves
    ≥ 4× as many OCPs as EMPC (with EMPC at its slots), no collision, EMPC's formation RMSE
    over t ≥ 8 s within 10 % of MPC's (Algorithm 1 step 3: −K_i inside Ω_i), no speed
    violation.  The zero policy in EMPC's place fails each claim that needs motion."""
    holds = [claim_holds({"empc": e, "mpc": m})
             for e, m in zip(starts_a["empc"], starts_a["mpc"])]
    for claim in ("empc_solves_4x_fewer_ocps", "empc_safe", "mpc_safe",
                  "empc_rmse_within_10pct_of_mpc", "empc_reaches_target",
                  "empc_within_speed_bounds"):
        assert sum(h[claim] for h in holds) >= 9, (claim, holds)
    assert all(m["formation_rmse"] < 0.1 for m in starts_a["mpc"])  # MPC has converged
    zero = [claim_holds({"empc": z, "mpc": m})
            for z, m in zip(starts_a["zero"], starts_a["mpc"])]
    for claim in ("empc_solves_4x_fewer_ocps", "empc_rmse_within_10pct_of_mpc",
                  "empc_reaches_target"):
        assert sum(h[claim] for h in zero) <= 1, (claim, zero)


def test_empc_path_is_not_shorter_than_mpc_in_a(starts_a):
    """The paper's "EMPC's path is shorter than MPC's" ([EMPC] §5.1, Fig. 12) is not
    reproduced (docs/baselines/empc.md, "Reproduction"): EMPC's path is the longer one in
    ≥ 9 of 10 starts.  Stated as the rate of the non-reproduced claim, so that it cannot
    XPASS on another CPU."""
    holds = [claim_holds({"empc": e, "mpc": m})["empc_path_shorter_than_mpc"]
             for e, m in zip(starts_a["empc"], starts_a["mpc"])]
    assert sum(holds) <= 1, holds
    assert claim_status(sum(holds), len(holds)) == "not reproduced"


def test_settling_time_follows_the_env_metric_definition():
    """``settling_time``: the sample after the last one at or above the band; None if the
    last sample is; 0.0 if none is (``envs.metrics.convergence_time``)."""
    t = np.arange(1, 6) * 0.1
    errors = np.array([[3.0, 0.1], [0.4, 0.6], [0.3, 0.2], [0.1, 0.7], [0.1, 0.1]])
    assert settling_time(errors, t, 0.5) == pytest.approx(0.5)
    assert settling_time(errors, t, 5.0) == 0.0
    assert settling_time(errors, t, 0.1) is None


def test_mpc_about_4s_is_a_tighter_band_than_0_5_m(starts_a):
    """[EMPC] §5.1 (Fig. 7b): "MPC requires … about 4 s" to follow the trajectory.  With the
    env's 0.5 m band MPC settles earlier (not reproduced: ≤ 1 of 10 starts in [3.5, 4.5] s);
    the paper prints no threshold, and at 0.2 m and 0.1 m MPC settles inside [3.5, 4.5] s in
    ≥ 9 of 10, with EMPC earlier than MPC (the contrast the paper draws) in ≥ 9 of 10.  The
    settling times do not shrink with the band (a check of the bookkeeping)."""
    holds = [claim_holds({"mpc": m}, scenario="A")["mpc_converges_in_about_4s"]
             for m in starts_a["mpc"]]
    assert sum(holds) <= 1, [m["convergence_time_s"] for m in starts_a["mpc"]]
    for band in ("0.2", "0.1"):
        key = f"settling_{band}m_s"
        inside = [m[key] is not None and ABOUT_4_S[0] <= m[key] <= ABOUT_4_S[1]
                  for m in starts_a["mpc"]]
        assert sum(inside) >= 9, (band, [m[key] for m in starts_a["mpc"]])
        earlier = [e[key] is not None and m[key] is not None and e[key] < m[key]
                   for e, m in zip(starts_a["empc"], starts_a["mpc"])]
        assert sum(earlier) >= 9, (band, earlier)
    for run in starts_a["mpc"] + starts_a["empc"]:
        times = [run["convergence_time_s"], run["settling_0.2m_s"], run["settling_0.1m_s"]]
        assert None not in times and times == sorted(times), times


@pytest.fixture(scope="module")
def starts_b():
    """Scenario B, B_STEPS steps, from each perturbed start: EMPC, formation_pd and zero."""
    return {name: [_episode("empc_obstacles", name, s, B_STEPS, STARTS.jitter)
                   for s in STARTS.seeds] for name in ("empc", "formation_pd", "zero")}


def test_empc_claims_in_b_hold_in_9_of_10_starts(starts_b):
    """Headline claims in B (obstacles), first B_STEPS steps (through the first sphere
    passage, where the clearance is smallest), in ≥ 9 of 10 perturbed starts: EMPC solves
    ≤ 1/4 of MPC's OCPs (MPC: one per follower and step, ``test_mpc_solves_at_every_sample``),
    0 collisions, min clearance ≥ R_o, every follower within 1 m of its slot at the end.  A
    tracker without avoidance (``formation_pd``) breaks R_o and the zero policy never
    reaches its slots: both fail the claim."""
    safe = auv_marl.make_env("empc_obstacles").scenario.baseline["safe_distance"]
    mpc_solves = 2 * B_STEPS

    def claim(run):
        return (run["collisions"] == 0 and run["min_obstacle_clearance"] >= safe
                and run["reached_target"]
                and 4 * sum(run["ocp_solves"].values()) <= mpc_solves)

    assert sum(claim(r) for r in starts_b["empc"]) >= 9, [
        (r["min_obstacle_clearance"], r["collisions"], r["ocp_solves"]) for r in starts_b["empc"]]
    for name in ("formation_pd", "zero"):
        assert sum(claim(r) for r in starts_b[name]) <= 1, name
    assert sum(r["min_obstacle_clearance"] < safe for r in starts_b["formation_pd"]) >= 9


@pytest.fixture(scope="module")
def settle_b():
    """Scenario B, B_SETTLE_STEPS steps, from each perturbed start: EMPC and MPC."""
    return {name: [_episode("empc_obstacles", name, s, B_SETTLE_STEPS, STARTS.jitter)
                   for s in STARTS.seeds] for name in ("empc", "mpc")}


def test_empc_does_not_converge_faster_than_mpc_in_b(settle_b):
    """[EMPC] §5.2: "the formation convergence rate is faster when the EMPC strategy is
    adopted" is not reproduced: EMPC's 0.5 m settling time is below MPC's in ≤ 1 of 10
    starts.  Both leave the 0.5 m band last passing the second sphere (after 20 s) and
    settle within 0.2 s of each other in ≥ 9 of 10: the band is set by the passage."""
    pairs = list(zip(settle_b["empc"], settle_b["mpc"]))
    holds = [claim_holds({"empc": e, "mpc": m}, scenario="B")["empc_converges_faster_in_b"]
             for e, m in pairs]
    assert sum(holds) <= 1, holds
    together = [e["convergence_time_s"] is not None and m["convergence_time_s"] is not None
                and min(e["convergence_time_s"], m["convergence_time_s"]) > 20.0
                and abs(e["convergence_time_s"] - m["convergence_time_s"]) <= 0.2 + 1e-9
                for e, m in pairs]
    assert sum(together) >= 9, [(e["convergence_time_s"], m["convergence_time_s"])
                                for e, m in pairs]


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
def test_reproduce_quick_has_issue_keys():
    """``reproduce``'s keys: medians per scenario and policy, a spread per figure and case,
    claim rates per scenario, the random-field section; the report prints them."""
    from auv_marl.evaluation.reproduce_empc import CLAIMS, FIGURES, format_report, reproduce

    starts = PerturbedStarts(n=2)
    result = reproduce(quick=True, starts=starts)
    keys = {"ocp_solves", "wall_time_s", "path_length", "formation_rmse",
            "min_obstacle_clearance", "min_inter_vehicle_distance", "speed_violations",
            "reached_target"}
    for scenario in ("A", "B"):
        for policy in ("empc", "mpc", "backstepping", "backstepping_saturated"):
            assert keys <= set(result[scenario][policy])
            for figure in FIGURES:
                entry = result["spread"][figure][f"{scenario}/{policy}"]
                assert entry["n"] == 2 and len(entry["values"]) == 2
        ratios = result[scenario]["empc"]["mpc_over_empc"]
        assert set(ratios) == {"ocp_solves", "wall_time", "policy_time"}
        for policy in ("empc", "mpc"):
            sp = {f: result["spread"][f][f"{scenario}/{policy}"]["values"]
                  for f in ("wall_time_s", "policy_wall_time_s", "env_wall_time_s")}
            for wall, inside, rest in zip(*sp.values()):
                assert 0 < inside < wall and rest == pytest.approx(wall - inside)
    assert set(result["rates"]) <= set(CLAIMS)
    assert result["rates"]["empc_safe"]["B"]["n"] == 2
    assert set(result["random_fields"]["rates"]) == {"empc", "formation_pd"}
    report = format_report(result)
    assert "Scenario B" in report and "Claims" in report and "Random obstacle fields" in report


def test_inter_sample_margin_bounds_the_clearance_between_samples():
    """``inter_sample_margin``'s derivation, checked on the plant: random one-step arcs of the
    kinematic AUV at its bounds (inputs and a held disturbance with ‖C‖ ≤ C₀), re-integrated
    on a fine grid; for random spheres and boxes near the arc, the clearance anywhere on it is
    ≥ √(D² − (v̄T_p/2)²) − s (D: the smaller clearance at its two ends).  Hence clearance
    ≥ R_o + m_s at both samples keeps ≥ R_o between; ``one_step_deviation`` bounds the
    disturbance's displacement from the nominal one-step prediction."""
    model = get_model("kinematic_auv")
    params = model.presets["empc"]
    limits, c0, dt, safe = np.array([2.0, 2.0, 2.0, 1.0]), 0.05, 0.1, 1.0
    margin = inter_sample_margin(limits, c0, dt, safe)
    eps1 = one_step_deviation(limits, c0, dt)
    assert 0.02 < margin < 0.05 and 0.005 < eps1 < 0.006
    rng = np.random.default_rng(0)
    m = 4000
    x0 = np.column_stack([np.zeros((m, 3)), rng.uniform(-np.pi, np.pi, m)])
    u = rng.choice([-1.0, 1.0], (m, 4)) * limits * rng.uniform(0.9, 1.0, (m, 4))
    direction = rng.normal(size=(m, 4))
    dist = c0 * direction / np.linalg.norm(direction, axis=1, keepdims=True)
    zero = np.zeros((m, 3))
    path, x = [x0[:, :3]], x0
    for _ in range(50):
        x = rk4_step(model.derivative, x, dt / 50, u, dist, zero, params, np)
        path.append(x[:, :3])
    path = np.stack(path, axis=1)  # (m, 51, 3)
    nominal = rk4_step(model.derivative, x0, dt, u, np.zeros((m, 4)), zero, params, np)
    assert np.max(np.linalg.norm(nominal[:, :3] - path[:, -1], axis=1)) <= eps1
    speed = np.linalg.norm(limits[:3]) + c0
    arc = np.linalg.norm(limits[:2]) * (limits[3] + c0) * dt**2 / 2
    # spheres of radius 0.5 … 3 m whose surface passes 0.9–1.2 m from the arc's midpoint
    normal = rng.normal(size=(m, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    radius = rng.uniform(0.5, 3.0, m)
    centre = path[:, 25] + normal * (radius + rng.uniform(0.9, 1.2, m))[:, None]
    clearance = np.linalg.norm(path - centre[:, None], axis=2) - radius[:, None]
    ends = np.minimum(clearance[:, 0], clearance[:, -1])
    bound = np.sqrt(np.maximum(ends**2 - (speed * dt / 2) ** 2, 0.0)) - arc
    assert np.all(clearance.min(axis=1) >= bound - 1e-9)
    kept = ends >= safe + margin
    assert kept.sum() > 100 and np.all(clearance[kept].min(axis=1) >= safe)
    # boxes (convex, with edges and corners): the same bound from the exact distances
    half = rng.uniform(0.2, 2.0, (m, 3))
    box_centre = path[:, 25] + normal * (np.linalg.norm(half, axis=1) + 1.0)[:, None]
    gap = np.abs(path - box_centre[:, None]) - half[:, None]
    to_box = np.linalg.norm(np.maximum(gap, 0.0), axis=2)  # outside: every point here is
    assert np.all(np.max(gap, axis=2) > 0)
    ends = np.minimum(to_box[:, 0], to_box[:, -1])
    bound = np.sqrt(np.maximum(ends**2 - (speed * dt / 2) ** 2, 0.0)) - arc
    assert np.all(to_box.min(axis=1) >= bound - 1e-9)
    with pytest.raises(ValueError, match="inter_sample_margin"):
        inter_sample_margin(limits[:3], c0, dt, safe)


def test_clearance_events_only_with_obstacles_and_the_rows_tightened():
    """Scenario A has no obstacle: no clearance event and the same OCP rows as the paper's
    but for the obstacle radius; in B the OCP's obstacle rows use R_o + m_s + ε₁."""
    env = auv_marl.make_env("empc_obstacles", max_steps=2)
    policy = make_policy("empc", **SHORT)
    run_episode(env, policy, 0)
    limits = np.array([2.0, 2.0, 2.0, 1.0])
    expected = 1.0 + inter_sample_margin(limits, 0.05, 0.1, 1.0) + one_step_deviation(
        limits, 0.05, 0.1)
    assert policy.safe_obstacle == pytest.approx(expected)
    assert policy.ocps["auv_1"].safe == pytest.approx(expected)
    paper = make_policy("empc", inter_sample=False, **SHORT)
    run_episode(auv_marl.make_env("empc_obstacles", max_steps=2), paper, 0)
    assert paper.ocps["auv_1"].safe == 1.0
    stats = run_episode(auv_marl.make_env("empc_obstacle_free", max_steps=20),
                        make_policy("empc", **SHORT), 0)["policy_stats"]
    assert sum(stats["clearance_events"].values()) == 0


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
