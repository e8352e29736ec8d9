"""DRPSC (Liu et al., JMSE 2025, 13, 1428): parity of the engine run with the env's host
episode, unit checks of the parts, and the paper's closed-loop claims as rates over
perturbed starts.

Every closed-loop claim is evaluated on each of ``STARTS`` (10 episode seeds, followers'
initial positions jittered by 1e-6 m, each seed with its own model-uncertainty draw) and
asserted to hold in at least ``NEED`` of them; the do-nothing policy (no input reaches the
plant, nothing is transmitted, the leader estimate stays at χ̂(0)), run from the same starts
in the same batch, must fail the same assertion. Claims the reproduction does not meet are
asserted on their measured side, with the reason, so that neither outcome rests on one
trajectory.
"""

from __future__ import annotations

import numpy as np
import pytest

import auv_marl
import auv_marl.baselines.drpsc  # noqa: F401
from auv_marl.baselines.drpsc.policy import team_controller
from auv_marl.baselines.drpsc.triggers import MemoryTrigger, RelativeTrigger
from auv_marl.baselines.policy import list_policies, make_policy
from auv_marl.evaluation.reproduce_drpsc import (
    COMPARATORS,
    cells_below,
    claim_holds,
    claim_status,
    disturbance_variation_events,
    events_lower_bound,
    make_scenario_env,
    run_starts,
    simulate,
    usv_axis_faster,
)
from auv_marl.evaluation.spread import PerturbedStarts
from auv_marl.rollout import run_episode

PARITY_STEPS = 100  # one compiled chunk of the engine run (reproduce_drpsc.CHUNK)
RATE_STEPS = 2500  # 25 s: past the AUV's settling (paper: 15 s) and every USV transient
STARTS = PerturbedStarts(n=10, jitter=1e-6)
NEED = 9  # a claim must hold in >= NEED of the STARTS
PAIRS = {"drpsc": ("drpsc", "memory"), "smc": ("smc", "relative"),
         "ftsmc": ("ftsmc", "relative")}


def _env_trace(name: str, scale: float, steps: int, backend: str = "numpy"):
    """The env's host episode (``rollout.run_episode``, seed 0) under the Policy ``name``:
    held commands and stacked vehicle states per step."""
    env = make_scenario_env(scale, steps)
    policy = make_policy(name, backend=backend)
    held, states = [], []

    def record(env, infos):
        held.append(policy.held())
        states.append(np.concatenate([x.ravel() for x in env.core_state.groups]))

    run_episode(env, policy, 0, steps, hooks=[record])
    return np.array(held), np.array(states), policy


@pytest.fixture(scope="module")
def env_numpy():
    return {scale: _env_trace("drpsc", scale, PARITY_STEPS) for scale in (1.0, 5.0)}


@pytest.fixture(scope="module")
def runs():
    """Every controller from the STARTS at ×1 and ×5 for RATE_STEPS, DRPSC with the
    do-nothing policy, and DRPSC's parity runs (seed 0, no jitter, PARITY_STEPS).

    One compile per controller: the starts run one after another through the compiled
    chunk the parity runs use (``vectorize=False``; cheaper to compile than ``vmap`` for
    runs this short, docs/baselines/drpsc.md).
    """
    plain = make_scenario_env(1.0, PARITY_STEPS)
    team = team_controller(plain.spec_core, *PAIRS["drpsc"])
    out = {"parity": {s: simulate(plain.spec_core, team, PARITY_STEPS, scale=s)
                      for s in (1.0, 5.0)}}
    out["drpsc"] = run_starts("drpsc", RATE_STEPS, STARTS, do_nothing=True, team=team,
                              vectorize=False)
    for name in COMPARATORS:
        out[name] = run_starts(name, RATE_STEPS, STARTS, vectorize=False)
    return out


def _paired(runs, policy: str = "figures"):
    """Per start ``{controller: figures}``; ``policy="do_nothing"`` puts the do-nothing
    policy in DRPSC's place (the negative control)."""
    return [{"drpsc": runs["drpsc"][policy][k], **{c: runs[c]["figures"][k] for c in COMPARATORS}}
            for k in range(STARTS.n)]


def _holds(runs, claim: str, policy: str = "figures") -> int:
    """In how many of the STARTS ``claim`` (``reproduce_drpsc.CLAIMS``) holds."""
    return sum(claim_holds(f, claim) for f in _paired(runs, policy))


def test_policies_registered():
    assert {"drpsc", "drpsc_memoryless", "ftsmc", "smc"} <= set(list_policies())


def _check_parity(runs, env_runs):
    # The engine run of the reproduction (rollout.scan_from, the pure DRPSC controller, the
    # disturbance scaled by a traced factor) must follow the env's host episode under the
    # Policy step for step, at both levels (the 5x level is the env built with scale 5).
    for scale, (held, states, policy) in env_runs.items():
        (final, ctrl), trace = runs[scale]
        assert np.abs(held).max() > 1.0  # a live controller, not zeros
        np.testing.assert_allclose(trace.commands[:PARITY_STEPS], held, rtol=1e-9, atol=1e-9)
        if len(trace.commands) == PARITY_STEPS:
            run_states = np.concatenate([np.asarray(x).ravel() for x in final.groups])
            np.testing.assert_allclose(run_states, states[-1], rtol=1e-10, atol=1e-10)
            counts = np.concatenate([np.asarray(t.count) for t in ctrl.trigger])
            env_counts = np.concatenate([np.asarray(t.count) for t in policy.state.trigger])
            np.testing.assert_array_equal(counts, env_counts)
    assert np.abs(env_runs[5.0][0] - env_runs[1.0][0]).max() > 1e-3  # the level matters


def test_engine_run_matches_the_host_episode(runs, env_numpy):
    _check_parity(runs["parity"], env_numpy)


def test_starts_take_the_env_reset_with_its_jitter(runs):
    # The loop starts from env.reset: seed 0 with 1e-6 m jitter starts 1e-6 m away from seed
    # 0 without it (the jitter is drawn after the model draw, so the plants are the same).
    jittered = runs["drpsc"]["first_errors"][0]
    plain = runs["parity"][1.0][1].errors[0]
    assert 0 < np.abs(jittered - plain).max() < 1e-5


@pytest.mark.slow
@pytest.mark.parametrize("name", ["smc", "ftsmc"])
def test_engine_run_matches_the_host_episode_comparators(name):
    env = make_scenario_env(1.0, PARITY_STEPS)
    team = team_controller(env.spec_core, *PAIRS[name])
    runs = {s: simulate(env.spec_core, team, PARITY_STEPS, scale=s) for s in (1.0, 5.0)}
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


def test_usvs_settle_within_5s_rate(runs):
    # Paper: the USVs converge within 3–5 s. Every USV axis of DRPSC settles (|e| <= 0.05
    # for the rest of the 25 s run) within 5 s; the do-nothing policy never settles.
    assert _holds(runs, "usv_settle_within_5s") >= NEED
    assert _holds(runs, "usv_settle_within_5s", "do_nothing") < NEED


def test_auv_rho_settles_first_rate(runs):
    # Paper: DRPSC's AUV converges in 15 s, the comparators in 40 / 80 s.
    assert _holds(runs, "auv_rho_faster") >= NEED
    assert _holds(runs, "auv_rho_faster", "do_nothing") < NEED


def _upright_on_the_dive(final, ends) -> bool:
    pitch = final[0][0, 3]
    rho0, rho1 = ends[0][0, 0], ends[1][0, 0]
    return bool(abs(pitch) < np.pi / 2 and abs(pitch - np.arctan2(0.1, 0.16)) < 0.3
                and rho1 < 0.7 * rho0)


def test_auv_stays_upright_and_on_the_dive_rate(runs):
    # From the YAML's earlier start (level, 0.5 m above the leader) the saturated start
    # pitched the AUV through θ = π/2; it then flew inverted. From §5.1's start it must end
    # the run upright near the dive's pitch atan(0.1 / 0.16), with ρ well down from its
    # start. The do-nothing AUV ends level (θ ≈ 0) and falls behind.
    out = runs["drpsc"]
    for final, ends, need in (("final", "ends", True),
                              ("do_nothing_final", "do_nothing_ends", False)):
        count = sum(_upright_on_the_dive(f, e) for f, e in zip(out[final], out[ends]))
        assert (count >= NEED) == need, (final, count)


def test_ptso_error_below_one_percent_by_t_ob_rate(runs):
    # Theorem 1: the PTSO error is below 1 % of its initial value by T_ob = 5 s. The
    # do-nothing estimate (stays at χ̂(0)) does not get there.
    assert _holds(runs, "ptso_below_1pct") >= NEED
    assert _holds(runs, "ptso_below_1pct", "do_nothing") < NEED


def test_min_inter_event_positive_rate(runs):
    # Zeno-free triggering: every channel of every controller transmits (>= 2 events) with a
    # positive minimum inter-event time; the do-nothing policy transmits nothing. DRPSC's
    # METM also skips samples on every channel (FTSMC's AUV channels fire on nearly all).
    assert _holds(runs, "min_inter_event_positive") >= NEED
    assert _holds(runs, "min_inter_event_positive", "do_nothing") < NEED
    skips = [all(n < 0.9 * RATE_STEPS for chans in f["transmissions"].values()
                 for n in chans.values()) for f in runs["drpsc"]["figures"]]
    assert sum(skips) >= NEED


def test_usv_rmse_grows_less_rate(runs):
    # Paper (Table 4): DRPSC's RMSE grows less from the paper's disturbance to ×5.
    assert _holds(runs, "usv_rmse_grows_less") >= NEED
    assert _holds(runs, "usv_rmse_grows_less", "do_nothing") < NEED


REPRODUCED_USV_AXES = [(f"usv_{i}", x) for i in range(2, 6) for x in ("x", "y", "psi")
                       if (i, x) not in ((4, "y"), (5, "y"))]


@pytest.mark.parametrize("agent,axis", REPRODUCED_USV_AXES)
def test_usv_axis_settles_first_rate(runs, agent, axis):
    # Paper (Table 4): DRPSC converges faster than FTSMC and SMC on every USV axis.
    assert sum(usv_axis_faster(f, agent, axis) for f in _paired(runs)) >= NEED
    assert sum(usv_axis_faster(f, agent, axis) for f in _paired(runs, "do_nothing")) < NEED


def test_usv5_y_settles_first_not_reproduced(runs):
    """Not reproduced: FTSMC's usv_5 y settles before DRPSC's from (nearly) every start.

    DRPSC tracks the PTSO's leader estimate within about a second, so until the estimate
    has converged (T_ob = 5 s) DRPSC's true y error is the estimate's error; FTSMC's slower
    approach from the other side partly cancels it and enters the band earlier. usv_4 y is
    split by the start and only reported (docs/baselines/drpsc.md: rates and the trace).
    """
    faster = sum(usv_axis_faster(f, "usv_5", "y") for f in _paired(runs))
    assert faster <= STARTS.n - NEED
    assert _holds(runs, "usv_faster_every_axis") <= STARTS.n - NEED


def test_transmission_claims_not_reproduced(runs):
    """Not reproduced: DRPSC's AUV τ_u transmits on more than 10 % of samples.

    Reason: a held command that cancels f_u = 2 sin(0.8t) cos(0.2t) needs at least
    (TV(f_u) − 2θP)/(θ + δ) events (``events_lower_bound``), 11.9 % of the 350 s run's
    samples with §5.1's ξ₁ = 0.005, ξ₂ = 0.0002 and DRPSC's max|τ_E| ≈ 8 N
    (``test_events_lower_bound_matches_the_independent_estimate``). Over the 5 s after 20 s
    of these 25 s runs the bound is below 10 % (a short window has few samples per turning
    point), so here the claim is asserted on its measured side only, with DRPSC's rate at
    or above the bound. The "half of the comparators'" claim fails on the same channel
    (SMC needs the same events) and on the USVs' τ_x, τ_y, which our comparators (sharing
    DRPSC's gains) use less.
    """
    steady = [f["tau_u_steady_pct"]["auv_1"] for f in runs["drpsc"]["figures"]]
    assert sum(0.0 < s["needed"] <= s["measured"] for s in steady) >= NEED
    assert sum(s["measured"] > 10.0 for s in steady) >= NEED
    assert _holds(runs, "transmissions_at_most_10pct") <= STARTS.n - NEED
    assert _holds(runs, "transmissions_at_most_half") <= STARTS.n - NEED


def test_control_sd_and_rmse_claims_not_reproduced(runs):
    """Not reproduced ([DRPSC] §5.2, Table 4): "smaller control SD" and "lower RMSE at the
    normal disturbance level" fail in ≥ 9 of 10 starts, each asserted on its measured side
    with the measured reason: FTSMC's applied-input SD is below DRPSC's on ≥ 7 of the 12
    USV channels and usv_5's τ_y SD under DRPSC is more than twice FTSMC's; FTSMC's RMSE
    at ×1 is below DRPSC's on ≥ 7 of the 12 USV axes (docs/baselines/drpsc.md)."""
    paired = _paired(runs)
    assert _holds(runs, "control_sd_smaller") <= STARTS.n - NEED
    assert _holds(runs, "rmse_lower_normal") <= STARTS.n - NEED
    for fig in ("control_sd", "rmse_normal"):
        lower = [cells_below(f, fig, than=("drpsc",), vehicles="usv", subject="ftsmc")
                 for f in paired]
        assert all(total == 12 for _, total in lower)
        assert sum(k >= 7 for k, _ in lower) >= NEED, (fig, lower)
    ratio = [f["drpsc"]["control_sd"]["usv_5"]["tau_y"] / f["ftsmc"]["control_sd"]["usv_5"]
             ["tau_y"] for f in paired]
    assert sum(r > 2.0 for r in ratio) >= NEED, ratio
    assert claim_status(_holds(runs, "rmse_lower_normal"), STARTS.n) == "not reproduced"


def test_events_lower_bound_matches_the_independent_estimate():
    """The closed form (TV − 2θP)/(θ + δ) on the printed f_u over the 350 s run, with θ =
    0.005 · 8.02 + 0.0002 = 0.0403 N (DRPSC's max|τ_E| after 20 s, docs/baselines/drpsc.md),
    against the independent estimate (244 − 2·0.0403·111)/(0.0403 + 0.016) ≈ 4,180 events
    ≈ 11.9 % of 35,000 samples; and its parts: TV 244 N, 111 turning points, δ 0.016 N."""
    steps = 35_000
    t = np.arange(steps + 1) * 0.01
    f = 2.0 * np.sin(0.8 * t) * np.cos(0.2 * t)
    b = events_lower_bound(f, 0.005, 8.02, 0.0002)
    assert b["turning_points"] == 111
    assert b["total_variation"] == pytest.approx(244.0, abs=0.5)
    assert b["max_step_change"] == pytest.approx(0.016, abs=5e-5)
    assert b["threshold"] == pytest.approx(0.0403, rel=1e-12)
    independent = (244.0 - 2 * 0.0403 * 111) / (0.0403 + 0.016)
    assert b["events"] == pytest.approx(independent, rel=5e-3)
    assert 100 * b["events"] / steps == pytest.approx(11.9, abs=0.05)
    assert b["naive"] > 1.4 * b["events"]  # the naive TV/θ (17.3 %) overstates it


@pytest.mark.parametrize("memory", [False, True])
def test_events_lower_bound_holds_for_a_command_that_cancels_f(memory):
    """Brute force: the §5.1 AUV trigger (memoryless relative rule, and METM with ξ₃, ξ₄ and
    Λ = 1 s) offered τ̄ = f_u + c for 60 s, c = 0, 3, 6 N, transmits at least the closed-form
    bound with θ = ξ₁ max|τ̄| + ξ₂; the bound is not vacuous (> 5 % of the samples for c = 6,
    where the naive TV/θ is ≈ 7 points above it)."""
    steps = 6000
    t = np.arange(steps + 1) * 0.01
    c = np.array([0.0, 3.0, 6.0])
    tau = (2.0 * np.sin(0.8 * t) * np.cos(0.2 * t))[:, None] + c[None, :]
    trig = (MemoryTrigger(0.005, 0.0002, 0.2, 0.05, 1.0, (1, 3), 0.01) if memory
            else RelativeTrigger(0.005, 0.0002, (1, 3), 0.01))
    for k, value in enumerate(tau):
        trig.update(k, value[None, :])
    for j in range(3):
        b = events_lower_bound(tau[:, j], 0.005, np.abs(tau[:, j]).max(), 0.0002)
        assert trig.count[0, j] >= b["events"], (j, trig.count[0, j], b)
    b6 = events_lower_bound(tau[:, 2], 0.005, np.abs(tau[:, 2]).max(), 0.0002)
    assert b6["events"] > 0.05 * steps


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
    bound = events_lower_bound(2.0 * np.sin(0.8 * t) * np.cos(0.2 * t), 0.005, 8.0, 0.0002)
    np.testing.assert_allclose(auv["lower_bound_pct"][0], 100 * bound["events"] / steps)
    assert 0.0 < auv["lower_bound_pct"][0] < auv["events_pct"][0]
    assert auv["lower_bound_pct"][1:] == [0.0, 0.0] and auv["turning_points"][1:] == [0, 0]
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
