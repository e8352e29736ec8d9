"""Shared fixtures of the baseline tests."""

import numpy as np
import pytest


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
