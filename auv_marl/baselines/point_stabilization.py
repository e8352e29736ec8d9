"""Lyapunov point stabilization of the fully actuated 5-DOF AUV ([LYAP-OPT]).

[LYAP-OPT], "Point Stabilization" and "Nonlinear Control Design". Model
M ν̇ + C(ν)ν + D(ν)ν + g(η) = τ, η̇ = J(η)ν (``auv5_full``: η = [x, y, z, θ, ψ],
ν = [u, v, w, q, r], τ = [τ_u, τ_v, τ_w, τ_q, τ_r], no roll). With the error e = η − η_d
(η_d constant) and the control Lyapunov function

    V(ν, e) = ½ (νᵀ M ν + eᵀ K_P e),

V̇ = νᵀ(τ − D(ν)ν − g(η) + Jᵀ(η) K_P e) (νᵀC(ν)ν = 0), and the law

    τ = −Jᵀ(η) K_P e − K_D ν + g(η)

gives V̇ = −νᵀ(D(ν) + K_D)ν ≤ 0; LaSalle's invariance principle gives η → η_d (ν = 0 forces
Jᵀ K_P e = 0, and J is invertible for |θ| < π/2). The guarantee holds while the inputs stay
inside the vehicle's saturation limits and for the nominal parameters; angle errors are
wrapped to (−π, π].

The target η_d of each agent is read from its LocalView: the desired position (leader
estimate + formation offset), pitch 0 and the leader's heading estimate.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_marl.baselines.policy import (
    action_size,
    control_action,
    register_policy,
    require_kinds,
)
from auv_marl.dynamics.auv5 import restoring

ETA_DIM = 5


def pose_jacobian(eta: np.ndarray) -> np.ndarray:
    """(5, 5) J(η) of η̇ = J(η)ν for η = [x, y, z, θ, ψ], ν = [u, v, w, q, r] (no roll)."""
    theta, psi = eta[3], eta[4]
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    jac = np.zeros((5, 5))
    jac[:3, :3] = [[cp * ct, -sp, cp * st], [sp * ct, cp, sp * st], [-st, 0.0, ct]]
    jac[3, 3] = 1.0
    jac[4, 4] = 1.0 / ct
    return jac


def lyapunov_value(state: np.ndarray, target: np.ndarray, k_p: np.ndarray,
                   mass: np.ndarray) -> float:
    """V = ½(νᵀMν + eᵀK_P e) of one vehicle's ``[η, ν]`` (diagonal M and K_P)."""
    eta, nu = state[:ETA_DIM], state[ETA_DIM:]
    e = pose_error(eta, target)
    return 0.5 * float(np.sum(mass * nu**2) + np.sum(k_p * e**2))


def pose_error(eta: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The pose error η − η_d, with the angle components wrapped to (−π, π]."""
    e = np.asarray(eta, float) - target
    e[3:] = np.arctan2(np.sin(e[3:]), np.cos(e[3:]))
    return e


@register_policy("point_stabilization")
class PointStabilization:
    """τ = −J(η)ᵀ K_P (η − η_d) − K_D ν + g(η) (see the module docstring); no transmissions.

    Args:
        k_p: K_P, diagonal (5,) [N/m, N/m, N/m, N·m/rad, N·m/rad].
        k_d: K_D, diagonal (5,) [N·s/m, …, N·m·s/rad].

    """

    name = "point_stabilization"

    def __init__(self, k_p: Any = (12.0, 12.0, 12.0, 10.0, 10.0),
                 k_d: Any = (30.0, 30.0, 30.0, 10.0, 10.0)) -> None:
        self.k_p = np.asarray(k_p, float)
        self.k_d = np.asarray(k_d, float)
        for name, gains in (("k_p", self.k_p), ("k_d", self.k_d)):
            if gains.shape != (5,) or not np.all(np.isfinite(gains)) or np.any(gains <= 0):
                raise ValueError(f"point_stabilization: {name} must be 5 numbers > 0, "
                                 f"got {gains.tolist()}")
        self._params: dict[str, Any] = {}

    def reset(self, env: Any, seed: int | None) -> None:
        """Check that every vehicle is fully actuated; take the nominal models."""
        spec = env.spec_core
        require_kinds(spec, ("fully_actuated_auv",), self.name,
                      "the law needs an input in every degree of freedom")
        self._size = action_size(env)
        self._params = {name: group.params_nominal for group in spec.groups
                        for name in group.agent_names}
        self._limits = {name: np.asarray(group.input_limit, float) for group in spec.groups
                        for name in group.agent_names}

    def target(self, view: Any) -> np.ndarray:
        """η_d of one agent: desired position, pitch 0, leader heading estimate."""
        return np.concatenate([view.desired_position, [0.0, view.leader_heading]])

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """τ of every agent, as normalized control-mode actions."""
        actions = {}
        for name, view in views.items():
            state = np.asarray(view.state, float)
            eta, nu = state[:ETA_DIM], state[ETA_DIM:]
            e = pose_error(eta, self.target(view))
            g = restoring(state[None], self._params[name], np)[0]
            tau = -pose_jacobian(eta).T @ (self.k_p * e) - self.k_d * nu + g
            actions[name] = control_action(self._size, tau / self._limits[name], False)
        return actions

    def stats(self) -> dict[str, Any]:
        """No counters."""
        return {}
