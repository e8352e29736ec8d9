"""Cooperative path following with γ-only, event-triggered exchange ([LYAP-OPT])."""

from __future__ import annotations

import pytest

import auv_marl
from auv_marl.baselines import path_following  # noqa: F401  (registers the policy)
from auv_marl.baselines.policy import make_policy
from auv_marl.evaluation.spread import PerturbedStarts, rate
from auv_marl.rollout import run_episode

STEPS = 350
STARTS = PerturbedStarts()  # 10 episode seeds (loss draws too), initial positions jittered


def _runs(policy_fn):
    """One run per perturbed start: (env metrics, policy stats)."""
    env = auv_marl.make_env("coop_path_following", **STARTS.overrides())
    out = []
    for seed in STARTS.seeds:
        policy = policy_fn()
        metrics = run_episode(env, policy, seed=seed, steps=STEPS)
        out.append((metrics, policy.stats()))
    return out


def _cpf(**params):
    return lambda: make_policy("coop_path_following", transient_s=20.0, **params)


@pytest.fixture(scope="module")
def runs():
    return {"periodic": _runs(_cpf(periodic=1)), "event": _runs(_cpf(threshold=0.1)),
            "uncoordinated": _runs(_cpf(periodic=1, k_coord=0.0, k_wait=0.0)),
            "zero": _runs(lambda: make_policy("zero"))}


def _coordinated(stats, bound):
    rms = stats["coordination_rms_after_transient"]
    return rms is not None and rms < bound


def test_coordination_converges_with_few_messages(runs):
    """In ≥ 9 of 10 perturbed starts: coordination RMS after 20 s < 0.05 (periodic) and
    < 0.15 (event-triggered, about the trigger threshold), the event trigger sending < 20 % of
    the periodic messages (paired per start)."""
    holds = rate([_coordinated(p, 0.05) and _coordinated(e, 0.15)
                  and e["messages"] < 0.2 * p["messages"]
                  for (_, p), (_, e) in zip(runs["periodic"], runs["event"])])
    assert holds["holds"] >= 9, holds


def test_without_coordination_gammas_stay_apart(runs):
    """Negative control of the coordination claim: it fails in ≥ 9 of 10 starts."""
    apart = rate([not _coordinated(s, 0.15) and s["coordination_rms_after_transient"] > 1.0
                  for _, s in runs["uncoordinated"]])
    assert apart["holds"] >= 9, apart


def test_vehicles_reach_their_paths_and_zero_policy_does_not(runs):
    """Final formation error < 3 m (it contains the common along-path lag: γ̇ → v_d fixes no
    absolute time) in ≥ 9 of 10 starts; the zero policy (negative control) in ≤ 1."""
    reached = rate([m["final_formation_error"] < 3.0 for m, _ in runs["event"]])
    zero = rate([m["final_formation_error"] < 3.0 for m, _ in runs["zero"]])
    assert reached["holds"] >= 9, reached
    assert zero["holds"] <= 1, zero


def test_needs_kinematic_auvs():
    env = auv_marl.make_env("pt_adrc_spiral_dive", max_steps=5)
    with pytest.raises(ValueError, match="kinematic_auv"):
        make_policy("coop_path_following").reset(env, 0)


@pytest.mark.slow
def test_lyap_opt_reproduce_quick_reports_spread_and_claims():
    from auv_marl.evaluation.reproduce_lyap_opt import format_report, reproduce

    result = reproduce(quick=True)
    for key in ("clf_cbf", "path_following", "lyapunov", "spread", "claims"):
        assert key in result
    assert result["spread"]["collisions"]["clf_cbf(formation_pd)"]["n"] == 2
    assert result["claims"]["no_infeasible_qp"]["holds"] == 2
    assert "claims (starts in which the claim holds)" in format_report(result)
