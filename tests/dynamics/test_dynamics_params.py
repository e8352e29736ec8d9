"""Params validation, presets, registry, input limits and model-uncertainty perturbation."""

import dataclasses
import re

import numpy as np
import pytest

from auv_marl.dynamics import (
    AUV5,
    AUV5_FULL,
    MODELS,
    USV3,
    AUV5Params,
    DoubleIntegratorParams,
    KinematicAUVParams,
    USV3Params,
    get_model,
    perturb_params,
    physical_fields,
)

ALL_MODELS = sorted(MODELS)


@pytest.mark.parametrize(
    ("cls", "kwargs", "message"),
    [
        (AUV5Params, {"m11": -3.0}, "AUV5Params.m11 must be > 0, got -3.0"),
        (AUV5Params, {"m55": 0.0}, "AUV5Params.m55 must be > 0, got 0.0"),
        (AUV5Params, {"d_v": -1.0}, "AUV5Params.d_v must be >= 0 (damping), got -1.0"),
        (AUV5Params, {"d_rr": -0.1}, "AUV5Params.d_rr must be >= 0"),
        (AUV5Params, {"restoring_moment": -5.0}, "AUV5Params.restoring_moment must be >= 0"),
        (AUV5Params, {"max_force": 0.0}, "AUV5Params.max_force must be > 0, got 0.0"),
        (AUV5Params, {"max_moment": -1.0}, "AUV5Params.max_moment must be > 0"),
        (AUV5Params, {"m22": float("nan")}, "AUV5Params.m22 must be finite"),
        (AUV5Params, {"m33": np.array([30.0, -1.0])}, "m33 must be > 0, got -1.0 (vehicle 1)"),
        (AUV5Params, {"m66": np.ones((2, 2))}, "m66 must be a scalar or a (n,) array"),
        (USV3Params, {"m": 0.0}, "USV3Params.m must be > 0, got 0.0"),
        (USV3Params, {"I_z": -1.76}, "USV3Params.I_z must be > 0"),
        (USV3Params, {"X_u": 0.7225}, "USV3Params.X_u must be <= 0 (damping derivative)"),
        (USV3Params, {"Y_vv": 36.0}, "USV3Params.Y_vv must be <= 0"),
        (USV3Params, {"N_r": 1.9}, "USV3Params.N_r must be <= 0"),
        (USV3Params, {"Y_vdot": 30.0}, "USV3Params.m22 (mass incl. added mass) must be > 0"),
        (USV3Params, {"Y_rdot": 12.0, "N_vdot": 12.0}, "mass matrix must be positive definite"),
        (USV3Params, {"max_force": 0.0}, "USV3Params.max_force must be > 0"),
        (KinematicAUVParams, {"max_yaw_rate": 0.0}, "KinematicAUVParams.max_yaw_rate must be > 0"),
        (KinematicAUVParams, {"max_linear_speed": -2.0}, "max_linear_speed must be > 0"),
        (DoubleIntegratorParams, {"max_acceleration": 0.0}, "max_acceleration must be > 0"),
    ],
)
def test_bad_params_raise_naming_the_field(cls, kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        cls(**kwargs)


def test_validation_skips_jax_tracers():
    jax = pytest.importorskip("jax")

    @jax.jit
    def build(m):
        return AUV5Params(m11=m, m22=-m).m11 * 2.0  # a tracer is never inspected

    assert float(build(3.0)) == 6.0


def test_presets_match_spec_tables():
    wl2 = AUV5.default_params("wl2")
    assert wl2.mass_diagonal == (47.5, 94.0, 94.0, 13.5, 13.5)
    assert wl2.d_lin == (13.5, 45.0, 44.7, 23.8, 2.72)
    assert wl2.d_quad == (6.4, 194.8, 41.7, 3.9, 4.9)
    assert (wl2.restoring_moment, wl2.max_force, wl2.max_moment) == (8.8, 200.0, 200.0)
    drpsc = AUV5_FULL.default_params("drpsc")
    assert drpsc.mass_diagonal == (25.0, 17.5, 30.0, 22.5, 15.0)
    assert drpsc.d_lin == (30.0, 30.0, 30.0, 20.0, 20.0)
    assert drpsc.d_quad == (0.0,) * 5
    assert (drpsc.restoring_moment, drpsc.max_force) == (5.0, 300.0)
    assert AUV5.default_params() is wl2
    ship = USV3.default_params("cybership2")
    assert ship.m11 == pytest.approx(25.8) and ship.m22 == pytest.approx(33.8)
    assert ship.m23 == pytest.approx(23.8 * 0.046) and ship.m33 == pytest.approx(2.76)
    assert ship.Y_rv == -0.805  # the table's "8.05" ([DRPSC])
    assert MODELS["kinematic_auv"].default_params() == KinematicAUVParams(2.0, 1.0)


def test_registry_and_preset_errors_list_valid_names():
    assert get_model("usv3") is USV3
    with pytest.raises(ValueError, match="valid models: 'kinematic_auv', .*'usv3'"):
        get_model("auv6")
    with pytest.raises(ValueError, match="valid presets: 'wl2', 'drpsc'"):
        AUV5.default_params("remus")


@pytest.mark.parametrize("name", ALL_MODELS)
def test_model_record_is_consistent(name, rng, sample):
    model = get_model(name)
    params = model.default_params()
    assert isinstance(params, model.params_type)
    limit = model.input_limit(params)
    assert limit.shape == (model.input_dim,) and np.all(limit > 0)
    assert len(model.input_names) == model.input_dim
    n = 3
    state = sample.state(model, n, rng)
    tau, dist, current = sample.inputs(model, params, n, rng)
    assert model.derivative(state, tau, dist, current, params, np).shape == (n, model.state_dim)
    assert model.position(state, np).shape == (n, 3)
    assert model.heading(state, np).shape == (n,)
    assert model.body_velocity(state, tau, np).shape == (n, model.nu_dim)
    assert model.world_velocity(state, tau, current, np).shape == (n, 3)
    if name != "kinematic_auv":
        assert model.state_dim == model.eta_dim + model.nu_dim


def test_input_limits():
    np.testing.assert_array_equal(AUV5.input_limit(AUV5Params()), [200.0, 200.0, 200.0])
    np.testing.assert_array_equal(
        AUV5_FULL.input_limit(AUV5Params(max_force=10.0, max_moment=2.0)), [10, 10, 10, 2, 2]
    )
    np.testing.assert_array_equal(MODELS["kinematic_auv"].input_limit(KinematicAUVParams()),
                                  [2.0, 2.0, 2.0, 1.0])  # fmt: skip
    per_vehicle = USV3.input_limit(USV3Params(max_force=np.array([1.0, 2.0])))
    np.testing.assert_array_equal(per_vehicle, [[1.0, 1.0, 300.0], [2.0, 2.0, 300.0]])


def test_perturbation_is_seeded_bounded_and_leaves_limits(rng):
    nominal = AUV5.default_params("wl2")
    a = perturb_params(nominal, 0.1, 6, np.random.default_rng(7))
    b = perturb_params(nominal, 0.1, 6, np.random.default_rng(7))
    c = perturb_params(nominal, 0.1, 6, np.random.default_rng(8))
    assert set(physical_fields(AUV5Params)) == {
        f.name for f in dataclasses.fields(AUV5Params) if not f.name.startswith("max_")
    }
    for name in physical_fields(AUV5Params):
        value = getattr(a, name)
        assert value.shape == (6,)
        np.testing.assert_array_equal(value, getattr(b, name))
        ref = getattr(nominal, name)
        if ref != 0.0:
            assert not np.array_equal(value, getattr(c, name))
            ratio = value / ref
            assert np.all(np.abs(ratio - 1.0) <= 0.1) and np.ptp(ratio) > 0
    assert (a.max_force, a.max_moment) == (200.0, 200.0)
    np.testing.assert_array_equal(AUV5.input_limit(a), AUV5.input_limit(nominal))


def test_zero_fraction_broadcasts_unchanged(rng):
    nominal = USV3.default_params()
    same = perturb_params(nominal, 0.0, 4, rng)
    for name in physical_fields(USV3Params):
        np.testing.assert_array_equal(getattr(same, name), np.full(4, getattr(nominal, name)))
    assert same.max_force == nominal.max_force
    kinematic = KinematicAUVParams()
    assert perturb_params(kinematic, 0.2, 3, rng) == kinematic  # no physical coefficients


def test_perturbation_rejects_bad_arguments(rng):
    with pytest.raises(ValueError, match="fraction must be in"):
        perturb_params(AUV5Params(), 1.0, 3, rng)
    with pytest.raises(ValueError, match="n must be an int"):
        perturb_params(AUV5Params(), 0.1, 0, rng)
    with pytest.raises(ValueError, match=r"AUV5Params.m11 has shape \(2,\)"):
        perturb_params(AUV5Params(m11=np.array([1.0, 2.0])), 0.1, 3, rng)


@pytest.mark.parametrize("name", ["auv5", "auv5_full", "usv3"])
def test_batched_params_give_each_vehicle_its_own_answer(name, rng, sample):
    model = get_model(name)
    n = 4
    params = perturb_params(model.default_params(), 0.3, n, rng)
    state = sample.state(model, n, rng)
    tau, dist, current = sample.inputs(model, params, n, rng)
    batched = model.derivative(state, tau, dist, current, params, np)
    for i in range(n):
        row = slice(i, i + 1)
        single = model.derivative(
            state[row], tau[row], dist[row], current[row], sample.vehicle(params, i), np
        )
        np.testing.assert_allclose(batched[row], single, rtol=1e-14, atol=1e-14)
    nominal = model.derivative(state, tau, dist, current, model.default_params(), np)
    assert not np.allclose(batched[:, model.eta_dim :], nominal[:, model.eta_dim :])
