"""Seeded rollouts are identical step by step: in one process, across processes, after pickle."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import auv_marl

HERE = Path(__file__).parent


@pytest.mark.parametrize(
    ("scenario", "overrides", "steps"),
    [
        # several episodes: the unseeded resets continue the seeded RNG
        ("training_small", {"max_steps": 150}, 1000),
        # the richest randomness: model uncertainty, random initial poses, Gauss–Markov
        # current, Gilbert–Elliott loss, acoustic delays
        ("stress_hetero_16", {"max_steps": 300}, 500),
    ],
)
def test_same_seed_same_rollout_step_by_step(scenario, overrides, steps, helpers):
    a = helpers.rollout(auv_marl.make_env(scenario, **overrides), seed=7, steps=steps)
    b = helpers.rollout(auv_marl.make_env(scenario, **overrides), seed=7, steps=steps)
    assert sum(r[0] == "step" for r in a) == steps
    assert sum(r[0] == "reset" for r in a) >= 2
    assert len(a) == len(b)
    for k, (ra, rb) in enumerate(zip(a, b, strict=True)):
        helpers.assert_identical(ra, rb, f"record {k}")


def test_different_seeds_give_different_episodes(helpers):
    env_a, env_b = auv_marl.make_env("training_small"), auv_marl.make_env("training_small")
    a = helpers.rollout(env_a, seed=1, steps=20)
    b = helpers.rollout(env_b, seed=2, steps=20)
    assert helpers.digest(a) != helpers.digest(b)
    env_a.reset(seed=1)
    env_b.reset(seed=2)
    assert not np.array_equal(env_a.state(), env_b.state())  # random initial poses


def test_reset_with_a_seed_forgets_the_previous_episode(helpers):
    """A used env reset with seed s equals a fresh env reset with seed s (no leftover state)."""
    used = auv_marl.make_env("stress_hetero_16", max_steps=100)
    helpers.rollout(used, seed=3, steps=80, action_seed=5, kind="extreme")
    fresh = auv_marl.make_env("stress_hetero_16", max_steps=100)
    helpers.assert_identical(
        helpers.rollout(used, seed=11, steps=50), helpers.rollout(fresh, seed=11, steps=50)
    )


def test_trigger_mode_is_deterministic(helpers):
    make = lambda: auv_marl.make_env("training_small", action_mode="trigger", max_steps=80)  # noqa: E731
    helpers.assert_identical(
        helpers.rollout(make(), seed=4, steps=200), helpers.rollout(make(), seed=4, steps=200)
    )


SUBPROCESS_SCRIPT = textwrap.dedent(
    """
    import importlib.util, sys
    spec = importlib.util.spec_from_file_location("envs_conftest", sys.argv[1])
    helpers = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(helpers)
    import auv_marl
    env = auv_marl.make_env("stress_hetero_16", max_steps=120)
    print(helpers.digest(helpers.rollout(env, seed=21, steps=150, action_seed=3)))
    """
)


def test_same_seed_same_rollout_across_processes(helpers):
    digests = []
    for hash_seed in ("1", "2"):  # different str-hash seeds: no set/dict-order dependence
        result = subprocess.run(
            [sys.executable, "-c", SUBPROCESS_SCRIPT, str(HERE / "conftest.py")],
            capture_output=True, text=True, timeout=300,
            env={**os.environ, "PYTHONHASHSEED": hash_seed},
        )
        assert result.returncode == 0, result.stderr
        digests.append(result.stdout.strip().splitlines()[-1])
    here = helpers.digest(
        helpers.rollout(auv_marl.make_env("stress_hetero_16", max_steps=120), seed=21,
                        steps=150, action_seed=3)
    )
    assert digests[0] == digests[1] == here




@pytest.mark.parametrize("action_mode", ["control", "trigger"])
def test_pickle_round_trip_reproduces_the_future(action_mode, helpers):
    env = auv_marl.make_env("stress_hetero_16", action_mode=action_mode, max_steps=400)
    helpers.rollout(env, seed=5, steps=30, action_seed=1)
    clone = pickle.loads(pickle.dumps(env))
    assert clone is not env and clone.agents == env.agents
    helpers.assert_identical(clone.state(), env.state())
    rng_a, rng_b = np.random.default_rng(9), np.random.default_rng(9)
    for k in range(60):
        out_a = env.step(helpers.sample_actions(env, rng_a))
        out_b = clone.step(helpers.sample_actions(clone, rng_b))
        helpers.assert_identical(out_a, out_b, f"step {k} after unpickling")
    helpers.assert_identical(env.episode_metrics(), clone.episode_metrics())


def test_pickle_of_a_rendering_env_drops_the_renderer():
    env = auv_marl.make_env("training_small", render_mode="rgb_array", max_steps=10)
    env.reset(seed=0)
    env.render()
    clone = pickle.loads(pickle.dumps(env))
    assert clone.render().shape == env.render().shape


@pytest.mark.parametrize("scenario", ["pt_adrc_spiral_dive", "drpsc_auv_usv", "training_small"])
def test_initial_position_jitter_moves_positions_only_and_is_seeded(scenario):
    """Perturbed starts: x, y (z) move by at most the jitter, nothing else; 0 changes nothing."""
    def start(seed, **overrides):
        env = auv_marl.make_env(scenario, **overrides)
        env.reset(seed=seed)
        return env, [np.asarray(g).copy() for g in env.core_state.groups]

    env, base = start(4)
    _, zero = start(4, initial_position_jitter=0.0)
    _, moved = start(4, initial_position_jitter=1e-3)
    _, again = start(4, initial_position_jitter=1e-3)
    _, other = start(5, initial_position_jitter=1e-3)
    for group, b, z, m, a, o in zip(env.spec_core.groups, base, zero, moved, again, other):
        assert np.array_equal(b, z)
        assert np.array_equal(m, a), "same seed, same jitter: the same start"
        delta = m - b
        position = list(group.position_index)
        rest = [i for i in range(delta.shape[1]) if i not in position]
        assert np.all(delta[:, rest] == 0.0)
        assert 0 < np.max(np.abs(delta[:, position])) <= 1e-3
        if group.initial_states is not None:  # fixed starts: another seed, another draw
            assert not np.array_equal(m, o)


def test_initial_position_jitter_in_the_batched_jax_env():
    from auv_marl.envs.vector import BatchedFormationEnv

    plain = BatchedFormationEnv("pt_adrc_spiral_dive", n_envs=3, seed=0)
    jittered = BatchedFormationEnv("pt_adrc_spiral_dive", n_envs=3, seed=0,
                                   initial_position_jitter=1e-2)
    plain.reset(seed=0)
    jittered.reset(seed=0)
    delta = np.asarray(jittered.state.groups[0]) - np.asarray(plain.state.groups[0])
    assert np.all(delta[..., 3:] == 0.0)
    assert 0 < np.max(np.abs(delta[..., :3])) <= 1e-2 * (1 + 1e-6)
    assert not np.allclose(delta[0], delta[1]), "each copy draws its own perturbation"


@pytest.mark.parametrize("value", [-1e-6, float("nan"), float("inf")])
def test_initial_position_jitter_must_be_finite_and_non_negative(value):
    from auv_marl.config import ConfigError

    with pytest.raises(ConfigError, match="initial_position_jitter"):
        auv_marl.make_env("training_small", initial_position_jitter=value)
