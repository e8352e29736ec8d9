"""Passivity structure: νᵀC(ν)ν = 0 and non-increasing kinetic energy without inputs."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from auv_marl.dynamics import AUV5_FULL, USV3, auv5, integrate, perturb_params, usv3

_VELOCITY = st.floats(min_value=-5.0, max_value=5.0, allow_nan=False)


@settings(max_examples=200, deadline=None, database=None)
@given(nu=arrays(np.float64, (8, 5), elements=_VELOCITY), preset=st.sampled_from(["wl2", "drpsc"]))
def test_auv5_coriolis_does_no_work(nu, preset):
    params = AUV5_FULL.default_params(preset)
    power = np.sum(nu * auv5.coriolis(nu, params, np), axis=-1)
    scale = 1.0 + np.sum(np.abs(nu), axis=-1) ** 3 * max(params.mass_diagonal)
    assert np.all(np.abs(power) <= 1e-12 * scale)


@settings(max_examples=200, deadline=None, database=None)
@given(nu=arrays(np.float64, (8, 3), elements=_VELOCITY))
def test_usv3_coriolis_does_no_work(nu):
    params = USV3.default_params()
    power = np.sum(nu * usv3.coriolis(nu, params, np), axis=-1)
    scale = 1.0 + np.sum(np.abs(nu), axis=-1) ** 3 * params.m22
    assert np.all(np.abs(power) <= 1e-12 * scale)


def test_coriolis_skew_with_perturbed_params(rng):
    n = 50
    for model, dim, module in [(AUV5_FULL, 5, auv5), (USV3, 3, usv3)]:
        params = perturb_params(model.default_params(), 0.3, n, rng)
        nu = rng.normal(size=(n, dim)) * 3.0
        power = np.sum(nu * module.coriolis(nu, params, np), axis=-1)
        assert np.max(np.abs(power)) < 1e-10


def _energy_trace(model, module, params, state, dt, steps):
    n = state.shape[0]
    zeros_tau = np.zeros((n, model.input_dim))
    zeros_dist = np.zeros((n, model.disturbance_dim))
    zeros_current = np.zeros((n, 3))
    energies, states = [module.kinetic_energy(state, params, np)], [state]
    for _ in range(steps):
        state = integrate(
            model.derivative, state, dt, 1, "rk4", zeros_tau, zeros_dist, zeros_current, params, np
        )
        energies.append(module.kinetic_energy(state, params, np))
        states.append(state)
    return np.array(energies), np.array(states)


@pytest.mark.parametrize("preset", ["wl2", "drpsc"])
def test_auv5_energy_never_increases(preset, rng):
    params = dataclasses.replace(AUV5_FULL.default_params(preset), restoring_moment=0.0)
    n = 16
    state = np.concatenate(
        [rng.uniform(-0.5, 0.5, (n, 5)), rng.uniform(-2.0, 2.0, (n, 5))], axis=-1
    )
    energy, _ = _energy_trace(AUV5_FULL, auv5, params, state, 0.05, 300)
    increase = np.diff(energy, axis=0)
    assert np.all(increase <= 1e-12 * energy[0])
    assert np.all(energy[-1] < 0.5 * energy[0])


def test_usv3_energy_never_increases_inside_envelope(rng):
    params = USV3.default_params()
    n = 16
    nu0 = rng.uniform(-1.0, 1.0, (n, 3)) * np.array([1.5, 0.5, 0.5])
    state = np.concatenate([rng.uniform(-5.0, 5.0, (n, 3)), nu0], axis=-1)
    energy, states = _energy_trace(USV3, usv3, params, state, 0.05, 300)
    assert np.all(np.abs(states[..., 4]) <= usv3.ENVELOPE_MAX_SWAY)
    assert np.all(np.abs(states[..., 5]) <= usv3.ENVELOPE_MAX_YAW_RATE)
    assert np.all(np.diff(energy, axis=0) <= 1e-12 * energy[0])
    assert np.all(energy[-1] < energy[0])


def _min_damping_eigenvalue(v, r):
    params = USV3.default_params()
    nu = np.stack([np.zeros_like(v), v, r], axis=-1)
    _, d22, d23, d32, d33 = usv3.damping_matrix_entries(nu, params, np)
    off = 0.5 * (d23 + d32)
    sym = np.stack([np.stack([d22, off], -1), np.stack([off, d33], -1)], -2)
    return np.linalg.eigvalsh(sym)[:, 0]


def test_usv3_damping_envelope_as_documented():
    v, r = np.meshgrid(
        np.linspace(-usv3.ENVELOPE_MAX_SWAY, usv3.ENVELOPE_MAX_SWAY, 201),
        np.linspace(-usv3.ENVELOPE_MAX_YAW_RATE, usv3.ENVELOPE_MAX_YAW_RATE, 201),
    )
    assert _min_damping_eigenvalue(v.ravel(), r.ravel()).min() > 0.1
    # definiteness is lost just outside, as the module docstring says
    assert _min_damping_eigenvalue(np.array([0.0]), np.array([1.66]))[0] < 0
    assert _min_damping_eigenvalue(np.array([9.5]), np.array([0.0]))[0] < 0
    assert _min_damping_eigenvalue(np.array([0.0]), np.array([1.62]))[0] > 0
    assert _min_damping_eigenvalue(np.array([9.3]), np.array([0.0]))[0] > 0
