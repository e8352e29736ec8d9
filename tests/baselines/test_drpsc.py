"""DRPSC (SPEC §4): shortened closed-loop checks of the paper's qualitative claims."""

from __future__ import annotations

import numpy as np
import pytest

import auv_marl
import auv_marl.baselines.drpsc  # noqa: F401
from auv_marl.baselines.drpsc.fast_loop import simulate
from auv_marl.baselines.drpsc.policy import team_controller
from auv_marl.baselines.drpsc.triggers import MemoryTrigger, RelativeTrigger
from auv_marl.baselines.policy import list_policies, make_policy
from auv_marl.envs import core
from auv_marl.evaluation.reproduce_drpsc import disturbance_variation_events, make_scenario_env

STEPS = 500  # 5 s = T_ob
PARITY_STEPS = 100  # one compiled chunk of the fast loop (fast_loop.CHUNK)
PAIRS = {"drpsc": ("drpsc", "memory"), "smc": ("smc", "relative"),
         "ftsmc": ("ftsmc", "relative")}


def _env_trace(name: str, scale: float, steps: int, backend: str = "numpy"):
    """FormationEnv + policy: held commands and stacked vehicle states per step."""
    env = make_scenario_env(scale, steps)
    policy = make_policy(name, backend=backend)
    env.reset(seed=0)
    policy.reset(env, 0)
    held, states = [], []
    for _ in range(steps):
        env.step(policy.act(env.local_views()))
        held.append(policy.held())
        states.append(np.concatenate([x.ravel() for x in env.core_state.groups]))
    return np.array(held), np.array(states), policy


@pytest.fixture(scope="module")
def env_numpy():
    return {scale: _env_trace("drpsc", scale, PARITY_STEPS) for scale in (1.0, 5.0)}


@pytest.fixture(scope="module")
def fast_drpsc():
    """DRPSC in the jitted closed loop: 500 steps at ×1, 100 at ×5 (one compile)."""
    env = make_scenario_env(1.0, STEPS)
    team = team_controller(env.spec_core, *PAIRS["drpsc"])
    runs = {1.0: simulate(env, team, STEPS, scale=1.0),
            5.0: simulate(env, team, PARITY_STEPS, scale=5.0)}
    return env, team, runs


def test_policies_registered():
    assert {"drpsc", "drpsc_memoryless", "ftsmc", "smc"} <= set(list_policies())


def _check_parity(runs, env_runs):
    # The jitted closed loop used by the reproduction must follow FormationEnv + policy
    # step for step, at both disturbance levels (the 5x level is the env built with scale 5).
    for scale, (held, states, policy) in env_runs.items():
        (final, ctrl), trace = runs[scale]
        assert np.abs(held).max() > 1.0  # a live controller, not zeros
        np.testing.assert_allclose(trace.commands[:PARITY_STEPS], held, rtol=1e-9, atol=1e-9)
        if len(trace.commands) == PARITY_STEPS:
            fast_states = np.concatenate([np.asarray(x).ravel() for x in final.groups])
            np.testing.assert_allclose(fast_states, states[-1], rtol=1e-10, atol=1e-10)
            counts = np.concatenate([np.asarray(t.count) for t in ctrl.trigger])
            env_counts = np.concatenate([np.asarray(t.count) for t in policy.state.trigger])
            np.testing.assert_array_equal(counts, env_counts)
    assert np.abs(env_runs[5.0][0] - env_runs[1.0][0]).max() > 1e-3  # the level matters


def test_fast_loop_matches_formation_env(fast_drpsc, env_numpy):
    _check_parity(fast_drpsc[2], env_numpy)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["smc", "ftsmc"])
def test_fast_loop_matches_formation_env_comparators(name):
    env = make_scenario_env(1.0, PARITY_STEPS)
    team = team_controller(env.spec_core, *PAIRS[name])
    runs = {s: simulate(env, team, PARITY_STEPS, scale=s) for s in (1.0, 5.0)}
    _check_parity(runs, {s: _env_trace(name, s, PARITY_STEPS) for s in (1.0, 5.0)})


def test_jax_backend_matches_numpy_backend(env_numpy):
    held_np, states_np, policy_np = env_numpy[1.0]
    held_jx, states_jx, policy_jx = _env_trace("drpsc", 1.0, PARITY_STEPS, "jax")
    np.testing.assert_allclose(held_jx, held_np, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(states_jx, states_np, rtol=1e-10, atol=1e-10)
    # The jax path carries the controller state as one packed float64 vector; unpacked, it
    # must be the numpy path's state leaf for leaf, integer counters and dtypes included.
    import jax

    leaves_np = jax.tree_util.tree_leaves(policy_np.state)
    leaves_jx = jax.tree_util.tree_leaves(policy_jx.state)
    assert len(leaves_jx) == len(leaves_np) > 20
    for a, b in zip(leaves_jx, leaves_np):
        assert np.asarray(a).shape == np.asarray(b).shape
        assert np.asarray(a).dtype.kind == np.asarray(b).dtype.kind
        np.testing.assert_allclose(np.asarray(a, float), np.asarray(b, float), rtol=1e-9,
                                   atol=1e-9)
    assert policy_jx.stats() == policy_np.stats()


def test_usvs_converge_and_zero_policy_does_not(fast_drpsc):
    # Paper: USVs converge within 3–5 s. Tolerance: 0.1 m over the last second of 5 s.
    trace = fast_drpsc[2][1.0][1]
    err = np.linalg.norm(trace.errors[:, 1:, :2], axis=2)
    assert err[-100:].max() < 0.1
    env = auv_marl.make_env("drpsc_auv_usv", max_steps=PARITY_STEPS)
    zero = make_policy("zero")
    env.reset(seed=0)
    zero.reset(env, 0)
    for _ in range(PARITY_STEPS):
        env.step(zero.act(env.local_views()))
    state, spec = env.core_state, env.spec_core
    lead = np.asarray(state.leader)
    offsets = core.formation_offsets(spec, state.step * spec.dt, np.full(5, lead[3]), np)
    pos = core.positions(spec, state, np)
    zero_err = np.linalg.norm((pos - lead[:3] - offsets)[1:, :2], axis=1)
    assert zero_err.max() > 0.1  # the same assertion fails without the controller


def test_auv_stays_upright_and_on_the_dive(fast_drpsc):
    # From the YAML's earlier start (level, 0.5 m above the leader) the saturated start
    # pitched the AUV through θ = π/2; it then flew inverted (θ ≈ 2.6 rad at 5 s). From
    # §5.1's start it must stay upright and settle near the dive's pitch atan(0.1 / 0.16).
    (final, _), trace = fast_drpsc[2][1.0]
    auv = np.asarray(final.groups[0])[0]
    assert abs(auv[3]) < np.pi / 2
    assert abs(auv[3] - np.arctan2(0.1, 0.16)) < 0.3
    assert trace.errors[-1, 0, 0] < 0.7 * trace.errors[0, 0, 0]  # ρ is on its way down


def test_ptso_error_below_one_percent_by_t_ob(fast_drpsc):
    env, team, runs = fast_drpsc
    trace = runs[1.0][1]
    env.reset(seed=0)
    diff = team.observer.initial - np.asarray(env.core_state.leader)
    diff[:, 3] = (diff[:, 3] + np.pi) % (2 * np.pi) - np.pi
    initial = np.linalg.norm(diff, axis=1)
    t_ob = int(round(team.observer.t_ob / env.spec_core.dt)) - 1
    assert np.all(trace.estimate_error[t_ob] < 0.01 * initial)
    assert np.all(trace.estimate_error[0] > 0.1 * initial)  # it did start far off


def test_min_inter_event_positive_and_counts(fast_drpsc):
    _, team, runs = fast_drpsc
    ctrl = runs[1.0][0][1]
    for grp, trig in zip(team.groups, ctrl.trigger):
        gaps = grp.trigger.min_inter_event_s(trig)
        assert np.all(gaps > 0) and np.all(np.isfinite(gaps))
        count = np.asarray(trig.count)
        assert np.all((count >= 2) & (count < STEPS))


def test_memory_trigger_without_memory_is_relative():
    rng = np.random.default_rng(0)
    signal = np.cumsum(rng.normal(0, 0.05, (400, 2, 3)), axis=0)
    metm = MemoryTrigger(0.1, 0.04, 0.0, 0.06, 0.5, (2, 3), 0.01)
    rel = RelativeTrigger(0.1, 0.04, (2, 3), 0.01)
    for k, value in enumerate(signal):
        assert np.array_equal(metm.update(k, value), rel.update(k, value))
    assert np.all(rel.count < 400) and np.all(rel.count >= 1)
    assert np.all(np.isfinite(rel.min_inter_event_s()) | (rel.count < 2))


def test_memory_term_changes_the_threshold():
    # With κ₂ > 0 the threshold uses τ_E(t − Λ): a command that jumped within the last Λ
    # has a different threshold than under the memoryless rule.
    metm = MemoryTrigger(0.1, 0.04, 1.0, 0.06, 0.05, (1, 1), 0.01)
    rel = RelativeTrigger(0.1, 0.04, (1, 1), 0.01)
    signal = np.r_[np.full(10, 10.0), np.full(10, 0.5)] + 0.05 * np.arange(20)
    fired = [(metm.update(k, np.array([[v]]))[0, 0], rel.update(k, np.array([[v]]))[0, 0])
             for k, v in enumerate(signal)]
    assert any(a != b for a, b in fired)


def test_eq46_theta_offsets():
    # Eq. (46) adds Θ₂ξ₂ + Θ₁ξ₁κ₂τ_E(t − Λ) (§5.1 constants) to the shaped command; the
    # memoryless rule has κ₂ = 0, so only Θ₂ξ₂ remains; theta_terms=False drops both.
    env = make_scenario_env(1.0, 10)
    rng = np.random.default_rng(1)
    for trigger in ("memory", "relative"):
        with_theta = team_controller(env.spec_core, "drpsc", trigger)
        without = team_controller(env.spec_core, "drpsc", trigger, theta_terms=False)
        for grp, bare in zip(with_theta.groups, without.groups):
            n = grp.spec.count
            tau, s_eff, chi = rng.normal(0, 3, (3, n, 3))
            trig = grp.trigger.init()._replace(
                kappa1=rng.uniform(0.2, 0.9, (n, 3)),
                history=rng.normal(0, 5, (grp.trigger.lag, n, 3)))
            offset = grp.command(tau, s_eff, chi, trig, np) - bare.command(tau, s_eff, chi,
                                                                            trig, np)
            g = grp.gains
            kappa2 = (1.0 - trig.kappa1) if trigger == "memory" else 0.0
            expected = g.theta2 * g.xi2 + g.theta1 * g.xi1 * kappa2 * trig.history[0]
            np.testing.assert_allclose(offset, expected, rtol=1e-12, atol=1e-15)
            assert np.abs(offset).max() > 0


def test_disturbance_variation_events():
    # The bound of docs/baselines/drpsc.md: TV of the paper's f_u = 2 sin(0.8t) cos(0.2t)
    # on tau_u, none on tau_q, tau_r; events = TV / (xi_1 |tau_E| + xi_2).
    steps = 3000
    out = disturbance_variation_events(steps, held={"auv5": [8.0, 0.0, 0.0],
                                                    "usv3": [0.0, 0.0, 0.0]})
    t = np.arange(steps + 1) * 0.01
    tv = np.abs(np.diff(2.0 * np.sin(0.8 * t) * np.cos(0.2 * t))).sum()
    auv = out["auv5"]
    assert auv["channels"] == ["tau_u", "tau_q", "tau_r"]
    np.testing.assert_allclose(auv["total_variation"], [tv, 0.0, 0.0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(auv["events_pct"][0], 100 * tv / (0.005 * 8.0 + 0.0002) / steps)
    tv_x = np.abs(np.diff(2.0 * np.sin(0.1 * t))).sum()
    np.testing.assert_allclose(out["usv3"]["total_variation"][0], tv_x, rtol=1e-9)


def test_rejects_unsupported_scenario():
    env = auv_marl.make_env("training_small")
    env.reset(seed=0)
    policy = make_policy("drpsc")
    models = {g.model.name for g in env.spec_core.groups}
    if models <= {"auv5", "usv3"}:
        pytest.skip("training_small uses supported vehicles")
    with pytest.raises(ValueError, match="not supported"):
        policy.reset(env, 0)


@pytest.fixture(scope="module")
def table():
    from auv_marl.evaluation.reproduce_drpsc import reproduce

    return reproduce(steps=2500, workers=1)  # 25 s, all three controllers, both levels


def _usv_axes(result):
    return [(a, x) for a, axes in result["convergence_time_s"]["drpsc"].items()
            if not a.startswith("auv") for x in axes]


@pytest.mark.slow
def test_table_auv_rho_convergence_ptso_inter_event(table):
    conv = table["convergence_time_s"]
    assert conv["drpsc"]["auv_1"]["rho"] < 20.0  # paper: 15 s (comparators 40 / 80 s)
    for other in ("ftsmc", "smc"):
        assert conv[other]["auv_1"]["rho"] > conv["drpsc"]["auv_1"]["rho"] + 5.0, other
    assert all(r < 0.01 for r in table["ptso_error_ratio_at_t_ob"]["drpsc"].values())
    for ctrl in ("drpsc", "ftsmc", "smc"):
        for chans in table["min_inter_event_s"][ctrl].values():
            assert all(g is not None and g > 0 for g in chans.values())


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="not reproduced on one axis: from §5.1's initial "
                   "states FTSMC's usv_5 y settles at 2.79 s, DRPSC's at 3.24 s "
                   "(docs/baselines/drpsc.md)")
def test_table_usv_convergence_faster(table):
    conv = table["convergence_time_s"]
    for agent, axis in _usv_axes(table):
        for other in ("ftsmc", "smc"):
            assert conv["drpsc"][agent][axis] < conv[other][agent][axis], (agent, axis, other)


@pytest.mark.slow
def test_table_usv_rmse_grows_less(table):
    for agent, axis in _usv_axes(table):
        growth = {c: table["rmse_large"][c][agent][axis] - table["rmse_normal"][c][agent][axis]
                  for c in ("drpsc", "ftsmc", "smc")}
        assert growth["drpsc"] < min(growth["ftsmc"], growth["smc"]), (agent, axis, growth)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="not reproduced: following f_u alone needs >= 17 % on "
                   "AUV tau_u with the paper's xi_1, xi_2, and the comparators' USV tau_x/tau_y "
                   "are far less active than the paper's (docs/baselines/drpsc.md)")
def test_table_transmissions_paper_claim(table):
    pct = table["transmission_pct"]
    for agent, chans in pct["drpsc"].items():
        for ch, value in chans.items():
            assert value <= 10.0
            assert value <= 0.5 * min(pct["ftsmc"][agent][ch], pct["smc"][agent][ch])
