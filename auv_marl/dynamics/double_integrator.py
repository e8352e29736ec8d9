"""Feedback-linearized 5-DOF AUV as a double integrator per axis (LMI paper, [LMI]).

The LMI paper turns the 5-DOF AUV (η = [x, y, z, θ, ψ]) into ς̇₁ = ς₂, ς̇₂ = u by input–output
linearization (Lie derivatives). State ``ξ = [ξ₁, ξ₂]`` (n, 10)
``[x, y, z, θ, ψ, ẋ, ẏ, ż, θ̇, ψ̇]`` [m, m, m, rad, rad, m/s, m/s, m/s, rad/s, rad/s]; input
``u`` (n, 5) [m/s², m/s², m/s², rad/s², rad/s²] pose accelerations:

    ξ̇₁ = ξ₂ + [V_c; 0, 0]                    # [LMI] (current term: our convention)
    ξ̇₂ = u + δ

with ``δ`` (n, 5) the generalized disturbance (pose accelerations) and ``V_c`` (n, 3) the
world-frame water velocity. As in the dynamic models, ``ξ₂`` is the pose rate relative to the
water; with zero current it is the paper's model exactly. The exact zero-order-hold
discretization with period T is [LMI]'s ``ξ(k+1) = C ξ(k) + B u(k)``,
``C = [[I₅, T I₅], [0, I₅]]``, ``B = [T²/2 I₅; T I₅]`` (:func:`discrete_matrices`,
:func:`double_integrator_step`). RK4 with the input held constant over a step reproduces it
exactly (the solution is a quadratic polynomial in t).

``max_acceleration`` is a box bound used for saturation and action scaling; the paper's
nonconvex input set ([LMI], union of three unit balls centred at 0 and ±[1, 1, 0, 0, 0]) lies
inside the default box of 2.5 (its largest component is 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from auv_marl.dynamics.base import (
    ParamValue,
    VehicleModel,
    limit,
    params_class,
    require,
    stack_last,
    stack_limits,
)

DOF = 5  # [x, y, z, θ, ψ]


@params_class
@dataclass(frozen=True)
class DoubleIntegratorParams:
    """Input bound of the double-integrator AUV.

    Attributes:
        max_acceleration: Box bound on every component of ``u`` [m/s² or rad/s²].

    """

    max_acceleration: ParamValue = limit(2.5)

    def __post_init__(self) -> None:
        require(self, "max_acceleration", "> 0")


def discrete_matrices(dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretization of the double integrator ([LMI]).

    Args:
        dt: Sampling period T [s], > 0.

    Returns:
        ``(C, B)``: (10, 10) ``[[I₅, T I₅], [0, I₅]]`` and (10, 5) ``[T²/2 I₅; T I₅]``, so that
        ``ξ(k+1) = C ξ(k) + B u(k)`` for a column state.

    Raises:
        ValueError: If ``dt`` is not positive.

    """
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt!r}")
    eye = np.eye(DOF)
    zero = np.zeros((DOF, DOF))
    c_mat = np.block([[eye, dt * eye], [zero, eye]])
    b_mat = np.vstack([0.5 * dt**2 * eye, dt * eye])
    return c_mat, b_mat


def double_integrator_step(xi: Any, u: Any, dt: float, xp: Any) -> Any:
    """One exact step ``ξ(k+1) = C ξ(k) + B u(k)`` ([LMI]), no current or disturbance.

    Args:
        xi: (n, 10) state ``[pose, pose rates]``.
        u: (n, 5) pose accelerations, held over the step.
        dt: Period T [s].
        xp: Array namespace.

    Returns:
        (n, 10) next state.

    """
    pose, rate = xi[:, :DOF], xi[:, DOF:]
    return xp.concatenate([pose + dt * rate + (0.5 * dt**2) * u, rate + dt * u], axis=-1)


def derivative(state: Any, tau: Any, disturbance: Any, current: Any, params: Any, xp: Any) -> Any:
    """State derivative ``ξ̇ = [ξ₂ + [V_c; 0, 0], u + δ]`` ([LMI]).

    Args:
        state: (n, 10) ``[x, y, z, θ, ψ, ẋ, ẏ, ż, θ̇, ψ̇]``.
        tau: (n, 5) [m/s², rad/s²] pose accelerations (already saturated).
        disturbance: (n, 5) [m/s², rad/s²] acceleration disturbance.
        current: (n, 3) [m/s] world-frame water velocity.
        params: DoubleIntegratorParams (unused: the bound acts through saturation).
        xp: Array namespace.

    Returns:
        (n, 10) state derivative.

    """
    del params
    rate = state[:, DOF:]
    pose_dot = stack_last(
        [
            rate[:, 0] + current[:, 0],
            rate[:, 1] + current[:, 1],
            rate[:, 2] + current[:, 2],
            rate[:, 3],
            rate[:, 4],
        ],
        xp,
    )
    return xp.concatenate([pose_dot, tau + disturbance], axis=-1)


def position(state: Any, xp: Any) -> Any:
    """(n, 3) [m] world position ``[x, y, z]`` (z up)."""
    del xp
    return state[:, :3]


def heading(state: Any, xp: Any) -> Any:
    """(n,) [rad] heading ψ."""
    del xp
    return state[:, 4]


def body_velocity(state: Any, tau: Any, xp: Any) -> Any:
    """(n, 5) velocity part ξ₂ = pose rates relative to the water (not body-frame axes)."""
    del tau, xp
    return state[:, DOF:]


def world_velocity(state: Any, tau: Any, current: Any, xp: Any) -> Any:
    """(n, 3) [m/s] ground velocity ``[ẋ, ẏ, ż] + V_c``."""
    del tau, xp
    return state[:, DOF : DOF + 3] + current


def input_limit(params: DoubleIntegratorParams) -> np.ndarray:
    """(5,) box bound ``max_acceleration`` on each acceleration component."""
    a = params.max_acceleration
    return stack_limits(a, a, a, a, a)


DOUBLE_INTEGRATOR_AUV = VehicleModel(
    name="double_integrator_auv",
    state_dim=2 * DOF,
    eta_dim=DOF,
    nu_dim=DOF,
    input_dim=DOF,
    input_names=("a_x", "a_y", "a_z", "a_theta", "a_psi"),
    params_type=DoubleIntegratorParams,
    derivative=derivative,
    position=position,
    heading=heading,
    body_velocity=body_velocity,
    world_velocity=world_velocity,
    input_limit=input_limit,
    disturbance_dim=DOF,
    presets=MappingProxyType({"lmi": DoubleIntegratorParams()}),
    default_preset="lmi",
    input_units=("m/s²", "m/s²", "m/s²", "rad/s²", "rad/s²"),
    pose_index=(0, 1, 2, 3, 4),
    prefix="auv",
    kind="pose_double_integrator",
)
