"""Closed-loop claims of PT-ADRC (Yao et al., JMSE 2025, 13, 1607) as rates over perturbed starts.

``pt_adrc`` (default FxTD: Table 4's ×4, Remark 5) on ``pt_adrc_spiral_dive`` (T_c = 6 s,
T_p = 6√2 ≈ 8.49 s, 10 s runs) from 10 perturbed starts (episode seeds 0–9, followers'
initial positions moved by ≤ 1 µm): a saturated closed loop amplifies last-bit
floating-point differences, so a claim is stated as "holds in at least ``MIN_HOLDS`` of the
10 starts", never on one trajectory. The ``zero`` policy, measured the same way, must fail
every rate test (negative control).

The margins behind ``MIN_HOLDS`` = 9 are in docs/baselines/pt_adrc.md ("Rates over perturbed
starts"): settling times cluster well before T_p, the error after T_p and the ESO error at
T_p well below their thresholds, so one miss in ten is already far outside what was measured.
Comparators and the T_c sweep run longer and are marked ``slow``.
"""

import math

import numpy as np
import pytest

import auv_marl
from auv_marl.baselines.policy import make_policy
from auv_marl.baselines.pt_adrc import policy as _registered  # noqa: F401
from auv_marl.baselines.pt_adrc.observers import TDGains
from auv_marl.baselines.pt_adrc.utabf import SinusoidalBounds
from auv_marl.baselines.pt_adrc.virtual_point import virtual_point
from auv_marl.baselines.pure import ZeroController
from auv_marl.evaluation.reproduce_pt_adrc import (
    COMPARISON_STEPS,
    CONTROLLERS,
    FAST_TD_SCALE,
    HEADLINE_FIGURES,
    constraints_kept,
    error_below_after_tp,
    eso_converged,
    format_report,
    reproduce,
    run,
    run_cases,
    run_starts,
    settles_within,
    summarize,
    sweep_steps,
)
from auv_marl.evaluation.spread import PerturbedStarts, rate

T_C = 6.0
T_P = math.sqrt(2.0) * T_C
STEPS = 1000  # 10 s: T_p plus a 1.5 s window in which the error must stay < 0.01
STARTS = PerturbedStarts(n=10, jitter=1e-6)
MIN_HOLDS = 9  # of 10 (see the module docstring)


def _summaries(controller, steps: int = STEPS, t_p: float = T_P, **params) -> list[dict]:
    return [summarize(trace, t_p) for trace in run_starts(controller, steps, STARTS, **params)]




@pytest.fixture(scope="module")
def pt_runs():
    return _summaries("pt_adrc")


@pytest.fixture(scope="module")
def zero_runs():
    """The same measurement with τ ≡ 0 (measured with PT-ADRC's ℓ and output bounds)."""
    return _summaries(ZeroController())


def _rate(summaries, claim) -> dict:
    return rate([claim(s) for s in summaries])


def _assert_rate(pt_runs, zero_runs, claim, name):
    got, control = _rate(pt_runs, claim), _rate(zero_runs, claim)
    assert got["holds"] >= MIN_HOLDS, f"{name}: pt_adrc {got}"
    assert control["holds"] < MIN_HOLDS, f"{name}: the zero policy passes too ({control})"


def test_settles_within_tp(pt_runs, zero_runs):
    """Fig. 6 / Theorem 1: the formation error stays < 0.01 m from a time < T_p = 6√2 s."""
    _assert_rate(pt_runs, zero_runs, lambda s: settles_within(s, T_P), "settles within T_p")


def test_formation_error_below_001_after_tp(pt_runs, zero_runs):
    """Fig. 6: max over agents and t ∈ [T_p, 10 s] of the formation error < 0.01 m."""
    _assert_rate(pt_runs, zero_runs, error_below_after_tp, "error < 0.01 after T_p")


def test_output_constraints_never_violated(pt_runs, zero_runs):
    """Theorem 1 / Fig. 5: inside the time-varying tube at every step (and converged)."""
    _assert_rate(pt_runs, zero_runs, constraints_kept, "constraints kept")
    assert all(s["constraint_violations"] == 0 for s in pt_runs)  # the tube itself: all starts


def test_compiled_run_is_the_policy_on_the_env():
    """The compiled loop (jitted float64 pure controller) flies the ``pt_adrc`` Policy's
    FormationEnv episode: the same τ and virtual-point error per step, up to the last bits of
    the JAX math (150 steps: the saturated start, the unpinned followers' late start)."""
    steps, seed = 150, 3
    trace = run("pt_adrc", steps, seed=seed, jitter=STARTS.jitter)
    env = auv_marl.make_env("pt_adrc_spiral_dive", initial_position_jitter=STARTS.jitter)
    env.reset(seed=seed)
    policy = make_policy("pt_adrc")
    policy.reset(env, seed)
    for k in range(steps):
        env.step(policy.act(env.local_views()))
        state = env.core_state
        x1 = virtual_point(state.groups[0], policy.ell) - env.spec_core.formation.offsets(
            trace["t"][k], 0.0)
        np.testing.assert_allclose(trace["tau"][k], state.applied[0], rtol=0, atol=1e-9)
        np.testing.assert_allclose(trace["error"][k], np.linalg.norm(
            x1 - state.leader[:3], axis=1), rtol=0, atol=1e-9)
    assert trace["t"][-1] == steps * env.spec_core.dt and not trace["failure"]


def test_counter_detects_a_point_outside_the_tube():
    bounds = SinusoidalBounds()
    lower, upper = bounds.interval(5.0)
    assert np.all(bounds.violated(np.array([upper + 0.01]), 5.0))
    assert not np.any(bounds.violated(np.array([(lower + upper) / 2]), 5.0))


def test_eso_converged_before_tp(pt_runs, zero_runs):
    """Fig. 10 / Remark 5: ‖F̂ − F‖ at T_p below 5 % of its peak over the run."""
    _assert_rate(pt_runs, zero_runs, eso_converged, "ESO converged at T_p")


def test_inputs_within_saturation_and_ads_keeps_loop_stable(pt_runs, zero_runs):
    """|τ| ≤ 200 always; saturated early (the ADS is exercised); no numerical failure; the
    saturation has ended after T_p (rate, like the convergence it follows)."""
    assert all(s["max_abs_tau"] <= 200.0 + 1e-9 for s in pt_runs)
    assert all(not s["numerical_failure"] for s in pt_runs), [s["numerical_failure"]
                                                              for s in pt_runs]

    def exercised_then_released(s):
        return s["saturated_fraction_before_tp"] > 0.2 and s["saturated_fraction_after_tp"] < 0.05

    _assert_rate(pt_runs, zero_runs, exercised_then_released, "saturated, then released")


def test_reset_rejects_uncontrollable_scenarios():
    env = auv_marl.make_env("training_small")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="auv5"):
        make_policy("pt_adrc").reset(env, 0)
    chain = [[0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]
    broken = [[0, 0, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 1, 0]]
    cases = [({"adjacency": chain, "pinning": [0, 0, 0, 0]}, "pinned"),
             ({"adjacency": broken, "pinning": [1, 0, 0, 0]}, "spanning tree")]
    for graph, message in cases:
        env = auv_marl.make_env("pt_adrc_spiral_dive",
                                comm={"channels": [{"name": "state", "graph": graph}]})
        env.reset(seed=0)
        for name in ("pt_adrc", "adrc", "fixed_time"):
            with pytest.raises(ValueError, match=message):
                make_policy(name).reset(env, 0)


@pytest.mark.slow
def test_proposed_more_accurate_than_comparators():
    """Figs. 7–8: pt_adrc's RMSE after T_p below each comparator's, paired per start (the
    reproduction's 20 s runs; the same FxTD for all three). Reproduced as a rate with a small
    margin (docs/baselines/pt_adrc.md: ≈ 1.3× against ADRC in 10 of 10 starts, ≈ 1.1×
    against fixed-time in 8 of 10), so the levels are per comparator: at the measured
    rates the chance of falling below them is ≈ 1 %."""
    runs = run_cases([(name, {}, COMPARISON_STEPS) for name in CONTROLLERS], STARTS)
    pt, *others = ([summarize(trace, T_P) for trace in traces] for traces in runs)
    for name, other, least in zip(CONTROLLERS[1:], others, (7, 5)):
        better = rate([a["rmse_after_tp"] < b["rmse_after_tp"] for a, b in zip(pt, other)])
        assert better["holds"] >= least, (name, better)


@pytest.mark.slow
def test_settling_within_2tc_at_tc_12_with_a_fast_enough_td():
    """Theorem 1's T_p < 2T_c for T_c = 12 once T_td < T_p (Remark 5: the FxTD ×4)."""
    t_c = 12.0
    rows = _summaries("pt_adrc", sweep_steps(t_c), math.sqrt(2.0) * t_c, t_c=t_c,
                      td=TDGains().time_scaled(FAST_TD_SCALE))
    within = rate([settles_within(s, 2 * t_c) for s in rows])
    assert within["holds"] >= MIN_HOLDS, within
    assert all(s["max_abs_tau"] <= 200.0 + 1e-9 for s in rows)


@pytest.mark.slow
def test_tc_3_bound_is_not_met_under_saturation():
    """T_c = 3 (FxTD ×4): the bound 2T_c = 6 s is *not* reproduced (a non-reproduced claim,
    stated as a rate). Remark 6: a small T_c raises the gains of (14), (25) until the ±200
    actuators cannot follow; with k doubled the last agents of the chain stay in a saturated
    surge limit cycle past 6 s (docs/baselines/pt_adrc.md). Asserted: it settles before 2T_c
    in fewer than half of the starts, but it does settle within the 12 s run in ≥ 9 of 10."""
    t_c = 3.0
    rows = _summaries("pt_adrc", sweep_steps(t_c), math.sqrt(2.0) * t_c, t_c=t_c,
                      td=TDGains().time_scaled(FAST_TD_SCALE))
    within = rate([settles_within(s, 2 * t_c) for s in rows])
    assert within["holds"] < 5, within
    settled = rate([settles_within(s, sweep_steps(t_c) * 0.01) for s in rows])
    assert settled["holds"] >= MIN_HOLDS, settled
    assert all(not s["numerical_failure"] for s in rows)


@pytest.mark.slow
def test_reproduce_reports_spread_and_rates_per_start():
    result = reproduce(quick=True, starts=PerturbedStarts(n=2, jitter=1e-6, first_seed=3))
    assert result["starts"]["seeds"] == [3, 4]
    for figure in HEADLINE_FIGURES:
        for name in ("pt_adrc", "adrc", "fixed_time"):
            entry = result["spread"][figure][name]
            assert entry["n"] == 2 and len(entry["values"]) == 2
            assert result["controllers"][name][figure] == entry["median"]
    for per in result["rates"].values():
        assert all(r["n"] == 2 for r in per.values())
    assert set(result["rates"]["settles_within_2Tc"]) == {
        f"{key}:{tc:g}" for key in ("t_c_sweep", "t_c_sweep_fast_td") for tc in (3, 6, 12)}
    text = format_report(result)
    assert "median [min–max]" in text and "settles_within_T_p" in text
