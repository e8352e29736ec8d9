"""Shared helpers for the FormationEnv tests: seeded rollouts and exact comparisons."""

from __future__ import annotations

import hashlib
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

import auv_marl

SCENARIOS = auv_marl.list_scenarios()
FAST_STEPS = 60  # max_steps override that keeps the API tests fast


def sample_actions(env, rng: np.random.Generator, kind: str = "random") -> dict:
    """One action per live agent: uniform in the box, or a random corner (every entry ±1)."""
    actions = {}
    for agent in env.agents:
        space = env.action_space(agent)
        if not hasattr(space, "shape") or space.shape in ((), None):
            actions[agent] = int(rng.integers(0, 2))
        elif kind == "extreme":
            actions[agent] = rng.choice([-1.0, 1.0], size=space.shape).astype(np.float32)
        else:
            actions[agent] = rng.uniform(-1.0, 1.0, size=space.shape).astype(np.float32)
    return actions


def rollout(env, seed: int, steps: int, action_seed: int = 0, kind: str = "random",
            reset_seed_each_episode: bool = False) -> list:
    """``steps`` env steps from ``reset(seed)``; resets (unseeded) when an episode ends.

    Returns a list of records ``("reset", obs, infos)`` / ``("step", actions, obs, rewards,
    terminations, truncations, infos)``.
    """
    rng = np.random.default_rng(action_seed)
    obs, infos = env.reset(seed=seed)
    records = [("reset", obs, infos)]
    for _ in range(steps):
        if not env.agents:
            obs, infos = env.reset(seed=seed if reset_seed_each_episode else None)
            records.append(("reset", obs, infos))
        actions = sample_actions(env, rng, kind)
        records.append(("step", actions, *env.step(actions)))
    return records


def assert_identical(a, b, path: str = "root") -> None:
    """Exact structural equality (arrays bit-for-bit, floats with ==, NaN == NaN)."""
    if isinstance(a, dict):
        assert isinstance(b, dict), f"{path}: dict vs {type(b).__name__}"
        assert list(a) == list(b), f"{path}: keys {list(a)} != {list(b)}"
        for key in a:
            assert_identical(a[key], b[key], f"{path}[{key!r}]")
    elif isinstance(a, (list, tuple)):
        assert type(a) is type(b) and len(a) == len(b), f"{path}: {a!r} != {b!r}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_identical(x, y, f"{path}[{i}]")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray), f"{path}: array vs {type(b).__name__}"
        assert a.dtype == b.dtype and a.shape == b.shape, (
            f"{path}: {a.dtype}{a.shape} vs {b.dtype}{b.shape}"
        )
        assert np.array_equal(a, b, equal_nan=True), f"{path}: arrays differ"
    elif isinstance(a, float) and math.isnan(a):
        assert isinstance(b, float) and math.isnan(b), f"{path}: nan vs {b!r}"
    else:
        assert type(a) is type(b) and a == b, f"{path}: {a!r} != {b!r}"


def _canonical(value):
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if isinstance(value, np.ndarray):
        return {"dtype": str(value.dtype), "shape": list(value.shape), "hex": value.tobytes().hex()}
    if isinstance(value, (float, np.floating)):
        return float(value).hex()
    if isinstance(value, np.integer):
        return int(value)
    return value


def digest(records) -> str:
    """SHA-256 of a rollout (exact: floats by their hex representation)."""
    text = json.dumps(_canonical(records), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


@pytest.fixture
def helpers():
    """The helpers above, for test modules (conftest functions are not importable)."""
    return SimpleNamespace(
        sample_actions=sample_actions, rollout=rollout, assert_identical=assert_identical,
        digest=digest, SCENARIOS=SCENARIOS, FAST_STEPS=FAST_STEPS,
    )
