"""Shared fixtures of the baseline tests."""

import numpy as np
import pytest

import auv_marl
from auv_marl import functional
from auv_marl.baselines import make_policy
from auv_marl.baselines.pure import make_pure_controller


def _random_projection_qp(rng: np.random.Generator, max_n: int = 6, max_m: int = 6) -> tuple:
    """One random problem for ``solve_projection_qp``: (x0, w, a, b, lower, upper).

    2 ≤ n < max_n variables, 0 ≤ m < max_m rows; weights non-uniform in 70 % of the draws,
    each bound finite with probability 0.7 (so infeasible problems occur too).
    """
    n, m = int(rng.integers(2, max_n)), int(rng.integers(0, max_m))
    w = rng.uniform(0.2, 5, n) if rng.random() < 0.7 else np.ones(n)
    x0 = 3 * rng.normal(size=n)
    a = rng.normal(size=(m, n))
    b = rng.normal(size=m) * 3
    lower = np.where(rng.random(n) < 0.7, -rng.uniform(0.5, 2, n), -np.inf)
    upper = np.where(rng.random(n) < 0.7, rng.uniform(0.5, 2, n), np.inf)
    return x0, w, a, b, lower, upper


@pytest.fixture
def random_projection_qp():
    """The random projection-QP generator (``rng, max_n=6, max_m=6`` → problem tuple)."""
    return _random_projection_qp


def _policy_and_pure_episodes(scenario: str, policy: str, pure_name: str, steps: int,
                              seed: int) -> tuple:
    """The same episode flown by a Policy (FormationEnv) and by its pure controller.

    The pure controller steps ``functional.step_controls`` from the same seeded reset, its
    commands passed through the float32 action cast a Policy's actions get (the action
    space is float32). Returns ``(env, policy, final EnvState, final policy state, last
    transmit flags)``.
    """
    env = auv_marl.make_env(scenario)
    host = make_policy(policy) if isinstance(policy, str) else policy
    env.reset(seed=seed)
    host.reset(env, seed)
    spec, pure = env.spec_core, make_pure_controller(pure_name)
    rng = np.random.default_rng(seed)
    state, _ = functional.reset(spec, rng)
    policy_state = pure.init(spec, state, np)
    transmit = None
    for _ in range(steps):
        env.step(host.act(env.local_views()))
        controls, transmit, policy_state = pure.act(spec, state, policy_state, rng, np)
        as_actions = tuple((u / g.input_limit).astype(np.float32).astype(float) * g.input_limit
                           for u, g in zip(controls, spec.groups))
        state, *_ = functional.step_controls(spec, state, as_actions, transmit, rng)
    return env, host, state, policy_state, transmit


@pytest.fixture
def policy_and_pure_episodes():
    """``(scenario, policy, pure_name, steps, seed)`` → both episodes (see the helper)."""
    return _policy_and_pure_episodes
