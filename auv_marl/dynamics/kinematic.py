"""Kinematic 4-DOF AUV of the EMPC paper ([EMPC], eq. 1–2).

State ``η = [x, y, z, ψ]`` (n, 4) [m, m, m, rad]; input ``τ = [u, v, w, r]`` (n, 4)
[m/s, m/s, m/s, rad/s]: commanded surge, sway, heave speeds (body frame, heave along world z
since the model has no pitch) and yaw rate. The velocities are inputs, not states, so
``body_velocity`` returns ``τ`` itself.

    ẋ = u cos ψ − v sin ψ + δ_x + V_x        # [EMPC], eq. (1)
    ẏ = u sin ψ + v cos ψ + δ_y + V_y
    ż = w + δ_z + V_z
    ψ̇ = r + δ_ψ

with ``δ`` (n, 4) the world-frame disturbance C(t) of [EMPC] (bounded, ‖C‖ ≤ C₀) and ``V``
(n, 3) the world-frame water velocity. Bounds ([EMPC], eq. 2): |u|, |v|, |w| ≤ a = 2 m/s,
|r| ≤ r̄ = 1 rad/s. z is up (docs/architecture.md), so w > 0 rises. The EMPC paper does not
fix the sense of its z axis; we take it to be ours, so its reference z = t is a climb.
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


@params_class
@dataclass(frozen=True)
class KinematicAUVParams:
    """Input bounds of the kinematic AUV ([EMPC], eq. 2).

    Attributes:
        max_linear_speed: a, bound on |u|, |v|, |w| [m/s].
        max_yaw_rate: r̄, bound on |r| [rad/s].

    """

    max_linear_speed: ParamValue = limit(2.0)
    max_yaw_rate: ParamValue = limit(1.0)

    def __post_init__(self) -> None:
        require(self, "max_linear_speed", "> 0")
        require(self, "max_yaw_rate", "> 0")


def derivative(state: Any, tau: Any, disturbance: Any, current: Any, params: Any, xp: Any) -> Any:
    """State derivative of the kinematic AUV, [EMPC] eq. (1).

    Args:
        state: (n, 4) [m, m, m, rad] pose ``[x, y, z, ψ]``.
        tau: (n, 4) [m/s, m/s, m/s, rad/s] commanded ``[u, v, w, r]`` (already saturated).
        disturbance: (n, 4) [m/s, m/s, m/s, rad/s] world-frame velocity perturbation.
        current: (n, 3) [m/s] world-frame water velocity.
        params: KinematicAUVParams (unused: bounds act through saturation by the caller).
        xp: Array namespace.

    Returns:
        (n, 4) ``[ẋ, ẏ, ż, ψ̇]``.

    """
    del params
    psi = state[:, 3]
    c, s = xp.cos(psi), xp.sin(psi)
    u, v, w, r = tau[:, 0], tau[:, 1], tau[:, 2], tau[:, 3]
    return stack_last(
        [
            u * c - v * s + disturbance[:, 0] + current[:, 0],
            u * s + v * c + disturbance[:, 1] + current[:, 1],
            w + disturbance[:, 2] + current[:, 2],
            r + disturbance[:, 3],
        ],
        xp,
    )


def position(state: Any, xp: Any) -> Any:
    """(n, 3) [m] world position ``[x, y, z]`` (z up)."""
    del xp
    return state[:, :3]


def heading(state: Any, xp: Any) -> Any:
    """(n,) [rad] heading ψ."""
    del xp
    return state[:, 3]


def body_velocity(state: Any, tau: Any, xp: Any) -> Any:
    """(n, 4) [m/s, m/s, m/s, rad/s] the commanded velocities ``τ`` themselves."""
    del state, xp
    return tau


def world_velocity(state: Any, tau: Any, current: Any, xp: Any) -> Any:
    """(n, 3) [m/s] ground velocity ``R_z(ψ) [u, v, w] + V_c`` (excludes the disturbance)."""
    psi = state[:, 3]
    c, s = xp.cos(psi), xp.sin(psi)
    u, v, w = tau[:, 0], tau[:, 1], tau[:, 2]
    return stack_last(
        [u * c - v * s + current[:, 0], u * s + v * c + current[:, 1], w + current[:, 2]],
        xp,
    )


def input_limit(params: KinematicAUVParams) -> np.ndarray:
    """(4,) bound ``[a, a, a, r̄]`` [m/s, m/s, m/s, rad/s] ([EMPC], eq. 2)."""
    a = params.max_linear_speed
    return stack_limits(a, a, a, params.max_yaw_rate)


KINEMATIC_AUV = VehicleModel(
    name="kinematic_auv",
    state_dim=4,
    eta_dim=4,
    nu_dim=4,
    input_dim=4,
    input_names=("u", "v", "w", "r"),
    params_type=KinematicAUVParams,
    derivative=derivative,
    position=position,
    heading=heading,
    body_velocity=body_velocity,
    world_velocity=world_velocity,
    input_limit=input_limit,
    disturbance_dim=4,
    presets=MappingProxyType({"empc": KinematicAUVParams()}),
    default_preset="empc",
    input_units=("m/s", "m/s", "m/s", "rad/s"),
    pose_index=(0, 1, 2, None, 3),
    prefix="auv",
    kind="kinematic",
)
