"""Backstepping comparator (Wang et al., JMSE, §5.1): unsaturated violates the bounds,
saturated does not; the closed-loop claims as rates over 10 perturbed starts of scenario A."""

import numpy as np
import pytest

import auv_marl
from auv_marl.baselines import make_policy
from auv_marl.baselines.backstepping import unbounded_env
from auv_marl.evaluation.spread import PerturbedStarts

STEPS = 40
STARTS = PerturbedStarts(n=10)  # seeds 0–9, initial positions ± 1e-6 m
BOUNDS = np.array([2.0, 2.0, 2.0, 1.0])


def _runs(policy, env_factory=auv_marl.make_env, **params):
    """Scenario A from each perturbed start: (episode metrics, applied inputs (steps, n, 4))."""
    out = []
    env = env_factory("empc_obstacle_free", max_steps=STEPS, **STARTS.overrides())
    pol = make_policy(policy, **params)
    for seed in STARTS.seeds:
        env.reset(seed=seed)
        pol.reset(env, seed)
        applied = []
        while env.agents:
            env.step(pol.act(env.local_views()))
            applied.append(np.concatenate(env.core_state.applied))
        metrics = env.episode_metrics()
        metrics["policy_stats"] = pol.stats()
        out.append((metrics, np.asarray(applied)))
    return out


def test_unsaturated_violates_speed_limits_and_converges():
    """In ≥ 9 of 10 starts: > 5 over-bound commands, a peak > 3× a, error < 0.5 m at 4 s."""
    holds = [sum(m["policy_stats"]["speed_violations"].values()) > 5
             and max(m["policy_stats"]["peak_bound_ratio"].values()) > 3.0
             and m["final_formation_error"] < 0.5 for m, _ in _runs("backstepping",
                                                                   unbounded_env)]
    assert sum(holds) >= 9, holds


def test_saturated_respects_bounds():
    """Structural (the policy clips before the env does): every applied input in bounds."""
    for m, applied in _runs("backstepping_saturated")[:3]:
        assert sum(m["policy_stats"]["speed_violations"].values()) == 0
        assert np.all(np.abs(applied) <= BOUNDS + 1e-9)


def test_zero_policy_does_not_converge():
    """The negative control of the convergence claims: the zero policy fails them everywhere."""
    holds = [m["final_formation_error"] < 0.5 for m, _ in _runs("zero")]
    assert sum(holds) <= 1, holds


def test_rejects_wrong_model():
    env = auv_marl.make_env("pt_adrc_spiral_dive")
    with pytest.raises(ValueError, match="kinematic_auv"):
        make_policy("backstepping", env)


def test_norm_saturation_bounds_the_speed_vector():
    """Assumption 1 read as ‖[u, v, w]‖ ≤ a: the applied speed vector stays in the ball and is
    saturated at first, |r| ≤ r̄ (structural); the formation still converges (error < 0.5 m
    at 4 s) in ≥ 9 of 10 starts (docs/baselines/backstepping.md)."""
    runs = _runs("backstepping_saturated", saturation="norm")
    for _, applied in runs:
        speeds = np.linalg.norm(applied[..., :3], axis=-1)
        assert np.max(speeds) <= 2.0 + 1e-6 and np.max(speeds) > 1.9
        assert np.max(np.abs(applied[..., 3])) <= 1.0 + 1e-9
    assert sum(m["final_formation_error"] < 0.5 for m, _ in runs) >= 9


def test_rejects_unknown_saturation():
    with pytest.raises(ValueError, match="saturation"):
        make_policy("backstepping_saturated", saturation="box")


def test_literal_saturation_misses_where_clipping_converges():
    """§5.1 read literally (over-limit → +bound, sign lost) loses the formation (Fig. 7c): in
    ≥ 9 of 10 starts the literal reading ends > 5 m off while the clip reaches < 0.5 m."""
    literal = _runs("backstepping_saturated", saturation="literal")
    clipped = _runs("backstepping_saturated")
    for m, _ in literal:
        assert sum(m["policy_stats"]["speed_violations"].values()) == 0
    holds = [lit["final_formation_error"] > 5.0 and clip["final_formation_error"] < 0.5
             for (lit, _), (clip, _) in zip(literal, clipped)]
    assert sum(holds) >= 9, holds
