"""Tracking errors of the two vehicle types and the nominal-model input maps (eq. 28–34, 45).

Both maps put a vehicle group in the form ë = D τ + h (D: (n, 3, 3), nominal model only) and
return τ for a commanded error acceleration ë_cmd = ë_eq − r(s) (see ``laws``), so that the
closed loop on the nominal model is ṡ = −(reaching term). Vectorized over a group.

**USV** (CyberShip II, eq. 28): e = [x − x_d, y − y_d, wrap(ψ − ψ_d)] with the desired pose
χ̂_L1 + β (world frame), ė = η̇ − χ̂_L2 − β̇. With η̇ = R_b ν, R_b = diag(R(ψ), 1),
η̈ = R_b ν̇ + R_b S(r) ν, S(r)ν = [−r v, r u, 0], and M ν̇ + C(ν)ν + D(ν)ν = τ, the input is
eq. (45) term by term:  τ = M (R_bᵀ(χ̂̇_L2 + ë_eq) − S(r)ν) + C(ν)ν + D(ν)ν − R_bᵀ r(s),
i.e. the reaching and H∞ terms act as world-frame forces (eq. 45 has them outside M̄).

**AUV** (underactuated 5-DOF, eq. 29–34): the paper's LOS errors ρ, θ_L, φ_L of the
body-frame error p_e = R(θ, ψ)ᵀ (p_c − p) (eq. 29, R = R_z(ψ) R_y(θ)):
ρ = ‖p_e‖, θ_L = atan2(−z_e, √(x_e² + y_e²)), φ_L = atan2(y_e, x_e) (eq. 31). Their rates
follow from ṗ_e = R_ᵀ v_c − ν_lin − ω × p_e, ω = [−r tan θ, q, r] (eq. 33; ρ̇ has ∂/∂u =
−cos θ_L cos φ_L, θ̇_L has ∂/∂q = −cos φ_L, φ̇_L has ∂/∂r = −(1 − tan θ tan θ_L cos φ_L),
the paper's ζ_ρL, ζ_θL, ζ_φL up to the sign convention below). λ̈ = G ν̇ + (∂λ̇/∂η) η̇ +
(∂λ̇/∂p_c) v_c + (∂λ̇/∂v_c) a_c: G = ∂λ̇/∂ν in closed form, the remaining drift (the paper's
ζ_d + ζ̇₁ + ζ̇₂, eq. 34) by a central difference of the exact rate map along
(η̇, v_c, a_c); ν̇ = ν̇_free + M⁻¹ B τ on the nominal model. Control eq. (45):
τ = D⁻¹ (ë_eq − r(s) − G ν̇_free − drift), D = G[:, (u, q, r)] M⁻¹_(u,q,r).

Reconstructions (documented in docs/baselines/drpsc.md):
- p_e points from the vehicle to the target (p_c − p), so θ_L = φ_L = 0 means "nose on
  target"; the printed (x − β − x̂_L) lost its signs and, read as p − p_d, would make
  φ_L → 0 point the tail at the target;
- β_A = 0 puts the AUV *on* the leader, where ρ → 0 leaves θ_L, φ_L undefined (eq. 31
  divides by ρ). We aim the LOS at a carrot p_c = p_d + Δ t̂ on the desired velocity
  direction t̂ = v_d/‖v_d‖ and regulate ρ − Δ: ρ − Δ = θ_L = φ_L = 0 ⇔ the AUV is at p_d
  with its nose along v_d. The carrot moves with v_c = v_d + Δ dt̂/dt, dt̂/dt =
  (I − t̂t̂ᵀ) a_d / ‖v_d‖ (``carrot_velocity``); its acceleration is taken as a_d (the
  Δ d²t̂/dt² ≈ Δ‖dt̂/dt‖² ≈ 3e−4 m/s² of a circular leader is ignored). Leaving out the
  Δ dt̂/dt term (≈ 0.017 m/s here) biases ė by ≈ 0.01 m/s in ρ and 0.007 rad/s in φ_L,
  so a surface s = ė + k e settles at e ≈ bias / k;
- the full 3×3 decoupling D is inverted (the paper keeps its diagonal A_u, A_q, A_r); its
  ρ row entry −cos θ_L cos φ_L is kept at magnitude ≥ ``COS_FLOOR``.

Everything is pure and takes the array namespace ``xp`` (numpy or ``jax.numpy``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_marl.dynamics import auv5, usv3

COS_FLOOR = 0.2
H_FLOOR = 1e-6
FD_STEP = 1e-4  # [s] central-difference step of the LOS drift


def wrap(a: Any, xp: Any = np) -> Any:
    """Wrap angles to [−π, π)."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def _to_body(psi_c: Any, psi_s: Any, w: Any, xp: Any) -> Any:
    """Rotate world [x, y, ψ] rows into the body frame (third component unchanged)."""
    return xp.stack([psi_c * w[:, 0] + psi_s * w[:, 1], -psi_s * w[:, 0] + psi_c * w[:, 1],
                     w[:, 2]], axis=1)


class USVMap:
    """Error coordinates and input map of a CyberShip II group (nominal parameters)."""

    def __init__(self, params: usv3.USV3Params) -> None:
        self.params = params
        p = params
        self.mass = np.array([[p.m11, 0.0, 0.0], [0.0, p.m22, p.m23], [0.0, p.m32, p.m33]])
        self.mass_inv = np.linalg.inv(self.mass)

    def errors(self, x: Any, pose_d: Any, rate_d: Any, xp: Any = np):
        """(e, ė): eq. (28) for states x (n, 6), desired [x, y, ψ] and their rates (n, 3)."""
        psi = x[:, 2]
        c, s = xp.cos(psi), xp.sin(psi)
        u, v, r = x[:, 3], x[:, 4], x[:, 5]
        eta_dot = xp.stack([u * c - v * s, u * s + v * c, r], axis=1)
        e = x[:, :3] - pose_d
        e = xp.stack([e[:, 0], e[:, 1], wrap(e[:, 2], xp)], axis=1)
        return e, eta_dot - rate_d

    def control(self, x: Any, acc_d: Any, ddot_eq: Any, reach: Any, s: Any, xp: Any = np):
        """(τ (n, 3), s_eff (n, 3)): eq. (45) and the input-direction sliding variable Dᵀs."""
        psi = x[:, 2]
        c, sn = xp.cos(psi), xp.sin(psi)
        nu = x[:, 3:]
        a_body = _to_body(c, sn, acc_d + ddot_eq, xp)  # world η̈ command, body frame
        u, v, r = nu[:, 0], nu[:, 1], nu[:, 2]
        nu_dot = a_body - xp.stack([-r * v, r * u, xp.zeros_like(r)], axis=1)
        drag = usv3.coriolis(nu, self.params, xp) + usv3.damping(nu, self.params, xp)
        tau = nu_dot @ self.mass.T + drag - _to_body(c, sn, reach, xp)
        # (R_b M⁻¹)ᵀ s = M⁻ᵀ R_bᵀ s (M symmetric here)
        return tau, _to_body(c, sn, s, xp) @ self.mass_inv


def _cross(a: Any, b: Any, xp: Any) -> Any:
    return xp.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def _los_rates(th, ps, pos, nu, pc, vc, xp):
    """LOS errors λ (n, 3), rates λ̇ (n, 3) and G = ∂λ̇/∂ν (n, 3, 5) (eq. 31, 33)."""
    ct, st, cp, sp = xp.cos(th), xp.sin(th), xp.cos(ps), xp.sin(ps)
    zero = xp.zeros_like(ct)
    one = xp.ones_like(ct)
    # R = R_z(ψ) R_y(θ); rows of Rᵀ
    rt = xp.stack([xp.stack([cp * ct, sp * ct, -st], 1), xp.stack([-sp, cp, zero], 1),
                   xp.stack([cp * st, sp * st, ct], 1)], 1)  # (n, 3, 3) = Rᵀ
    pe = xp.sum(rt * (pc - pos)[:, None, :], axis=2)
    a = xp.sum(rt * vc[:, None, :], axis=2)
    xe, ye, ze = pe[:, 0], pe[:, 1], pe[:, 2]
    q, r = nu[:, 3], nu[:, 4]
    tt = xp.tan(th)
    omega = xp.stack([-r * tt, q, r], 1)
    pe_dot = a - nu[:, :3] - _cross(omega, pe, xp)
    rho = xp.sqrt(xp.sum(pe * pe, axis=1))
    h = xp.maximum(xp.sqrt(xe * xe + ye * ye), H_FLOOR)
    lam = xp.stack([rho, xp.arctan2(-ze, h), xp.arctan2(ye, xe)], 1)
    rho_f = xp.maximum(rho, H_FLOOR)
    rho2_f = xp.maximum(rho * rho, H_FLOOR)
    jac = xp.stack([  # ∂λ̇/∂ṗ_e (n, 3, 3)
        pe / rho_f[:, None],
        xp.stack([ze * xe / h, ze * ye / h, -h], 1) / rho2_f[:, None],
        xp.stack([-ye, xe, zero], 1) / (h * h)[:, None],
    ], 1)
    lam_dot = xp.sum(jac * pe_dot[:, None, :], axis=2)
    dpe_dnu = xp.stack([  # ∂ṗ_e/∂ν (n, 3, 5), columns u, v, w, q, r
        xp.stack([-one, zero, zero, -ze, ye], 1),
        xp.stack([zero, -one, zero, zero, -xe - tt * ze], 1),
        xp.stack([zero, zero, -one, xe, tt * ye], 1),
    ], 1)
    return lam, lam_dot, xp.sum(jac[:, :, :, None] * dpe_dnu[:, None, :, :], axis=2)


class AUVMap:
    """LOS error coordinates and input map of an underactuated ``auv5`` group (nominal)."""

    ROWS = (0, 3, 4)  # ν rows driven by [τ_u, τ_q, τ_r]

    def __init__(self, params: auv5.AUV5Params, carrot: float = 1.0) -> None:
        if carrot <= 0:
            raise ValueError(f"AUV LOS carrot distance: expected > 0, got {carrot}")
        self.params = params
        self.carrot = carrot
        self.m_act = np.array([params.m11, params.m55, params.m66], float)

    def target(self, p_d: Any, v_d: Any, psi: Any, xp: Any = np) -> Any:
        """Carrot p_c = p_d + Δ t̂ (t̂ along v_d, or along the own heading if v_d ≈ 0)."""
        speed = xp.sqrt(xp.sum(v_d * v_d, axis=1, keepdims=True))
        own = xp.stack([xp.cos(psi), xp.sin(psi), xp.zeros_like(psi)], 1)
        t_hat = xp.where(speed > 1e-3, v_d / xp.maximum(speed, 1e-3), own)
        return p_d + self.carrot * t_hat

    def carrot_velocity(self, v_d: Any, a_d: Any, xp: Any = np) -> Any:
        """Carrot velocity v_d + Δ (I − t̂t̂ᵀ) a_d / ‖v_d‖ (v_d only on the own-heading branch)."""
        speed = xp.sqrt(xp.sum(v_d * v_d, axis=1, keepdims=True))
        moving = speed > 1e-3
        speed = xp.maximum(speed, 1e-3)
        t_hat = v_d / speed
        turn = (a_d - xp.sum(a_d * t_hat, axis=1, keepdims=True) * t_hat) / speed
        return v_d + xp.where(moving, self.carrot * turn, 0.0)

    def evaluate(self, x: Any, pc: Any, vc: Any, ac: Any, xp: Any = np):
        """Return (e, ė, G, drift) of the LOS errors in one batched rate-map evaluation.

        ``pc`` is the carrot (``target``), ``vc``, ``ac`` the desired point's v_d, a_d; the
        carrot's own velocity is ``carrot_velocity(vc, ac)``.
        e = [ρ − Δ, θ_L, φ_L] (eq. 31), ė (eq. 33), G = ∂λ̇/∂ν, drift = τ-free part of λ̈ (eq. 34).
        """
        n = x.shape[0]
        vc = self.carrot_velocity(vc, ac, xp)
        th, ps, pos, nu = x[:, 3], x[:, 4], x[:, :3], x[:, 5:]
        eta_dot = auv5.kinematics(x, xp.zeros((n, 3)), xp)
        h = xp.asarray(np.array([0.0, FD_STEP, -FD_STEP]).repeat(n))

        def rep(a):
            return xp.concatenate([a, a, a])

        lam, lam_dot, g = _los_rates(
            rep(th) + h * rep(eta_dot[:, 3]), rep(ps) + h * rep(eta_dot[:, 4]),
            rep(pos) + h[:, None] * rep(eta_dot[:, :3]), rep(nu),
            rep(pc) + h[:, None] * rep(vc), rep(vc) + h[:, None] * rep(ac), xp)
        drift = (lam_dot[n:2 * n] - lam_dot[2 * n:]) / (2.0 * FD_STEP)
        nu_free = auv5.derivative_underactuated(
            x, xp.zeros((n, 3)), xp.zeros((n, 5)), xp.zeros((n, 3)), self.params, xp)[:, 5:]
        g0 = g[:n]
        drift = drift + xp.sum(g0 * nu_free[:, None, :], axis=2)
        lam0 = lam[:n]
        e = xp.stack([lam0[:, 0] - self.carrot, lam0[:, 1], lam0[:, 2]], axis=1)
        return e, lam_dot[:n], g0, drift

    def control(self, g: Any, drift: Any, ddot_eq: Any, reach: Any, s: Any, xp: Any = np):
        """(τ (n, 3), s_eff = Dᵀ s (n, 3)): eq. (45) with the full decoupling matrix."""
        m = self.m_act
        cols = [g[:, :, j] / m[c] for c, j in enumerate(self.ROWS)]  # (n, 3) columns of D
        d00 = cols[0][:, 0]
        floor = COS_FLOOR / m[0]
        d00 = xp.where(xp.abs(d00) < floor, xp.where(d00 > 0, floor, -floor), d00)
        cols[0] = xp.concatenate([d00[:, None], cols[0][:, 1:]], axis=1)
        dmat = xp.stack(cols, axis=2)
        tau = xp.linalg.solve(dmat, (ddot_eq - reach - drift)[..., None])[..., 0]
        return tau, xp.sum(dmat * s[:, :, None], axis=1)
