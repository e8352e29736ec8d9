"""3-DOF surface vessel: CyberShip II (DRPSC paper, [DRPSC] eq. (6)–(9), Tables 2–3).

State ``[η, ν]`` (n, 6): ``η = [x, y, ψ]`` [m, m, rad] (z = 0 at the surface),
``ν = [u, v, r]`` [m/s, m/s, rad/s] relative to the water; fully actuated body-frame input
``τ = [τ_x, τ_y, τ_ψ]`` (n, 3) [N, N, N·m].

    η̇ = R(ψ) ν + [V_x, V_y, 0]                    # [DRPSC] eq. (6); Fossen 2021 ch. 10
    M ν̇ + C(ν) ν + D(ν) ν = τ + δ                  # [DRPSC] eq. (6)

Matrices ([DRPSC] Table 2; Skjetne, Smogeli & Fossen 2004, "A nonlinear ship manoeuvering
model: identification and adaptive control with experiments for a model ship", Modeling,
Identification and Control 25(1)):

    M = [[m − X_u̇, 0, 0], [0, m − Y_v̇, m x_g − Y_ṙ], [0, m x_g − N_v̇, I_z − N_ṙ]]
    C(ν) = [[0, 0, c13], [0, 0, c23], [−c13, −c23, 0]],
        c13 = −m22 v − ½(m23 + m32) r,   c23 = m11 u
    d11 = −X_u − X_|u|u |u| − X_uuu u²
    d22 = −Y_v − Y_|v|v |v| − Y_|r|v |r|,   d23 = −Y_r − Y_|v|r |v| − Y_|r|r |r|
    d32 = −N_v − N_|v|v |v| − N_|r|v |r|,   d33 = −N_r − N_|v|r |v| − N_|r|r |r|
    D(ν) ν = [d11 u, d22 v + d23 r, d32 v + d33 r]

Reconstructions: Table 3 lost every minus sign; signs follow the CyberShip II literature
([DRPSC]), and Y_|r|v printed 8.05 is −0.805. Table 2 writes c13 = −m22 v − m23 r; we use
½(m23 + m32) (Fossen 2021: added-mass Coriolis C_A(ν) with
½(Y_ṙ + N_v̇)) so C stays
skew-symmetric for any parameters; with Y_ṙ = N_v̇ (the preset) both are identical.

Frame: the formulas are written for NED/FRD; as for the 5-DOF AUV (see ``auv5``), reading them
in the project frame (z up, body y to port) is exact because the horizontal model is invariant
under y → −y, ψ → −ψ, v → −v, r → −r. So ψ and r are counter-clockwise and τ_y pushes to port.

**Operating envelope.** With the cross terms above, D(ν) is not positive definite for all ν.
d11 > 0 always; the sway–yaw block's symmetric part is positive definite (min eigenvalue
> 0.1) on ``|v| ≤ 5 m/s, |r| ≤ 1.5 rad/s`` (any u) and loses definiteness at |r| ≈ 1.64 rad/s
(v = 0) and |v| ≈ 9.4 m/s (r = 0), found on a grid and checked in
``tests/dynamics/test_usv3.py``. Inside the envelope, with τ = 0 and δ = 0, kinetic energy
½νᵀMν never increases. The vessel's physical envelope (≈ 1 m/s, ≈ 1 rad/s) lies well inside.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from auv_marl.dynamics.base import (
    ParamValue,
    VehicleModel,
    all_concrete,
    coefficient,
    limit,
    params_class,
    require,
    stack_last,
    stack_limits,
)

ETA_DIM = 3
ENVELOPE_MAX_SWAY = 5.0  # [m/s] |v| bound of the documented envelope
ENVELOPE_MAX_YAW_RATE = 1.5  # [rad/s] |r| bound of the documented envelope


@params_class
@dataclass(frozen=True)
class USV3Params:
    """CyberShip II parameters ([DRPSC], Table 3), hydrodynamic derivatives with their signs.

    Names map to Fossen/SNAME notation: ``X_udot`` = X_u̇, ``X_uu`` = X_|u|u, ``Y_vv`` = Y_|v|v,
    ``Y_rv`` = Y_|r|v, ``Y_vr`` = Y_|v|r, ``Y_rr`` = Y_|r|r, ``N_vv`` = N_|v|v, ``N_rv`` = N_|r|v,
    ``N_vr`` = N_|v|r, ``N_rr`` = N_|r|r; ``X_uuu`` multiplies u²·u.

    Attributes:
        m: Mass [kg].
        I_z: Yaw moment of inertia [kg·m²].
        x_g: Longitudinal centre of gravity [m].
        X_udot: Surge added mass [kg].
        Y_vdot: Sway added mass [kg].
        Y_rdot: Sway–yaw added mass [kg·m].
        N_vdot: Yaw–sway added mass [kg·m].
        N_rdot: Yaw added inertia [kg·m²].
        X_u: Linear surge damping [kg/s] (≤ 0).
        X_uu: Quadratic surge damping [kg/m] (≤ 0).
        X_uuu: Cubic surge damping [kg·s/m²] (≤ 0).
        Y_v: Linear sway damping [kg/s] (≤ 0).
        Y_vv: Quadratic sway damping [kg/m] (≤ 0).
        Y_rv: Sway force from |r|v [kg].
        Y_r: Sway force from r [kg·m/s].
        Y_vr: Sway force from |v|r [kg].
        Y_rr: Sway force from |r|r [kg·m].
        N_v: Yaw moment from v [kg·m/s].
        N_vv: Yaw moment from |v|v [kg].
        N_rv: Yaw moment from |r|v [kg·m].
        N_r: Linear yaw damping [kg·m²/s] (≤ 0).
        N_vr: Yaw moment from |v|r [kg·m].
        N_rr: Quadratic yaw damping [kg·m²] (≤ 0).
        max_force: Saturation of τ_x, τ_y [N].
        max_moment: Saturation of τ_ψ [N·m].

    """

    m: ParamValue = coefficient(23.8)
    I_z: ParamValue = coefficient(1.76)
    x_g: ParamValue = coefficient(0.046)
    X_udot: ParamValue = coefficient(-2.0)
    Y_vdot: ParamValue = coefficient(-10.0)
    Y_rdot: ParamValue = coefficient(0.0)
    N_vdot: ParamValue = coefficient(0.0)
    N_rdot: ParamValue = coefficient(-1.0)
    X_u: ParamValue = coefficient(-0.7225)
    X_uu: ParamValue = coefficient(-1.3274)
    X_uuu: ParamValue = coefficient(-5.8664)
    Y_v: ParamValue = coefficient(-0.8612)
    Y_vv: ParamValue = coefficient(-36.2823)
    Y_rv: ParamValue = coefficient(-0.805)
    Y_r: ParamValue = coefficient(0.1079)
    Y_vr: ParamValue = coefficient(-0.845)
    Y_rr: ParamValue = coefficient(-3.45)
    N_v: ParamValue = coefficient(0.1052)
    N_vv: ParamValue = coefficient(5.0437)
    N_rv: ParamValue = coefficient(0.13)
    N_r: ParamValue = coefficient(-1.9)
    N_vr: ParamValue = coefficient(0.08)
    N_rr: ParamValue = coefficient(-0.75)
    max_force: ParamValue = limit(300.0)
    max_moment: ParamValue = limit(300.0)

    def __post_init__(self) -> None:
        require(self, "m", "> 0")
        require(self, "I_z", "> 0")
        for name in ("X_u", "X_uu", "X_uuu", "Y_v", "Y_vv", "N_r", "N_rr"):
            require(self, name, "<= 0", "damping derivative")
        require(self, "max_force", "> 0")
        require(self, "max_moment", "> 0")
        if not all_concrete(self):
            return
        for name in ("m11", "m22", "m33"):
            value = np.asarray(getattr(self, name), dtype=float)
            if np.any(value <= 0):
                raise ValueError(
                    f"USV3Params.{name} (mass incl. added mass) must be > 0, got "
                    f"{float(np.min(value))!r}"
                )
        det = np.asarray(self.m22 * self.m33 - self.m23 * self.m32, dtype=float)
        if np.any(det <= 0):
            raise ValueError(
                "USV3Params: mass matrix must be positive definite, got "
                f"m22·m33 − m23·m32 = {float(np.min(det))!r}"
            )

    @property
    def m11(self) -> ParamValue:
        """Surge mass m − X_u̇ [kg]."""
        return self.m - self.X_udot

    @property
    def m22(self) -> ParamValue:
        """Sway mass m − Y_v̇ [kg]."""
        return self.m - self.Y_vdot

    @property
    def m23(self) -> ParamValue:
        """Sway–yaw coupling m x_g − Y_ṙ [kg·m]."""
        return self.m * self.x_g - self.Y_rdot

    @property
    def m32(self) -> ParamValue:
        """Yaw–sway coupling m x_g − N_v̇ [kg·m]."""
        return self.m * self.x_g - self.N_vdot

    @property
    def m33(self) -> ParamValue:
        """Yaw inertia I_z − N_ṙ [kg·m²]."""
        return self.I_z - self.N_rdot


CYBERSHIP2 = USV3Params()
"""CyberShip II ([DRPSC], Tables 2–3), saturation ±300 ([DRPSC])."""


def coriolis(nu: Any, params: USV3Params, xp: Any) -> Any:
    """(n, 3) C(ν)ν, rigid body + added mass, skew-symmetric ([DRPSC] Table 2; Fossen 2021)."""
    p = params
    u, v, r = nu[:, 0], nu[:, 1], nu[:, 2]
    c13 = -p.m22 * v - 0.5 * (p.m23 + p.m32) * r
    c23 = p.m11 * u
    return stack_last([c13 * r, c23 * r, -c13 * u - c23 * v], xp)


def damping_matrix_entries(nu: Any, params: USV3Params, xp: Any) -> tuple[Any, ...]:
    """Return the entries ``(d11, d22, d23, d32, d33)`` of D(ν), each (n,) ([DRPSC] Table 2)."""
    p = params
    au, av, ar = xp.abs(nu[:, 0]), xp.abs(nu[:, 1]), xp.abs(nu[:, 2])
    u = nu[:, 0]
    d11 = -p.X_u - p.X_uu * au - p.X_uuu * u * u
    d22 = -p.Y_v - p.Y_vv * av - p.Y_rv * ar
    d23 = -p.Y_r - p.Y_vr * av - p.Y_rr * ar
    d32 = -p.N_v - p.N_vv * av - p.N_rv * ar
    d33 = -p.N_r - p.N_vr * av - p.N_rr * ar
    return d11, d22, d23, d32, d33


def damping(nu: Any, params: USV3Params, xp: Any) -> Any:
    """(n, 3) damping forces D(ν)ν [N, N, N·m]."""
    d11, d22, d23, d32, d33 = damping_matrix_entries(nu, params, xp)
    u, v, r = nu[:, 0], nu[:, 1], nu[:, 2]
    return stack_last([d11 * u, d22 * v + d23 * r, d32 * v + d33 * r], xp)


def kinematics(state: Any, current: Any, xp: Any) -> Any:
    """(n, 3) η̇ = R(ψ)ν + [V_x, V_y, 0] ([DRPSC], eq. (6)); the vertical current is ignored."""
    psi = state[:, 2]
    u, v, r = state[:, 3], state[:, 4], state[:, 5]
    c, s = xp.cos(psi), xp.sin(psi)
    return stack_last([u * c - v * s + current[:, 0], u * s + v * c + current[:, 1], r], xp)


def kinetics(state: Any, tau: Any, disturbance: Any, params: USV3Params, xp: Any) -> Any:
    """(n, 3) ν̇ = M⁻¹(τ + δ − C(ν)ν − D(ν)ν) ([DRPSC], eq. (6)), M⁻¹ in closed form.

    Args:
        state: (n, 6) ``[x, y, ψ, u, v, r]``.
        tau: (n, 3) [N, N, N·m] body-frame input.
        disturbance: (n, 3) [N, N, N·m] body-frame generalized disturbance.
        params: USV3Params.
        xp: Array namespace.

    """
    p = params
    nu = state[:, ETA_DIM:]
    b = tau + disturbance - coriolis(nu, p, xp) - damping(nu, p, xp)
    det = p.m22 * p.m33 - p.m23 * p.m32
    return stack_last(
        [
            b[:, 0] / p.m11,
            (p.m33 * b[:, 1] - p.m23 * b[:, 2]) / det,
            (p.m22 * b[:, 2] - p.m32 * b[:, 1]) / det,
        ],
        xp,
    )


def derivative(
    state: Any, tau: Any, disturbance: Any, current: Any, params: USV3Params, xp: Any
) -> Any:
    """(n, 6) ``[η̇, ν̇]`` of CyberShip II; τ, δ (n, 3) body frame, current (n, 3) world."""
    return xp.concatenate(
        [kinematics(state, current, xp), kinetics(state, tau, disturbance, params, xp)], axis=-1
    )


def kinetic_energy(state: Any, params: USV3Params, xp: Any) -> Any:
    """(n,) [J] kinetic energy ½νᵀMν = ½(m11 u² + m22 v² + (m23 + m32) v r + m33 r²)."""
    del xp
    p = params
    u, v, r = state[:, 3], state[:, 4], state[:, 5]
    return 0.5 * (p.m11 * u * u + p.m22 * v * v + (p.m23 + p.m32) * v * r + p.m33 * r * r)


def position(state: Any, xp: Any) -> Any:
    """(n, 3) [m] world position ``[x, y, 0]``."""
    return stack_last([state[:, 0], state[:, 1], xp.zeros_like(state[:, 0])], xp)


def heading(state: Any, xp: Any) -> Any:
    """(n,) [rad] heading ψ."""
    del xp
    return state[:, 2]


def body_velocity(state: Any, tau: Any, xp: Any) -> Any:
    """(n, 3) ν = [u, v, r] relative to the water."""
    del tau, xp
    return state[:, ETA_DIM:]


def world_velocity(state: Any, tau: Any, current: Any, xp: Any) -> Any:
    """(n, 3) [m/s] ground velocity ``[ẋ, ẏ, 0]`` including the horizontal current."""
    del tau
    rates = kinematics(state, current, xp)
    return stack_last([rates[:, 0], rates[:, 1], xp.zeros_like(rates[:, 0])], xp)


def input_limit(params: USV3Params) -> np.ndarray:
    """(3,) bound ``[max_force, max_force, max_moment]`` for [τ_x, τ_y, τ_ψ]."""
    return stack_limits(params.max_force, params.max_force, params.max_moment)


USV3 = VehicleModel(
    name="usv3",
    state_dim=6,
    eta_dim=ETA_DIM,
    nu_dim=3,
    input_dim=3,
    input_names=("tau_x", "tau_y", "tau_psi"),
    params_type=USV3Params,
    derivative=derivative,
    position=position,
    heading=heading,
    body_velocity=body_velocity,
    world_velocity=world_velocity,
    input_limit=input_limit,
    disturbance_dim=3,
    presets=MappingProxyType({"cybership2": CYBERSHIP2}),
    default_preset="cybership2",
    input_units=("N", "N", "N·m"),
    pose_index=(0, 1, None, None, 2),
    prefix="usv",
    kind="surface_vessel",
)
