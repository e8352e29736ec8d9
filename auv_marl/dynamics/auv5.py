"""5-DOF AUV without roll (PT-ADRC and DRPSC papers, [PT-ADRC]–[DRPSC]).

State ``[η, ν]`` (n, 10): ``η = [x, y, z, θ, ψ]`` [m, m, m, rad, rad],
``ν = [u, v, w, q, r]`` [m/s, m/s, m/s, rad/s, rad/s] relative to the water.

Kinetics ([PT-ADRC] eq. (1); [DRPSC] eq. (14)–(15)), diagonal M = diag(m11, m22, m33, m55, m66):

    M ν̇ + C(ν) ν + D(ν) ν + g(η) = τ₅ + δ
    C(ν) ν = [−m22 v r + m33 w q,  m11 u r,  −m11 u q,  −(m33 − m11) u w,  −(m11 − m22) u v]
    D(ν)   = diag(d_lin,i + d_quad,i |ν_i|)
    g(η)   = [0, 0, 0, restoring_moment · sin θ, 0]       (ρ g ΔGM_L sin θ, [DRPSC])

This is term by term the DRPSC AUV equations ([DRPSC]: u̇ = (τ_u + m₂vr − m₃wq − d₁u + f_u)/m₁,
…). C(ν) is the skew-symmetric rigid-body + added-mass Coriolis matrix of a vehicle with a
diagonal M, so νᵀC(ν)ν = 0 and, with τ = 0, δ = 0, g = 0, d(½νᵀMν)/dt = −νᵀD(ν)ν ≤ 0.
``δ`` (n, 5) are generalized body-frame forces/moments [N, N, N, N·m, N·m].

Kinematics ([DRPSC] eq. (14)), J(η) = diag(R_z(ψ) R_y(θ), diag(1, 1/cos θ)):

    ẋ = u cψ cθ − v sψ + w sθ cψ + V_x
    ẏ = u sψ cθ + v cψ + w sθ sψ + V_y
    ż = −u sθ + w cθ + V_z
    θ̇ = q,   ψ̇ = r / cos θ

**Frame and pitch-sign decision.** The paper's formulas are Fossen's NED/FRD formulas. We read
them, unchanged, in the project frame: world z **up**, body x forward, y left (port), z up.
The two readings are related by a rotation of π about x (y → −y, z → −z), under which
θ → −θ, ψ → −ψ, v, w, q, r → −v, −w, −q, −r and every equation above (kinematics, C(ν)ν,
D(ν)ν, g) maps onto itself, so the same formulas are exact in our frame with:
θ > 0 **nose-down** (docs/architecture.md), w > 0 along body z (up when level), ψ and r
counter-clockwise from +x towards +y. Consequently a vehicle with u > 0 and θ > 0 **dives**
(ż = −u sin θ < 0, z up), and ``position`` returns z up with no sign change. The restoring
moment −restoring_moment·sin θ rights the vehicle for either sign of θ. This matches the
PT-ADRC virtual point z̄ = z − ℓ sin θ ([PT-ADRC]): the nose of a nose-down vehicle is lower.

Two registered models share these kinetics: ``"auv5"`` (underactuated, τ = [τ_u, τ_q, τ_r]
mapped to τ₅ = [τ_u, 0, 0, τ_q, τ_r], [PT-ADRC]–[DRPSC]) and ``"auv5_full"`` (τ = τ₅). The
kinematics are singular at θ = ±π/2 (ψ̇ = r / cos θ); the controllers keep |θ| well below.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from auv_marl.dynamics.base import (
    ParamValue,
    VehicleModel,
    coefficient,
    limit,
    params_class,
    require,
    stack_last,
    stack_limits,
)

ETA_DIM = 5


@params_class
@dataclass(frozen=True)
class AUV5Params:
    """Parameters of the 5-DOF AUV; defaults are the WL-2 vehicle ([PT-ADRC], Table 1).

    Masses include added mass (m11 = m − X_u̇, …, m55 = I_y − M_q̇). Damping coefficients are
    stored as positive magnitudes (d_u = −X_u, d_uu = −X_|u|u, …).

    Attributes:
        m11: Surge mass [kg].
        m22: Sway mass [kg].
        m33: Heave mass [kg].
        m55: Pitch inertia [kg·m²].
        m66: Yaw inertia [kg·m²].
        d_u: Linear surge damping [kg/s].
        d_v: Linear sway damping [kg/s].
        d_w: Linear heave damping [kg/s].
        d_q: Linear pitch damping [kg·m²/s].
        d_r: Linear yaw damping [kg·m²/s].
        d_uu: Quadratic surge damping [kg/m].
        d_vv: Quadratic sway damping [kg/m].
        d_ww: Quadratic heave damping [kg/m].
        d_qq: Quadratic pitch damping [kg·m²].
        d_rr: Quadratic yaw damping [kg·m²].
        restoring_moment: ρ g ΔGM_L = W·BG_z, pitch restoring coefficient [N·m] (≥ 0: stable).
        max_force: Saturation of τ_u (τ_v, τ_w in ``auv5_full``) [N].
        max_moment: Saturation of τ_q, τ_r [N·m].

    """

    m11: ParamValue = coefficient(47.5)  # 45 + 2.5
    m22: ParamValue = coefficient(94.0)  # 45 + 49
    m33: ParamValue = coefficient(94.0)
    m55: ParamValue = coefficient(13.5)  # 6.75 + 6.75
    m66: ParamValue = coefficient(13.5)
    d_u: ParamValue = coefficient(13.5)
    d_v: ParamValue = coefficient(45.0)
    d_w: ParamValue = coefficient(44.7)
    d_q: ParamValue = coefficient(23.8)
    d_r: ParamValue = coefficient(2.72)
    d_uu: ParamValue = coefficient(6.4)
    d_vv: ParamValue = coefficient(194.8)
    d_ww: ParamValue = coefficient(41.7)
    d_qq: ParamValue = coefficient(3.9)
    d_rr: ParamValue = coefficient(4.9)
    restoring_moment: ParamValue = coefficient(8.8)
    max_force: ParamValue = limit(200.0)
    max_moment: ParamValue = limit(200.0)

    def __post_init__(self) -> None:
        for name in ("m11", "m22", "m33", "m55", "m66"):
            require(self, name, "> 0")
        for name in ("d_u", "d_v", "d_w", "d_q", "d_r", "d_uu", "d_vv", "d_ww", "d_qq", "d_rr"):
            require(self, name, ">= 0", "damping")
        require(self, "restoring_moment", ">= 0", "metacentric stability")
        require(self, "max_force", "> 0")
        require(self, "max_moment", "> 0")

    @property
    def mass_diagonal(self) -> tuple[ParamValue, ...]:
        """Diagonal of M, ``(m11, m22, m33, m55, m66)``."""
        return (self.m11, self.m22, self.m33, self.m55, self.m66)

    @property
    def d_lin(self) -> tuple[ParamValue, ...]:
        """Linear damping per DOF, ``(d_u, d_v, d_w, d_q, d_r)``."""
        return (self.d_u, self.d_v, self.d_w, self.d_q, self.d_r)

    @property
    def d_quad(self) -> tuple[ParamValue, ...]:
        """Quadratic damping per DOF, ``(d_uu, d_vv, d_ww, d_qq, d_rr)``."""
        return (self.d_uu, self.d_vv, self.d_ww, self.d_qq, self.d_rr)


WL2 = AUV5Params()
"""WL-2 ([PT-ADRC], Table 1; PT-ADRC)."""

DRPSC = AUV5Params(
    m11=25.0, m22=17.5, m33=30.0, m55=22.5, m66=15.0,
    d_u=30.0, d_v=30.0, d_w=30.0, d_q=20.0, d_r=20.0,
    d_uu=0.0, d_vv=0.0, d_ww=0.0, d_qq=0.0, d_rr=0.0,
    restoring_moment=5.0, max_force=300.0, max_moment=300.0,
)  # fmt: skip
"""DRPSC AUV ([DRPSC], Table 1): linear damping only, ρgΔGM_L = 5, saturation ±300."""


def _nu(state: Any) -> tuple[Any, Any, Any, Any, Any]:
    return state[:, 5], state[:, 6], state[:, 7], state[:, 8], state[:, 9]


def coriolis(nu: Any, params: AUV5Params, xp: Any) -> Any:
    """(n, 5) Coriolis–centripetal forces C(ν)ν ([DRPSC], eq. (15)); νᵀC(ν)ν = 0.

    Args:
        nu: (n, 5) [m/s, m/s, m/s, rad/s, rad/s] ``[u, v, w, q, r]``.
        params: AUV5Params.
        xp: Array namespace.

    """
    p = params
    u, v, w, q, r = nu[:, 0], nu[:, 1], nu[:, 2], nu[:, 3], nu[:, 4]
    return stack_last(
        [
            -p.m22 * v * r + p.m33 * w * q,
            p.m11 * u * r,
            -p.m11 * u * q,
            -(p.m33 - p.m11) * u * w,
            -(p.m11 - p.m22) * u * v,
        ],
        xp,
    )


def damping(nu: Any, params: AUV5Params, xp: Any) -> Any:
    """(n, 5) damping forces D(ν)ν = (d_lin + d_quad |ν|) ν per DOF ([PT-ADRC], Table 1)."""
    cols = [
        (d_lin + d_quad * xp.abs(nu[:, i])) * nu[:, i]
        for i, (d_lin, d_quad) in enumerate(zip(params.d_lin, params.d_quad, strict=True))
    ]
    return stack_last(cols, xp)


def restoring(eta: Any, params: AUV5Params, xp: Any) -> Any:
    """(n, 5) restoring forces g(η) = [0, 0, 0, ρgΔGM_L sin θ, 0] ([PT-ADRC]–[DRPSC])."""
    pitch = params.restoring_moment * xp.sin(eta[:, 3])
    zero = xp.zeros_like(pitch)
    return stack_last([zero, zero, zero, pitch, zero], xp)


def kinematics(state: Any, current: Any, xp: Any) -> Any:
    """(n, 5) pose rates η̇ = J(η) ν + [V_c; 0, 0] ([DRPSC] eq. (14); Fossen 2021 ch. 10).

    Args:
        state: (n, 10) ``[η, ν]``.
        current: (n, 3) [m/s] world-frame water velocity.
        xp: Array namespace.

    """
    theta, psi = state[:, 3], state[:, 4]
    u, v, w, q, r = _nu(state)
    cth, sth, cps, sps = xp.cos(theta), xp.sin(theta), xp.cos(psi), xp.sin(psi)
    return stack_last(
        [
            u * cps * cth - v * sps + w * sth * cps + current[:, 0],
            u * sps * cth + v * cps + w * sth * sps + current[:, 1],
            -u * sth + w * cth + current[:, 2],
            q,
            r / cth,
        ],
        xp,
    )


def kinetics(state: Any, tau5: Any, disturbance: Any, params: AUV5Params, xp: Any) -> Any:
    """(n, 5) ν̇ = M⁻¹(τ₅ + δ − C(ν)ν − D(ν)ν − g(η)) ([PT-ADRC] eq. (1), [DRPSC] eq. (15)).

    Args:
        state: (n, 10) ``[η, ν]``.
        tau5: (n, 5) [N, N, N, N·m, N·m] generalized body-frame input.
        disturbance: (n, 5) [N, N, N, N·m, N·m] generalized body-frame disturbance.
        params: AUV5Params.
        xp: Array namespace.

    """
    nu = state[:, ETA_DIM:]
    rhs = tau5 + disturbance - coriolis(nu, params, xp) - damping(nu, params, xp)
    rhs = rhs - restoring(state, params, xp)
    return stack_last([rhs[:, i] / m for i, m in enumerate(params.mass_diagonal)], xp)


def derivative_full(
    state: Any, tau: Any, disturbance: Any, current: Any, params: AUV5Params, xp: Any
) -> Any:
    """(n, 10) ``[η̇, ν̇]`` of the fully actuated model, τ = τ₅ (n, 5) [N, N, N, N·m, N·m]."""
    eta_dot = kinematics(state, current, xp)
    nu_dot = kinetics(state, tau, disturbance, params, xp)
    return xp.concatenate([eta_dot, nu_dot], axis=-1)


def expand_underactuated(tau: Any, xp: Any) -> Any:
    """(n, 5) τ₅ = [τ_u, 0, 0, τ_q, τ_r] from the (n, 3) underactuated input [τ_u, τ_q, τ_r]."""
    zero = xp.zeros_like(tau[:, 0])
    return stack_last([tau[:, 0], zero, zero, tau[:, 1], tau[:, 2]], xp)


def derivative_underactuated(
    state: Any, tau: Any, disturbance: Any, current: Any, params: AUV5Params, xp: Any
) -> Any:
    """(n, 10) ``[η̇, ν̇]`` of the underactuated model, τ = [τ_u, τ_q, τ_r] (n, 3) ([PT-ADRC])."""
    return derivative_full(state, expand_underactuated(tau, xp), disturbance, current, params, xp)


def computed_torque_auv5(state: Any, eta_accel_cmd: Any, params: AUV5Params, xp: Any) -> Any:
    """Feedback-linearizing input τ₅ giving the pose acceleration η̈ = ``eta_accel_cmd``.

    With η̇ = J(η)ν + V_c (V_c constant), η̈ = J(η)ν̇ + J̇(η)ν, so
    ν̇ = J⁻¹(η̈_d − J̇ν) and τ₅ = Mν̇ + C(ν)ν + D(ν)ν + g(η) (nominal: no disturbance). For
    the linear part R = R_z(ψ)R_y(θ) is orthogonal and Ṙ = R S(ω) with body rate
    ω = R_yᵀ ψ̇ e_z + θ̇ e_y = [−r tan θ, q, r], so ν̇_lin = Rᵀ a_lin − ω × ν_lin; for the angles
    q̇ = θ̈_d and, from ψ̇ = r / cos θ, ṙ = cos θ · ψ̈_d − r q tan θ.

    Args:
        state: (n, 10) ``[η, ν]``.
        eta_accel_cmd: (n, 5) [m/s², m/s², m/s², rad/s², rad/s²] desired ``[ẍ, ÿ, z̈, θ̈, ψ̈]``.
        params: AUV5Params.
        xp: Array namespace.

    Returns:
        (n, 5) [N, N, N, N·m, N·m] τ₅ for the ``auv5_full`` model (not saturated).

    """
    theta, psi = state[:, 3], state[:, 4]
    u, v, w, q, r = _nu(state)
    cth, sth, cps, sps = xp.cos(theta), xp.sin(theta), xp.cos(psi), xp.sin(psi)
    tth = sth / cth
    a = eta_accel_cmd
    # Rᵀ a = R_y(θ)ᵀ R_z(ψ)ᵀ a_lin
    b1 = cps * a[:, 0] + sps * a[:, 1]
    b2 = -sps * a[:, 0] + cps * a[:, 1]
    b3 = a[:, 2]
    body_a = (cth * b1 - sth * b3, b2, sth * b1 + cth * b3)
    om1, om2, om3 = -r * tth, q, r
    cross = (om2 * w - om3 * v, om3 * u - om1 * w, om1 * v - om2 * u)  # ω × ν_lin
    nu_dot = stack_last(
        [
            body_a[0] - cross[0],
            body_a[1] - cross[1],
            body_a[2] - cross[2],
            a[:, 3],
            cth * a[:, 4] - r * q * tth,
        ],
        xp,
    )
    nu = state[:, ETA_DIM:]
    inertial = stack_last([nu_dot[:, i] * m for i, m in enumerate(params.mass_diagonal)], xp)
    return (
        inertial + coriolis(nu, params, xp) + damping(nu, params, xp) + restoring(state, params, xp)
    )


def kinetic_energy(state: Any, params: AUV5Params, xp: Any) -> Any:
    """(n,) [J] kinetic energy ½ νᵀ M ν (rigid body + added mass)."""
    del xp
    nu = state[:, ETA_DIM:]
    return 0.5 * sum(m * nu[:, i] ** 2 for i, m in enumerate(params.mass_diagonal))


def position(state: Any, xp: Any) -> Any:
    """(n, 3) [m] world position ``[x, y, z]`` (z up; see the module docstring)."""
    del xp
    return state[:, :3]


def heading(state: Any, xp: Any) -> Any:
    """(n,) [rad] heading ψ."""
    del xp
    return state[:, 4]


def body_velocity(state: Any, tau: Any, xp: Any) -> Any:
    """(n, 5) ν = [u, v, w, q, r] relative to the water."""
    del tau, xp
    return state[:, ETA_DIM:]


def world_velocity(state: Any, tau: Any, current: Any, xp: Any) -> Any:
    """(n, 3) [m/s] ground velocity R_z(ψ)R_y(θ) [u, v, w] + V_c."""
    del tau
    return kinematics(state, current, xp)[:, :3]


def input_limit_underactuated(params: AUV5Params) -> np.ndarray:
    """(3,) bound ``[max_force, max_moment, max_moment]`` for [τ_u, τ_q, τ_r]."""
    return stack_limits(params.max_force, params.max_moment, params.max_moment)


def input_limit_full(params: AUV5Params) -> np.ndarray:
    """(5,) bound ``[F, F, F, M, M]`` for [τ_u, τ_v, τ_w, τ_q, τ_r]."""
    f, m = params.max_force, params.max_moment
    return stack_limits(f, f, f, m, m)


_PRESETS = MappingProxyType({"wl2": WL2, "drpsc": DRPSC})


def _model(
    name: str,
    kind: str,
    input_names: tuple[str, ...],
    input_units: tuple[str, ...],
    derivative: Any,
    input_limit: Any,
) -> VehicleModel:
    """Build one of the two models sharing the 5-DOF kinetics."""
    return VehicleModel(
        name=name,
        state_dim=10,
        eta_dim=ETA_DIM,
        nu_dim=5,
        input_dim=len(input_names),
        input_names=input_names,
        params_type=AUV5Params,
        derivative=derivative,
        position=position,
        heading=heading,
        body_velocity=body_velocity,
        world_velocity=world_velocity,
        input_limit=input_limit,
        disturbance_dim=5,
        presets=_PRESETS,
        default_preset="wl2",
        input_units=input_units,
        pose_index=(0, 1, 2, 3, 4),
        prefix="auv",
        kind=kind,
    )


AUV5 = _model(
    "auv5",
    "underactuated_auv",
    ("tau_u", "tau_q", "tau_r"),
    ("N", "N·m", "N·m"),
    derivative_underactuated,
    input_limit_underactuated,
)
"""Underactuated 5-DOF AUV, input [τ_u, τ_q, τ_r] ([PT-ADRC]–[DRPSC])."""

AUV5_FULL = _model(
    "auv5_full",
    "fully_actuated_auv",
    ("tau_u", "tau_v", "tau_w", "tau_q", "tau_r"),
    ("N", "N", "N", "N·m", "N·m"),
    derivative_full,
    input_limit_full,
)
"""Fully actuated 5-DOF AUV, input τ₅ (used with :func:`computed_torque_auv5`)."""
