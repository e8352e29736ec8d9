"""Lyapunov backstepping trajectory tracking of the underactuated 5-DOF AUV (SPEC §5, LYAP-OPT).

The talk's "Lyapunov based trajectory tracking of an underactuated vehicle" (after Aguiar &
Hespanha, IEEE TAC 52(8), 2007), for the ``auv5`` model (τ = [τ_u, τ_q, τ_r]), tracking
p_d(t) = the agent's desired position (leader estimate + formation offset, from its LocalView):

Step 1 (coordinate transformation): e = Rᵀ(p − p_d), R = R_z(ψ)R_y(θ); with the body rate
ω = [−r tan θ, q, r] (no roll), ė = −S(ω)e + v − Rᵀṗ_d.

Step 2: V₁ = ½eᵀe, z₁ = v − Rᵀṗ_d + K_e e, so V̇₁ = −eᵀK_e e + eᵀz₁ (eᵀS(ω)e = 0). The talk
uses K_e = M⁻¹; we take K_e = k_e I (reconstruction: M⁻¹ ≈ 0.01–0.02 s⁻¹ would be very slow).

Step 3 (backstepping for z₁): φ = z₁ − δ, V₂ = V₁ + ½φᵀφ. Along the nominal model
ż₁ = v̇ + S(ω)Rᵀṗ_d − Rᵀp̈_d + K_e(−S(ω)e + v − Rᵀṗ_d) is affine in μ = [τ_u, q, r]:
ż₁ = a(x, t) + B(x, t) μ (v̇ from the model: Coriolis terms are linear in q, r). The virtual
control α solves a + Bα = −e − K_φ φ (damped least squares; the talk's u₁ = [1 0]α), so
V̇₂ = −eᵀK_e e + eᵀδ − φᵀK_φφ + φᵀB_ω z₂ with z₂ = [q, r] − [α_q, α_r].
The constant δ keeps B invertible when the surge speed is small (why z₁ is driven to δ and
not to 0); on the WL-2 vehicle B is also invertible at u ≠ 0 because m₁₁ ≠ m₂₂, m₃₃.

Step 4 (backstepping for z₂): V₃ = V₂ + ½z₂ᵀz₂ with ż₂ = −B_ωᵀφ − K_z z₂, realised by computed
torque on the pitch and yaw rows of the nominal model (τ_q, τ_r; the talk's
u₂ = G₂⁻¹(… − K_z z₂)). α̇ is a filtered finite difference (reconstruction: the talk's "…"
contains the analytic α̇). Then V̇₃ = −eᵀK_e e + eᵀδ − φᵀK_φφ − z₂ᵀK_z z₂ and, by Young's
inequality, V̇₃ ≤ −λV₃ + ‖δ‖²/(2k_e): the error converges to a ball of radius ∝ ‖δ‖.

Inputs are saturated at the vehicle limits (the proof holds only while unsaturated).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_marl.baselines.policy import action_size, register_policy


def _rotation(theta: float, psi: float) -> np.ndarray:
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.array([[cp * ct, -sp, cp * st], [sp * ct, cp, sp * st], [-st, 0.0, ct]])


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


@register_policy("lyapunov_backstepping")
class LyapunovBackstepping:
    """Backstepping tracker for ``auv5`` (see module docstring).

    Args:
        delta: δ (3,) [m/s], the constant z₁ is driven to; the error ball scales with ‖δ‖.
        k_e: Position-error gain k_e [1/s].
        k_phi: K_φ (scalar gain) [1/s].
        k_z: K_z (scalar gain) [1/s].
        max_rate: Bound on the virtual angular rates α_q, α_r [rad/s].
        filter_s: Time constant of the α̇ and p̈_d finite-difference filters [s].

    """

    name = "lyapunov_backstepping"

    def __init__(self, delta: Any = (0.0, 0.0, -0.05), k_e: float = 0.4, k_phi: float = 1.0,
                 k_z: float = 2.0, max_rate: float = 0.6, filter_s: float = 0.1) -> None:
        self.delta = np.asarray(delta, float)
        if self.delta.shape != (3,):
            raise ValueError(f"delta: expected 3 numbers, got {self.delta.tolist()}")
        self.k_e, self.k_phi, self.k_z = k_e, k_phi, k_z
        self.max_rate, self.filter_s = max_rate, filter_s

    def reset(self, env: Any, seed: int | None) -> None:
        """Check every agent is an ``auv5``; clear the derivative filters."""
        self._size = action_size(env)
        self._groups = {}
        for group in env.spec_core.groups:
            if group.model.name != "auv5":
                raise ValueError(
                    f"lyapunov_backstepping: model {group.model.name!r} is not supported "
                    "(needs the underactuated 5-DOF 'auv5')"
                )
            for agent in group.agent_names:
                self._groups[agent] = group
        self._memory: dict[str, dict[str, np.ndarray]] = {}
        self._errors: list[float] = []

    def stats(self) -> dict[str, Any]:
        """Mean body-frame error norm over the last half of the run so far."""
        tail = self._errors[len(self._errors) // 2:]
        return {"mean_tracking_error_tail": float(np.mean(tail)) if tail else float("nan")}

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Backstepping inputs for every agent; broadcast the state every step."""
        out = {}
        for agent, view in views.items():
            group = self._groups[agent]
            tau = self.control(view, group)
            action = np.zeros(self._size, dtype=np.float32)
            action[:3] = np.clip(tau / group.input_limit, -1.0, 1.0)
            action[-1] = 1.0
            out[agent] = action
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
        """τ = [τ_u, τ_q, τ_r] of one agent (Steps 1–4 of the module docstring)."""
        memory = self._memory.setdefault(view.agent, {})
        state = np.asarray(view.state, float)
        theta, psi = state[3], state[4]
        v = state[5:8]
        rot = _rotation(theta, psi)
        pd_dot = np.asarray(view.desired_velocity, float)
        pd_ddot = self._filtered_rate(memory, "pd_dot", pd_dot, view.dt)
        e = rot.T @ (view.position - view.desired_position)  # Step 1
        self._errors.append(float(np.linalg.norm(e)))
        ref_body = rot.T @ pd_dot
        z1 = v - ref_body + self.k_e * e  # Step 2
        phi = z1 - self.delta

        def z1_dot(q: float, r: float, tau_u: float) -> np.ndarray:
            s = state.copy()
            s[8], s[9] = q, r
            v_dot = self._nu_dot(group, s, np.array([tau_u, 0.0, 0.0]))[:3]
            omega = np.array([-r * np.tan(theta), q, r])
            sk = _skew(omega)
            return v_dot + sk @ ref_body - rot.T @ pd_ddot + self.k_e * (-sk @ e + v - ref_body)

        a0 = z1_dot(0.0, 0.0, 0.0)  # Step 3: ż₁ = a0 + B μ, μ = [τ_u, q, r]
        b = np.stack([z1_dot(0.0, 0.0, 1.0) - a0, z1_dot(1.0, 0.0, 0.0) - a0,
                      z1_dot(0.0, 1.0, 0.0) - a0], axis=1)
        target = -e - self.k_phi * phi - a0
        damping = 1e-4 * np.trace(b.T @ b) / 3.0
        alpha = np.linalg.solve(b.T @ b + damping * np.eye(3), b.T @ target)
        limit = group.input_limit
        tau_u = float(np.clip(alpha[0], -limit[0], limit[0]))
        alpha_w = np.clip(alpha[1:], -self.max_rate, self.max_rate)
        alpha_w_dot = self._filtered_rate(memory, "alpha_w", alpha_w, view.dt)
        z2 = state[8:10] - alpha_w  # Step 4
        wdot_d = alpha_w_dot - b[:, 1:].T @ phi - self.k_z * z2
        free = self._nu_dot(group, state, np.zeros(3))[3:]
        gain = np.array([self._nu_dot(group, state, np.array([0.0, 1.0, 0.0]))[3] - free[0],
                         self._nu_dot(group, state, np.array([0.0, 0.0, 1.0]))[4] - free[1]])
        tau_w = (wdot_d - free) / gain
        return np.array([tau_u, tau_w[0], tau_w[1]])
