"""Lyapunov backstepping tracking of the underactuated 5-DOF AUV (SPEC §5) on PT-ADRC."""

from __future__ import annotations

import pytest

import auv_marl
from auv_marl.baselines import lyapunov  # noqa: F401  (registers the policy)
from auv_marl.baselines.policy import make_policy
from auv_marl.cli import run_episode

STEPS = 400  # 4 s of the spiral dive (dt = 0.01 s)


def test_tracks_the_spiral_dive_and_zero_policy_does_not():
    env = auv_marl.make_env("pt_adrc_spiral_dive", max_steps=STEPS)
    tracked = run_episode(env, make_policy("lyapunov_backstepping"), seed=0)
    zero = run_episode(env, make_policy("zero"), seed=0)
    assert tracked["numerical_failure"] == ""
    assert tracked["final_formation_error"] < 1.5
    assert zero["final_formation_error"] > 1.5
    assert tracked["final_formation_error"] < 0.6 * zero["final_formation_error"]


def test_needs_auv5():
    env = auv_marl.make_env("empc_obstacle_free", max_steps=5)
    with pytest.raises(ValueError, match="auv5"):
        make_policy("lyapunov_backstepping").reset(env, 0)


def test_rejects_bad_delta():
    with pytest.raises(ValueError, match="delta"):
        make_policy("lyapunov_backstepping", delta=(0.1, 0.2))
