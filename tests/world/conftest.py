"""Shared fixtures for the world tests."""

import numpy as np
import pytest


@pytest.fixture
def jnp64():
    """jax.numpy with 64-bit floats enabled for the duration of one test."""
    jax = pytest.importorskip("jax")
    import jax.numpy as jnp

    with jax.enable_x64(True):
        yield jnp


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
