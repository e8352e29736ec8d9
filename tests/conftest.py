"""Shared test set-up: JAX pytree registration for the tests that jit or vmap core states."""

import pytest


@pytest.fixture(autouse=True, scope="session")
def _register_jax_pytrees():
    """Register comm/dynamics dataclasses as JAX pytrees once per test session."""
    from auv_marl.comm import register_jax_pytrees as register_comm
    from auv_marl.dynamics import register_jax_pytrees as register_dynamics

    register_comm()
    register_dynamics()
