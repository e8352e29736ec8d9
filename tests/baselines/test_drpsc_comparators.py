"""DRPSC AUV LOS map: the rate ė the laws see must be the true rate of e = [ρ − Δ, θ_L, φ_L].

The LOS aims at a carrot p_c = p_d + Δ t̂ (t̂ = v_d/‖v_d‖) that turns with the leader. A rate
map that moves the carrot with v_d only (leaving out Δ dt̂/dt) biases ė by ~0.01 m/s in ρ and
~0.007 rad/s in φ_L on the DRPSC circle; with the comparators' surface s = ė + k e
(k_A = 0.01) the AUV then sits at e ≈ bias / k (ρ − Δ ≈ 1 m, φ_L ≈ 0.7 rad) for the whole run.
"""

from __future__ import annotations

import numpy as np
import pytest

from auv_marl.baselines.drpsc.vehicles import AUVMap
from auv_marl.dynamics import auv5


def _leader(t: float):
    """DRPSC circle p_d(t), v_d(t), a_d(t) (z up, diving at 0.1 m/s), shape (1, 3) each."""
    w, r = 0.02, 8.0
    p = np.array([[r * np.cos(w * t), r * np.sin(w * t), -10.0 - 0.1 * t]])
    v = np.array([[-r * w * np.sin(w * t), r * w * np.cos(w * t), -0.1]])
    a = np.array([[-r * w * w * np.cos(w * t), -r * w * w * np.sin(w * t), 0.0]])
    return p, v, a


def _errors(amap: AUVMap, x: np.ndarray, t: float) -> np.ndarray:
    p, v, a = _leader(t)
    return amap.evaluate(x, amap.target(p, v, x[:, 4]), v, a)[0]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_los_rate_is_time_derivative_of_errors(seed):
    rng = np.random.default_rng(seed)
    amap = AUVMap(auv5.DRPSC, carrot=1.0)
    t = float(rng.uniform(0.0, 300.0))
    p, _, _ = _leader(t)
    pose = np.concatenate([p[0] + rng.normal(0.0, 0.7, 3),
                           [rng.uniform(-0.6, 0.6), rng.uniform(-np.pi, np.pi)]])
    nu = np.array([rng.uniform(0.05, 0.3), *rng.normal(0.0, 0.02, 2), *rng.normal(0.0, 0.02, 2)])
    x = np.concatenate([pose, nu])[None, :]
    p, v, a = _leader(t)
    _, de, _, _ = amap.evaluate(x, amap.target(p, v, x[:, 4]), v, a)
    h = 1e-5
    eta_dot = auv5.kinematics(x, np.zeros((1, 3)), np)
    step = np.concatenate([eta_dot, np.zeros((1, 5))], axis=1)
    numeric = (_errors(amap, x + h * step, t + h) - _errors(amap, x - h * step, t - h)) / (2 * h)
    np.testing.assert_allclose(de, numeric, atol=1e-6)


def test_carrot_velocity_is_derivative_of_target():
    amap = AUVMap(auv5.DRPSC, carrot=1.0)
    psi = np.zeros(1)
    t, h = 40.0, 1e-5
    ahead, behind = _leader(t + h), _leader(t - h)
    numeric = (amap.target(*ahead[:2], psi) - amap.target(*behind[:2], psi)) / (2 * h)
    _, v, a = _leader(t)
    np.testing.assert_allclose(amap.carrot_velocity(v, a), numeric, atol=1e-8)
    assert np.linalg.norm(numeric - v) > 0.01  # the turning term is not negligible here
