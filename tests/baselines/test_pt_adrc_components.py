"""Unit tests of the PT-ADRC blocks ([PT-ADRC]): eqs. (3)–(4), (6)–(7), (10)–(11), (14)–(15),
(20), (21)–(22), (24), and Lemma 2's predefined-time bound on a scalar error."""

import math

import numpy as np
import pytest

from auv_marl.baselines.pt_adrc.ads import AuxiliarySystem
from auv_marl.baselines.pt_adrc.formation_error import formation_error
from auv_marl.baselines.pt_adrc.laws import LawGains, virtual_law
from auv_marl.baselines.pt_adrc.observers import ESOGains, FixedTimeESO, FixedTimeTD, TDGains
from auv_marl.baselines.pt_adrc.terms import (
    piecewise_coefficients,
    piecewise_d,
    pt_gain,
    pt_term,
    sig,
)
from auv_marl.baselines.pt_adrc.utabf import UNBOUNDED, SinusoidalBounds, utabf
from auv_marl.baselines.pt_adrc.virtual_point import (
    r1_matrix,
    r2_vector,
    virtual_point,
    virtual_point_rate,
)
from auv_marl.dynamics.auv5 import kinematics

H, EPS = 1.0 / 11.0, 0.02


def test_sig_is_odd_and_zero_at_zero():
    x = np.array([-2.0, -0.5, 0.0, 0.5, 2.0])
    np.testing.assert_allclose(sig(x, 0.7), -sig(-x, 0.7))
    assert sig(np.array([0.0]), 0.3)[0] == 0.0
    np.testing.assert_allclose(sig(x, 1.0), x)


def test_piecewise_d_is_c1_at_epsilon_and_reduces_to_printed_coefficients():
    for h in (H, 0.3, 0.5):
        dx = 1e-7
        inside, outside = piecewise_d(EPS - dx, h, EPS), piecewise_d(EPS + dx, h, EPS)
        assert abs(inside - outside) < 1e-5
        slope_in = (piecewise_d(EPS - dx, h, EPS) - piecewise_d(EPS - 3 * dx, h, EPS)) / (2 * dx)
        slope_out = (1 - h) * EPS ** (-h)
        assert slope_in == pytest.approx(slope_out, rel=1e-3)
    s1, s2 = piecewise_coefficients(0.5, EPS)  # the values printed in the paper (h = 1/2)
    assert s1 == pytest.approx(1.5 * EPS**-0.5)
    assert s2 == pytest.approx(-0.5 * EPS**-1.5)
    x = np.array([-0.5, 0.1, 3.0])
    np.testing.assert_allclose(piecewise_d(x, H, EPS), sig(x, 1 - H))


def test_pt_gain_table4():
    assert pt_gain(H, 6.0, 1.0, 9.0) == pytest.approx(11 * math.pi / 18)
    with pytest.raises(ValueError, match="h"):
        pt_gain(1.5, 6.0, 1.0, 9.0)


@pytest.mark.parametrize("t_c", [3.0, 6.0])
def test_scalar_predefined_time_bound(t_c):
    """ė = −k_pt(β₁D + 3^{h/2}β₂ sig^{1+h}) − κ₁e reaches |e| < ε₁ before 2T_c from any e(0)."""
    k = pt_gain(H, t_c, 1.0, 9.0)
    for e0 in (1.0, 100.0, 1e4):
        e, t = np.array([e0]), 0.0
        while abs(e[0]) >= EPS and t < 3 * t_c:
            rate = -k * pt_term(e, H, 1.0, 9.0, EPS) - 2.0 * e
            dt = min(1e-3, 0.01 * abs(e[0] / rate[0]))  # explicit Euler, step-size controlled
            e = e + dt * rate
            t += dt
        assert t < 2 * t_c, f"e0={e0}: reached {EPS} at {t:.2f} s, bound {2 * t_c}"


def test_virtual_point_and_eq4_match_the_auv5_kinematics():
    rng = np.random.default_rng(0)
    ell = 2.0
    for _ in range(5):
        state = np.concatenate([rng.uniform(-5, 5, 3), rng.uniform(-1, 1, 2),
                                rng.uniform(-1, 1, 5)])
        theta, psi = state[3], state[4]
        u, v, w, q, r = state[5:]
        r1 = r1_matrix(theta, psi, ell)
        assert abs(np.linalg.det(r1)) == pytest.approx(ell**2)
        rate_eq4 = r1 @ np.array([u, q, r]) + r2_vector(theta, psi, v, w)
        eta_dot = kinematics(state[None], np.zeros((1, 3)), np)[0]
        dt = 1e-6
        ahead = state.copy()
        ahead[:5] += dt * eta_dot
        fd = (virtual_point(ahead, ell) - virtual_point(state, ell)) / dt
        np.testing.assert_allclose(rate_eq4, fd, atol=1e-4)
        np.testing.assert_allclose(virtual_point_rate(state[:5], eta_dot, ell), rate_eq4,
                                   atol=1e-12)
    # z up, θ nose-down: a nose-down vehicle's virtual point is below its centre ([PT-ADRC])
    assert virtual_point(np.array([0, 0, 0, 0.3, 0.0]), 1.0)[2] < 0


def _s(x, t, b):
    low, up, lr, ur = b.at(t)
    return utabf(np.asarray(x, float), low, up, lr, ur, np.asarray(b.margin_lower),
                 np.asarray(b.margin_upper))


def test_utabf_remark1_identity_for_infinite_bounds():
    x = np.array([-3.0, 0.4, 7.0])
    s, gamma, rho = _s(x, 2.0, UNBOUNDED)
    np.testing.assert_array_equal(s, x)
    np.testing.assert_array_equal(gamma, 1.0)
    np.testing.assert_array_equal(rho, 0.0)
    for big in (1e4, 1e6):
        b = SinusoidalBounds(lower_const=(big,) * 3, upper_const=(big,) * 3,
                             margin_lower=(1.0,) * 3, margin_upper=(1.0,) * 3)
        s, gamma, rho = _s(x, 2.0, b)
        np.testing.assert_allclose(s, x, atol=200.0 / big)
        np.testing.assert_allclose(gamma, 1.0, atol=200.0 / big)


def test_utabf_derivatives_and_barrier():
    b = SinusoidalBounds()
    x, t = np.array([-20.0, 1.0, -3.0]), 10.0
    s, gamma, rho = _s(x, t, b)
    d = 1e-6
    np.testing.assert_allclose((_s(x + d, t, b)[0] - _s(x - d, t, b)[0]) / (2 * d), gamma,
                               rtol=1e-5)
    np.testing.assert_allclose((_s(x, t + d, b)[0] - _s(x, t - d, b)[0]) / (2 * d), rho,
                               atol=1e-6)
    assert np.all(gamma > 0)
    lower, upper = b.interval(t)
    assert np.all(_s(upper - 1e-6, t, b)[0] > 1e4)
    assert np.all(_s(lower + 1e-6, t, b)[0] < -1e4)
    with pytest.raises(ValueError, match="outside"):
        _s(upper + 0.1, t, b)


def test_formation_error_chain_and_pinning():
    s_i, xi, pi = np.array([1.0, 2.0, 3.0]), np.array([0.1, 0.0, 0.0]), np.eye(3)
    err = formation_error(s_i, xi, pi, np.array([[0.5, 2.0, 1.0], [1.0, 1.0, 1.0]]),
                          np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), np.array([1.0, 2.0]))
    np.testing.assert_allclose(err.e1, 3 * s_i - [0.5, 2.0, 1.0] - 2 * np.array([1.0, 1, 1]))
    np.testing.assert_allclose(err.zeta, 3 * xi - [1.0, 2.0, 0.0])
    assert err.weight == 3.0
    with pytest.raises(ValueError, match="no in-neighbour"):
        formation_error(s_i, xi, pi, np.zeros((1, 3)), np.zeros((1, 3)), np.array([0.0]))


def test_virtual_law_cancels_zeta_and_descends():
    gains = LawGains(k_virtual=pt_gain(H, 6.0, 1.0, 9.0), k_command=0.0)
    pi = r1_matrix(0.2, 1.0, 2.0)
    e1, zeta = np.array([0.3, -0.2, 0.05]), np.array([0.4, 0.1, -0.3])
    alpha = virtual_law(gains, e1, zeta, pi, 1.0)
    e1_dot = pi @ alpha + zeta
    assert e1 @ e1_dot < -gains.kappa1 * (e1 @ e1)


def test_fxtd_estimates_the_derivative():
    td, dt = FixedTimeTD(TDGains()), 0.01
    td.reset(np.array([0.0, 0.0, 0.0]))
    errors = []
    for k in range(1, 1001):
        t = k * dt
        _, d = td.update(np.array([np.sin(t), 2 * np.sin(t), 0.0]), dt)
        if t > 6.0:
            errors.append(np.max(np.abs(d - [np.cos(t), 2 * np.cos(t), 0.0])))
    assert max(errors) < 0.15 * 2  # 15 % of the largest derivative amplitude


@pytest.mark.parametrize("factor", [0.5, 2.0, 4.0])
def test_fxtd_time_scaled_is_the_same_td_on_a_faster_clock(factor):
    """Scaled TD with step dt ≡ paper TD with step factor·dt, φ₂ × factor (step input)."""
    base, fast = FixedTimeTD(TDGains()), FixedTimeTD(TDGains().time_scaled(factor))
    start, target = np.array([0.0, 0.0, 0.0]), np.array([1.0, -2.0, 0.5])
    base.reset(start)
    fast.reset(start)
    for _ in range(int(6.0 / (factor * 0.01))):  # 6 s on the paper TD's clock
        b1, b2 = base.update(target, factor * 0.01)
        f1, f2 = fast.update(target, 0.01)
        np.testing.assert_allclose(f1, b1, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(f2, factor * b2, rtol=1e-9, atol=1e-12)
    assert np.max(np.abs(b1 - target)) < 0.05  # and it did converge (not a trivial match)
    with pytest.raises(ValueError, match="factor"):
        TDGains().time_scaled(0.0)


@pytest.mark.parametrize("gains, converges", [(ESOGains(), True),
                                              (ESOGains(0, 0, 0, 0, 0), False)])
def test_fxeso_estimates_the_lumped_dynamics_before_tp(gains, converges):
    """ẋ = F(t) + τ/m with unknown F; F̃ small before T_p = 6√2 s (Remark 5), not with K = 0."""
    m = np.array([47.5, 13.5, 13.5])
    eso, dt = FixedTimeESO(gains, 1 / m), 0.01
    x = np.zeros(3)
    eso.reset(x)
    for k in range(int(6 * math.sqrt(2) / dt)):
        t = k * dt
        tau = 20 * np.sin(np.array([0.5, 1.0, 0.3]) * t)
        f = np.array([1.0 + 0.5 * np.sin(t / 3), -0.5 * np.cos(t / 10), 0.3 * np.sin(t / 2)])
        eso.predict(x, tau, dt)
        x = x + dt * (f + tau / m)
        f_hat = eso.correct(x)
    f_true = np.array([1.0 + 0.5 * np.sin(t / 3), -0.5 * np.cos(t / 10), 0.3 * np.sin(t / 2)])
    assert (np.max(np.abs(f_hat - f_true)) < 0.15) == converges  # |F| ~ 1


def test_ads_bounded_under_saturation_and_decays_without():
    inv_m = 1 / np.array([47.5, 13.5, 13.5])
    k = pt_gain(H, 6.0, 1.0, 9.0)
    ads = AuxiliarySystem(1.0, 20.0, k, H, 1.0, 9.0, inv_m)
    for _ in range(500):  # 5 s of constant saturation excess Δτ
        ads.update(np.array([-300.0, 150.0, 0.0]), np.array([1.0, -1.0, 0.0]), 0.01)
        assert np.all(np.isfinite(ads.state)) and np.linalg.norm(ads.state) < 400
    assert ads.state[0] < 0 < ads.state[1]  # anti-windup: ϖ follows the sign of Δτ
    t = 0.0
    while np.linalg.norm(ads.state) > 1e-3 and t < 20:
        ads.update(np.zeros(3), np.zeros(3), 0.01)
        t += 0.01
    assert t < 2 * 6.0


def test_ads_switching_term_keeps_varpi_on_the_sigma_sphere_under_deep_saturation():
    """Eq. (21)–(22) with ‖Δτ‖ ~ 10⁴ (τ_c ≫ 200): φ drives ‖ϖ‖ down to σ and switches off
    there, so ‖ϖ‖ ≈ σ and ϖ keeps the sign of Δτ. (A forward-Euler step of φ overshoots
    through the origin: ϖ flips sign and grows to ~10⁴.)"""
    inv_m = 1 / np.array([47.5, 13.5, 13.5])
    sigma = 20.0
    ads = AuxiliarySystem(1.0, sigma, pt_gain(H, 6.0, 1.0, 9.0), H, 1.0, 9.0, inv_m)
    delta = np.array([-4.0e4, 3.0e3, -1.0e4])
    for _ in range(300):
        ads.update(delta, np.array([-50.0, 10.0, -5.0]), 0.01)
        assert np.linalg.norm(ads.state) == pytest.approx(sigma, rel=1e-9)
    assert np.all(np.sign(ads.state) == np.sign(delta))


def test_ads_split_step_matches_a_fine_reference_where_euler_is_accurate():
    """‖Δτ‖ ≈ 600: ϖ crosses σ and φ holds it there; the split scheme of ``ads.py`` agrees
    with a 250× finer forward-Euler solution of eq. (21)."""
    inv_m = 1 / np.array([47.5, 13.5, 13.5])
    args = (1.0, 20.0, pt_gain(H, 6.0, 1.0, 9.0), H, 1.0, 9.0, inv_m)
    ads, fine_step = AuxiliarySystem(*args), AuxiliarySystem(*args)
    delta, e2 = np.array([-500.0, 300.0, 100.0]), np.array([1.0, -1.0, 0.5])
    x = np.zeros(3)
    for _ in range(25):  # 0.25 s, crossing the σ sphere
        ads.update(delta, e2, 0.01)
        for _ in range(500):  # plain Euler of eq. (21) with h = 20 µs
            x = x + 2e-5 * fine_step.rate(x, delta, e2)
    chatter = 2e-5 * (0.5 * delta @ delta + e2 @ (inv_m * delta)) / 20.0  # one fine φ step
    assert np.linalg.norm(x) == pytest.approx(20.0, abs=1.5 * chatter)  # held on the σ sphere
    assert np.linalg.norm(ads.state) == pytest.approx(20.0, rel=1e-9)
    np.testing.assert_allclose(ads.state, x, rtol=0.02, atol=1.5 * chatter)


def test_fxtd_stays_finite_and_converges_after_a_large_jump():
    """A jump of α by 500 (fast TD ×4): the fixed 2.5 ms Euler step diverges (overflow) for
    |φ₁ − α| ≳ 10²; the shortened sub-steps follow the continuous TD, which converges."""
    td = FixedTimeTD(TDGains().time_scaled(4.0))
    td.reset(np.zeros(3))
    target = np.array([500.0, -200.0, 1.0])
    for _ in range(300):  # 3 s
        phi1, phi2 = td.update(target, 0.01)
        assert np.all(np.isfinite(phi1)) and np.all(np.isfinite(phi2))
    assert np.max(np.abs(phi1 - target)) < 0.05
    with pytest.raises(FloatingPointError, match="non-finite"):
        td.update(np.array([np.nan, 0.0, 0.0]), 0.01)
