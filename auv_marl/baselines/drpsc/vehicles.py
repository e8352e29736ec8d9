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
  with its nose along v_d. The carrot velocity is taken as v_d (Δ·dt̂/dt ≈ 0.02 m/s ignored);
- the full 3×3 decoupling D is inverted (the paper keeps its diagonal A_u, A_q, A_r); its
  ρ row entry −cos θ_L cos φ_L is kept at magnitude ≥ ``COS_FLOOR``.
"""

from __future__ import annotations

import numpy as np

from auv_marl.dynamics import auv5, usv3

COS_FLOOR = 0.2
H_FLOOR = 1e-6
FD_STEP = 1e-4  # [s] central-difference step of the LOS drift


def wrap(a: np.ndarray) -> np.ndarray:
    """Wrap angles to [−π, π)."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


class USVMap:
    """Error coordinates and input map of a CyberShip II group (nominal parameters)."""

    def __init__(self, params: usv3.USV3Params) -> None:
        self.params = params
        p = params
        self.mass = np.array([[p.m11, 0.0, 0.0], [0.0, p.m22, p.m23], [0.0, p.m32, p.m33]])
        self.mass_inv = np.linalg.inv(self.mass)

    def errors(self, x: np.ndarray, pose_d: np.ndarray, rate_d: np.ndarray):
        """(e, ė): eq. (28) for states x (n, 6), desired [x, y, ψ] and their rates (n, 3)."""
        psi = x[:, 2]
        c, s = np.cos(psi), np.sin(psi)
        u, v, r = x[:, 3], x[:, 4], x[:, 5]
        eta_dot = np.stack([u * c - v * s, u * s + v * c, r], axis=1)
        e = x[:, :3] - pose_d
        e[:, 2] = wrap(e[:, 2])
        return e, eta_dot - rate_d

    def control(self, x: np.ndarray, acc_d: np.ndarray, ddot_eq: np.ndarray,
                reach: np.ndarray, s: np.ndarray):
        """(τ (n, 3), s_eff (n, 3)): eq. (45) and the input-direction sliding variable Dᵀs."""
        psi = x[:, 2]
        c, sn = np.cos(psi), np.sin(psi)
        nu = x[:, 3:]
        a = acc_d + ddot_eq  # world η̈ command
        a_body = np.stack([c * a[:, 0] + sn * a[:, 1], -sn * a[:, 0] + c * a[:, 1], a[:, 2]], 1)
        u, v, r = nu[:, 0], nu[:, 1], nu[:, 2]
        nu_dot = a_body - np.stack([-r * v, r * u, np.zeros_like(r)], axis=1)
        drag = usv3.coriolis(nu, self.params, np) + usv3.damping(nu, self.params, np)
        f = reach
        f_body = np.stack([c * f[:, 0] + sn * f[:, 1], -sn * f[:, 0] + c * f[:, 1], f[:, 2]], 1)
        tau = nu_dot @ self.mass.T + drag - f_body
        s_body = np.stack([c * s[:, 0] + sn * s[:, 1], -sn * s[:, 0] + c * s[:, 1], s[:, 2]], 1)
        return tau, s_body @ self.mass_inv  # (R_b M⁻¹)ᵀ s = M⁻ᵀ R_bᵀ s (M symmetric here)


def _los_rates(th, ps, pos, nu, pc, vc):
    """LOS errors λ (n, 3), rates λ̇ (n, 3) and G = ∂λ̇/∂ν (n, 3, 5) (eq. 31, 33)."""
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ps), np.sin(ps)
    # R = R_z(ψ) R_y(θ); rows of Rᵀ
    r1 = np.stack([cp * ct, sp * ct, -st], 1)
    r2 = np.stack([-sp, cp, np.zeros_like(cp)], 1)
    r3 = np.stack([cp * st, sp * st, ct], 1)
    rt = np.stack([r1, r2, r3], 1)  # (n, 3, 3) = Rᵀ
    pe = np.einsum("nij,nj->ni", rt, pc - pos)
    a = np.einsum("nij,nj->ni", rt, vc)
    xe, ye, ze = pe[:, 0], pe[:, 1], pe[:, 2]
    q, r = nu[:, 3], nu[:, 4]
    tt = np.tan(th)
    omega = np.stack([-r * tt, q, r], 1)
    cross = np.stack([omega[:, 1] * ze - omega[:, 2] * ye, omega[:, 2] * xe - omega[:, 0] * ze,
                      omega[:, 0] * ye - omega[:, 1] * xe], 1)
    pe_dot = a - nu[:, :3] - cross
    rho = np.linalg.norm(pe, axis=1)
    h = np.maximum(np.hypot(xe, ye), H_FLOOR)
    lam = np.stack([rho, np.arctan2(-ze, h), np.arctan2(ye, xe)], 1)
    zero = np.zeros_like(xe)
    jac = np.stack([  # ∂λ̇/∂ṗ_e (n, 3, 3)
        pe / np.maximum(rho, H_FLOOR)[:, None],
        np.stack([ze * xe / h, ze * ye / h, -h], 1) / np.maximum(rho * rho, H_FLOOR)[:, None],
        np.stack([-ye, xe, zero], 1) / (h * h)[:, None],
    ], 1)
    lam_dot = np.einsum("nij,nj->ni", jac, pe_dot)
    one = np.ones_like(xe)
    dpe_dnu = np.stack([  # ∂ṗ_e/∂ν (n, 3, 5), columns u, v, w, q, r
        np.stack([-one, zero, zero, -ze, ye], 1),
        np.stack([zero, -one, zero, zero, -xe - tt * ze], 1),
        np.stack([zero, zero, -one, xe, tt * ye], 1),
    ], 1)
    return lam, lam_dot, np.einsum("nij,njk->nik", jac, dpe_dnu)


class AUVMap:
    """LOS error coordinates and input map of an underactuated ``auv5`` group (nominal)."""

    ROWS = (0, 3, 4)  # ν rows driven by [τ_u, τ_q, τ_r]

    def __init__(self, params: auv5.AUV5Params, carrot: float = 1.0) -> None:
        if carrot <= 0:
            raise ValueError(f"AUV LOS carrot distance: expected > 0, got {carrot}")
        self.params = params
        self.carrot = carrot
        self.m_act = np.array([params.m11, params.m55, params.m66], float)

    def target(self, p_d: np.ndarray, v_d: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """Carrot p_c = p_d + Δ t̂ (t̂ along v_d, or along the own heading if v_d ≈ 0)."""
        speed = np.linalg.norm(v_d, axis=1, keepdims=True)
        own = np.stack([np.cos(psi), np.sin(psi), np.zeros_like(psi)], 1)
        t_hat = np.where(speed > 1e-3, v_d / np.maximum(speed, 1e-3), own)
        return p_d + self.carrot * t_hat

    def evaluate(self, x: np.ndarray, pc: np.ndarray, vc: np.ndarray, ac: np.ndarray):
        """Return (e, ė, G, drift) of the LOS errors in one batched rate-map evaluation.

        e = [ρ − Δ, θ_L, φ_L] (eq. 31), ė (eq. 33), G = ∂λ̇/∂ν, drift = τ-free part of λ̈ (eq. 34).
        """
        n = x.shape[0]
        th, ps, pos, nu = x[:, 3], x[:, 4], x[:, :3], x[:, 5:]
        eta_dot = auv5.kinematics(x, np.zeros((n, 3)), np)
        h = np.array([0.0, FD_STEP, -FD_STEP]).repeat(n)
        rep = lambda a: np.concatenate([a, a, a])  # noqa: E731
        lam, lam_dot, g = _los_rates(
            rep(th) + h * rep(eta_dot[:, 3]), rep(ps) + h * rep(eta_dot[:, 4]),
            rep(pos) + h[:, None] * rep(eta_dot[:, :3]), rep(nu),
            rep(pc) + h[:, None] * rep(vc), rep(vc) + h[:, None] * rep(ac))
        drift = (lam_dot[n:2 * n] - lam_dot[2 * n:]) / (2.0 * FD_STEP)
        nu_free = auv5.derivative_underactuated(
            x, np.zeros((n, 3)), np.zeros((n, 5)), np.zeros((n, 3)), self.params, np)[:, 5:]
        drift = drift + np.einsum("nij,nj->ni", g[:n], nu_free)
        e = lam[:n].copy()
        e[:, 0] -= self.carrot
        return e, lam_dot[:n], g[:n], drift

    def control(self, g: np.ndarray, drift: np.ndarray, ddot_eq: np.ndarray,
                reach: np.ndarray, s: np.ndarray):
        """(τ (n, 3), s_eff = Dᵀ s (n, 3)): eq. (45) with the full decoupling matrix."""
        dmat = g[:, :, list(self.ROWS)] / self.m_act[None, None, :]
        d00 = dmat[:, 0, 0]
        floor = COS_FLOOR / self.m_act[0]
        dmat[:, 0, 0] = np.where(np.abs(d00) < floor, np.where(d00 > 0, floor, -floor), d00)
        tau = np.linalg.solve(dmat, (ddot_eq - reach - drift)[..., None])[..., 0]
        return tau, np.einsum("nji,nj->ni", dmat, s)
