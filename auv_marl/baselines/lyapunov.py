"""Lyapunov backstepping trajectory tracking of the underactuated 5-DOF AUV ([LYAP-OPT], LYAP-OPT).

The talk's "Lyapunov based trajectory tracking of an underactuated vehicle" (after Aguiar &
Hespanha, IEEE TAC 52(8), 2007), for the ``auv5`` model (τ = [τ_u, τ_q, τ_r]), tracking
p_d(t) = the agent's desired position (leader estimate + formation offset, from its LocalView).

Step 1 (coordinate transformation): body-frame error e = Rᵀ(p − p_d), R = R_z(ψ)R_y(θ), body
rate ω = [−r tan θ, q, r] (no roll); ė = −S(ω)e + v − Rᵀṗ_d.

Why δ. The vehicle has one force (τ_u) for three translational directions: the talk notes that
z₁ = v − Rᵀṗ_d + K_e e cannot always be driven to zero and drives it to a small constant δ
instead, so that the matrix multiplying the virtual inputs [u₁, ω] in ż₁ (≈ [g₁, S(Mδ)]) is
invertible; e then converges to a ball of radius ∝ ‖δ‖ (V̇₃ ≤ −λV₃ + ‖δ‖²/(2γ²)). We use
the geometric form of the same idea (reconstruction, see docs/baselines/
lyapunov_backstepping.md): the error of the point at body offset δ ahead of the vehicle,

    e_δ = Rᵀ(p + Rδ − p_d) = e + δ,      ė_δ = −S(ω)e_δ + ξ − Rᵀṗ_d,   ξ = v + ω × δ,

because ω × δ = (0, ℓr, −ℓq) for δ = (ℓ, 0, 0) is exactly the lever arm S(δ) that makes the
rates act on the point's sway and heave. Driving e_δ → 0 is then possible, and the tracking
error of the vehicle itself, ‖e‖ = ‖e_δ − δ‖, converges to ‖δ‖: a ball of radius ∝ ‖δ‖ (equal
to it for the nominal plant). In the talk's variables, z₁ converges to −K_eδ − ω × δ, a
vector of size ∝ ‖δ‖.

Step 2: V₁ = ½e_δᵀe_δ, z₁ = ξ − Rᵀṗ_d + k_e e_δ ⇒ V̇₁ = −k_e‖e_δ‖² + e_δᵀz₁ (eᵀS(ω)e = 0).
The talk's gain K_e = M⁻¹ is replaced by k_e I (M⁻¹ ≈ 0.01–0.02 s⁻¹ would be very slow).

Step 3 (backstepping for z₁): along the nominal model ż₁ = v̇ + ω̇ × δ + S(ω)Rᵀṗ_d − Rᵀp̈_d
+ k_e ė_δ is affine in τ (v̇ through τ_u, ω̇ = [−ṙ tan θ − rq/cos²θ, q̇, ṙ] through τ_q, τ_r),
ż₁ = a(x, t) + B(x, t) τ, with B invertible for δ₁ ≠ 0. τ solves a + Bτ = −e_δ − k_z z₁, so
V₂ = V₁ + ½z₁ᵀz₁ gives V̇₂ = −k_e‖e_δ‖² − k_z‖z₁‖² (the talk's steps 3–4 collapse into one:
with the lever arm, the rates need no separate backstepping step). p̈_d is a filtered finite
difference of the view's desired velocity (reconstruction).

Inputs are saturated at the vehicle limits (the proof holds only while unsaturated). The
internal dynamics (attitude, sway, heave) are those of a point-ahead (δ₁ > 0) tracker: stable
while the vehicle moves forward.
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


def _rotation(theta: float, psi: float) -> np.ndarray:
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.array([[cp * ct, -sp, cp * st], [sp * ct, cp, sp * st], [-st, 0.0, ct]])


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


@register_policy("lyapunov_backstepping")
class LyapunovBackstepping:
    """Backstepping tracker for ``auv5`` (see module docstring).

    Args:
        delta: δ (3,) [m], body-frame offset of the tracked point; δ₁ > 0 (ahead). The
            tracking error of the vehicle converges to ‖δ‖.
        k_e: Position-error gain k_e [1/s].
        k_z: Gain k_z [1/s] of z₁.
        filter_s: Time constant of the p̈_d finite-difference filter [s].

    """

    name = "lyapunov_backstepping"

    def __init__(self, delta: Any = (0.2, 0.0, 0.0), k_e: float = 0.5, k_z: float = 2.0,
                 filter_s: float = 0.1) -> None:
        self.delta = np.asarray(delta, float)
        if self.delta.shape != (3,):
            raise ValueError(f"delta: expected 3 numbers, got {self.delta.tolist()}")
        if not self.delta[0] > 0:
            raise ValueError(f"delta: the tracked point must lie ahead (delta[0] > 0), got "
                             f"{self.delta.tolist()}")
        self.k_e, self.k_z, self.filter_s = k_e, k_z, filter_s

    def reset(self, env: Any, seed: int | None) -> None:
        """Check every agent is an underactuated 5-DOF AUV; clear the derivative filters."""
        self._size = action_size(env)
        require_kinds(env.spec_core, ("underactuated_auv",), "lyapunov_backstepping")
        self._groups = {}
        for group in env.spec_core.groups:
            for agent in group.agent_names:
                self._groups[agent] = group
        self._memory: dict[str, dict[str, np.ndarray]] = {}
        self._errors: list[float] = []
        self._point_errors: list[float] = []
        self._final: dict[str, float] = {}

    def stats(self) -> dict[str, Any]:
        """Tail means of ‖e‖ (vehicle) and ‖e_δ‖ (point ahead), and the latest ‖e‖ per agent."""
        def tail(values: list[float]) -> float:
            part = values[len(values) // 2:]
            return float(np.mean(part)) if part else float("nan")

        return {"mean_tracking_error_tail": tail(self._errors),
                "mean_point_error_tail": tail(self._point_errors),
                "final_tracking_error": dict(self._final)}

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Backstepping inputs for every agent; broadcast the state every step."""
        out = {}
        for agent, view in views.items():
            group = self._groups[agent]
            tau = self.control(view, group)
            out[agent] = control_action(self._size, tau / group.input_limit, True)
        return out

    # ------------------------------------------------------------------ law
    def _nu_dot(self, group: Any, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        model = group.model
        x = model.derivative(state[None, :], tau[None, :], np.zeros((1, model.disturbance_dim)),
                             np.zeros((1, 3)), group.params_nominal, np)[0]
        return x[5:]

    def _filtered_rate(self, memory: dict, key: str, value: np.ndarray, dt: float) -> np.ndarray:
        previous = memory.get(key)
        rate = memory.get(key + "_rate", np.zeros_like(value))
        if previous is not None:
            beta = dt / (self.filter_s + dt)
            rate = (1.0 - beta) * rate + beta * (value - previous) / dt
        memory[key], memory[key + "_rate"] = value, rate
        return rate

    def control(self, view: Any, group: Any) -> np.ndarray:
        """τ = [τ_u, τ_q, τ_r] of one agent (Steps 1–3 of the module docstring)."""
        memory = self._memory.setdefault(view.agent, {})
        state = np.asarray(view.state, float)
        theta, psi = state[3], state[4]
        v, q, r = state[5:8], state[8], state[9]
        rot = _rotation(theta, psi)
        pd_dot = np.asarray(view.desired_velocity, float)
        pd_ddot = self._filtered_rate(memory, "pd_dot", pd_dot, view.dt)
        e = rot.T @ (view.position - view.desired_position)  # Step 1
        e_d = e + self.delta
        self._errors.append(float(np.linalg.norm(e)))
        self._final[view.agent] = self._errors[-1]
        self._point_errors.append(float(np.linalg.norm(e_d)))
        omega = np.array([-r * np.tan(theta), q, r])
        sk = _skew(omega)
        ref_body = rot.T @ pd_dot
        xi = v + np.cross(omega, self.delta)
        e_d_dot = -sk @ e_d + xi - ref_body
        z1 = xi - ref_body + self.k_e * e_d  # Step 2
        drift = sk @ ref_body - rot.T @ pd_ddot + self.k_e * e_d_dot

        def z1_dot(tau: np.ndarray) -> np.ndarray:  # Step 3: affine in τ
            nu_dot = self._nu_dot(group, state, tau)
            q_dot, r_dot = nu_dot[3], nu_dot[4]
            omega_dot = np.array([-r_dot * np.tan(theta) - r * q / np.cos(theta) ** 2, q_dot,
                                  r_dot])
            return nu_dot[:3] + np.cross(omega_dot, self.delta) + drift

        a0 = z1_dot(np.zeros(3))
        b = np.stack([z1_dot(col) - a0 for col in np.eye(3)], axis=1)
        target = -e_d - self.k_z * z1 - a0
        try:
            tau = np.linalg.solve(b, target)
        except np.linalg.LinAlgError:
            tau = np.linalg.lstsq(b, target, rcond=None)[0]
        return np.clip(tau, -group.input_limit, group.input_limit)
