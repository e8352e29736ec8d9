"""CLF–CBF filter around ``go_to_goal`` in scenario B: no ±a chattering of the heave input.

Diagnosis (docs/baselines/clf_cbf.md, "Chattering of w"): with the continuous-time CLF row
−eᵀR b + δ ≥ λV the solution far from the goal is the one-row relaxation
b = clip(b_nom − μ Rᵀe), μ = κδ ≈ 20–230 1/s, so w = −a·sign(e_z) as soon as |e_z| > a few
cm; at dt = 0.1 s each step moves z by a·dt = 0.2 m past the goal depth: a period-2 limit
cycle at the bounds. The default (discrete-time) CLF row is the tangent of the exact one-step
decrease at the box-constrained deadbeat input, whose heave component vanishes for
|e_z| ≤ a·dt.
"""

from __future__ import annotations

import numpy as np
import pytest

import auv_marl
from auv_marl.baselines import cbf, go_to_goal  # noqa: F401  (registers the policies)
from auv_marl.baselines.policy import make_policy
from auv_marl.evaluation.spread import PerturbedStarts, rate
from auv_marl.rollout import run_episode

GOALS = {"auv_1": [60.0, 33.0, -5.0], "auv_2": [60.0, 33.0, -5.0]}  # as in the reproduction
STEPS = 80
STARTS = PerturbedStarts()  # 10 episode seeds, initial positions jittered by 1e-6 m


def _heave_flips(seed: int = 0, **options) -> tuple[dict[str, int], dict]:
    """Run B for STEPS steps from a perturbed start; per follower, the steps where w jumps
    from ±a to ∓a."""
    env = auv_marl.make_env("empc_obstacles", **STARTS.overrides())
    policy = make_policy("clf_cbf", nominal="go_to_goal", nominal_params={"goals": GOALS},
                         **options)
    heave: dict[str, list[float]] = {}
    limits: dict[str, float] = {}
    inner = policy.filter_velocity

    def logged(view, b_nom, limit, p_ref, v_ref):
        b = inner(view, b_nom, limit, p_ref, v_ref)
        heave.setdefault(view.agent, []).append(float(b[2]))
        limits[view.agent] = float(limit[2])
        return b

    policy.filter_velocity = logged
    metrics = run_episode(env, policy, seed=seed, steps=STEPS)
    flips = {}
    for agent, w in heave.items():
        w, a = np.asarray(w), limits[agent]
        flips[agent] = int(np.sum(np.abs(np.diff(w)) > 2 * a - 1e-6))
    return flips, metrics


def test_continuous_time_clf_row_chatters():
    """The defect, kept reproducible behind ``discrete_clf=False``: > 20 flips per follower
    in ≥ 9 of 10 perturbed starts (122/149 in 400 steps at seed 0; ≈ 30 in 80). It is the
    negative control of the next test."""
    holds = rate([all(n > 20 for n in _heave_flips(seed, discrete_clf=False)[0].values())
                  for seed in STARTS.seeds])
    assert holds["holds"] >= 9, holds


def test_heave_input_does_not_chatter():
    """No flip, no collision, no infeasible QP in ≥ 9 of 10 perturbed starts."""
    def clean(seed):
        flips, metrics = _heave_flips(seed)
        return (all(n == 0 for n in flips.values()) and metrics["collisions"] == 0
                and metrics["policy_stats"]["infeasible_steps"] == 0)

    holds = rate([clean(seed) for seed in STARTS.seeds])
    assert holds["holds"] >= 9, holds


@pytest.mark.parametrize("seed", range(3))
def test_discrete_clf_row_is_the_tangent_of_the_one_step_decrease(seed):
    """Row value ≤ exact (V(p + dt(R b − v_ref) − p_ref) − V)/dt for every b (a relaxation of
    the sampled-data CLF condition, convex V), with equality at b* = clip(Rᵀ(v_ref − e/dt))."""
    rng = np.random.default_rng(seed)
    env = auv_marl.make_env("empc_obstacles")
    env.reset(seed=0)
    policy = make_policy("clf_cbf", nominal="go_to_goal", nominal_params={"goals": GOALS})
    policy.reset(env, 0)
    view = env.local_views()["auv_1"]
    limit = policy._limits["auv_1"][:3]
    p, dt = view.position, view.dt
    c, s = np.cos(view.heading), np.sin(view.heading)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    p_ref = p + rng.normal(size=3) * rng.choice([0.05, 1.0, 30.0], size=3)
    v_ref = rng.normal(size=3)
    a, b, _, keys = policy.constraints(view, p_ref, v_ref)
    row, rhs = a[keys.index(("clf",))], b[keys.index(("clf",))]
    e = p - p_ref

    def exact_rate(u):  # (V_{k+1} − V_k)/dt, V = ½‖e‖²
        e_next = e + dt * (rot @ u - v_ref)
        return 0.5 * (e_next @ e_next - e @ e) / dt

    def linear_rate(u):  # the row reads −(rate) + δ ≥ λV: rate = row·[−u, 0] + rhs − λV
        return -(row[:3] @ u) + (rhs - policy.clf_rate * 0.5 * e @ e)

    for u in rng.uniform(-limit, limit, size=(50, 3)):
        assert linear_rate(u) <= exact_rate(u) + 1e-9
    b_star = np.clip((v_ref - e / dt) @ rot, -limit, limit)
    assert linear_rate(b_star) == pytest.approx(exact_rate(b_star), abs=1e-9)
