"""Shared fixtures for the dynamics tests."""

import dataclasses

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
    return np.random.default_rng(20240601)


def random_state(model, n, rng):
    """Random (n, state_dim) state with |θ| ≤ 0.6 rad and moderate velocities."""
    x = rng.uniform(-1.0, 1.0, size=(n, model.state_dim))
    scale = np.ones(model.state_dim)
    scale[:3] = 20.0  # positions (usv3: x, y, ψ; ψ scaled below)
    if model.name in ("double_integrator_auv", "auv5", "auv5_full"):
        scale[3] = 0.6  # θ
        scale[4] = np.pi  # ψ
    elif model.name == "kinematic_auv":
        scale[3] = np.pi
    elif model.name == "usv3":
        scale[2] = np.pi
    return x * scale


def random_inputs(model, params, n, rng):
    """(tau, disturbance, current) inside the model's limits."""
    lim = model.input_limit(params)
    tau = rng.uniform(-1.0, 1.0, size=(n, model.input_dim)) * lim
    dist = rng.uniform(-1.0, 1.0, size=(n, model.disturbance_dim))
    current = rng.uniform(-0.5, 0.5, size=(n, 3))
    return tau, dist, current


def vehicle_params(params, i):
    """The scalar params of vehicle ``i`` from a batched params instance."""
    updates = {}
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        if np.ndim(value) == 1:
            updates[f.name] = float(value[i])
    return dataclasses.replace(params, **updates)


@pytest.fixture
def sample():
    """Helpers ``(random_state, random_inputs, vehicle_params)`` as a namespace."""

    class Helpers:
        state = staticmethod(random_state)
        inputs = staticmethod(random_inputs)
        vehicle = staticmethod(vehicle_params)

    return Helpers
