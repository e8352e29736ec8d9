"""A simple formation-keeping law for every vehicle model (the built-in base controller).

This is the default base controller of ``action_mode="trigger"`` and a sanity baseline: it
tracks ``p_d = p̂_L + δ_i`` and ``v_d`` from the agent's :class:`~auv_marl.envs.views.LocalView`
(onboard leader estimate only) with a per-model law, using only the *nominal* vehicle model:

- ``kinematic_auv``: velocity command v = v_d + k_p (p_d − p) in the world frame, rotated into
  the body frame; yaw rate r = k_ψ wrap(ψ̂_L − ψ).
- fully actuated models (``double_integrator_auv``, ``usv3``, ``auv5_full``): PD acceleration
  a = k_p e + k_d ė in the world frame (yaw towards ψ̂_L, pitch to 0), mapped to the body
  frame and to τ by computed torque on the nominal model, τ = B⁻¹(ν̇_d − ν̇_free), where
  ν̇ = ν̇_free + B τ is exact because every model is affine in τ (B is found numerically).
- ``auv5`` (underactuated, τ = [τ_u, τ_q, τ_r]): line-of-sight guidance to the carrot point
  p_d + v_d T_la: desired heading and pitch point at it, desired surge u_d = ‖carrot − p‖ / T_la
  (clipped to ``max_surge``); first-order speed and PD attitude loops, computed torque on the
  actuated rows.

It transmits every ``transmit_period`` steps (default: every step).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_marl.baselines.policy import action_size, control_action, register_policy
from auv_marl.envs import core

UNDERACTUATED_ROWS = (0, 3, 4)  # ν rows (u, q, r) driven by τ = [τ_u, τ_q, τ_r] (auv5)


def _wrap(angle: float) -> float:
    return float(np.arctan2(np.sin(angle), np.cos(angle)))


@register_policy("formation_pd")
class FormationPD:
    """Per-model formation-keeping law on the nominal model (see module docstring)."""

    name = "formation_pd"

    def __init__(
        self,
        k_p: float | None = None,
        k_d: float | None = None,
        lookahead_s: float = 2.0,
        max_surge: float = 2.0,
        max_pitch: float = 0.6,
        transmit_period: int = 1,
    ) -> None:
        if transmit_period < 1:
            raise ValueError(f"transmit_period: expected >= 1, got {transmit_period}")
        self.k_p, self.k_d = k_p, k_d
        self.lookahead_s, self.max_surge, self.max_pitch = lookahead_s, max_surge, max_pitch
        self.transmit_period = transmit_period
        self._transmissions = 0

    def reset(self, env: Any, seed: int | None) -> None:
        """Bind to the env's nominal models."""
        self._size = action_size(env)
        self._groups = {}
        for group in env.spec_core.groups:
            for name in group.agent_names:
                self._groups[name] = group
        self._transmissions = 0

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Formation-keeping actions for every agent in ``views``."""
        actions = {}
        for agent, view in views.items():
            group = self._groups[agent]
            tau = self._control(view, group)
            send = view.step % self.transmit_period == 0
            self._transmissions += int(send)
            actions[agent] = control_action(self._size, tau / group.input_limit, send)
        return actions

    def stats(self) -> dict[str, Any]:
        """Transmissions requested so far."""
        return {"transmissions": self._transmissions}

    # ------------------------------------------------------------------ laws
    def _control(self, view: Any, group: Any) -> np.ndarray:
        kind = group.model.kind
        if kind == "kinematic":
            return self._kinematic(view)
        if kind == "underactuated_auv":
            return self._underactuated(view, group)
        return self._fully_actuated(view, group)

    def _kinematic(self, view: Any) -> np.ndarray:
        k_p = 0.8 if self.k_p is None else self.k_p
        error = view.desired_position - view.position
        world = view.desired_velocity + k_p * error
        c, s = np.cos(view.heading), np.sin(view.heading)
        body = np.array([c * world[0] + s * world[1], -s * world[0] + c * world[1], world[2]])
        yaw_rate = 1.5 * _wrap(view.leader_heading - view.heading)
        return np.concatenate([body, [yaw_rate]])

    def _affine(self, group: Any, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ν̇_free (nu,) and B (nu, input_dim) of the nominal model at ``state``."""
        model = group.model
        x = state[None, :]
        dist = np.zeros((1, model.disturbance_dim))
        still = np.zeros((1, 3))
        zero = np.zeros((1, model.input_dim))
        free = model.derivative(x, zero, dist, still, group.params_nominal, np)[0, model.eta_dim :]
        columns = []
        for k in range(model.input_dim):
            unit = np.zeros((1, model.input_dim))
            unit[0, k] = 1.0
            nu_dot = model.derivative(x, unit, dist, still, group.params_nominal, np)[0]
            columns.append(nu_dot[model.eta_dim :] - free)
        return free, np.stack(columns, axis=-1)

    def _fully_actuated(self, view: Any, group: Any) -> np.ndarray:
        pose_input = group.model.kind == "pose_double_integrator"  # inputs: pose accelerations
        k_p = (0.2 if pose_input else 0.5) if self.k_p is None else self.k_p
        k_d = (0.8 if pose_input else 1.2) if self.k_d is None else self.k_d
        state = view.state
        payload_rates = self._world_rates(view, group)
        error = view.desired_position - view.position
        accel = k_p * error + k_d * (view.desired_velocity - payload_rates[:3])
        yaw_acc = k_p * 2 * _wrap(view.leader_heading - view.heading) - k_d * 2 * payload_rates[4]
        if pose_input:
            pitch_acc = -k_p * state[3] - k_d * state[8]
            return np.array([accel[0], accel[1], accel[2], pitch_acc, yaw_acc])
        c, s = np.cos(view.heading), np.sin(view.heading)
        body = np.array([c * accel[0] + s * accel[1], -s * accel[0] + c * accel[1], accel[2]])
        if not group.model.has_depth:  # surface vessel: ν = [u, v, r]
            nu_dot_d = np.array([body[0], body[1], yaw_acc])
        else:
            theta, q = state[3], state[8]
            nu_dot_d = np.array(
                [body[0], body[1], body[2], -k_p * 2 * theta - k_d * 2 * q, yaw_acc]
            )
        free, b_matrix = self._affine(group, state)
        tau, *_ = np.linalg.lstsq(b_matrix, nu_dot_d - free, rcond=None)
        return tau

    def _world_rates(self, view: Any, group: Any) -> np.ndarray:
        """[ẋ, ẏ, ż, θ̇, ψ̇] of the agent from its own state (nominal kinematics)."""
        model = group.model
        x = view.state[None, :]
        rates = model.derivative(
            x,
            view.applied[None, :],
            np.zeros((1, model.disturbance_dim)),
            np.zeros((1, 3)),
            group.params_nominal,
            np,
        )[0, : model.eta_dim]
        return np.array([0.0 if j is None else rates[j] for j in model.pose_index])

    def _underactuated(self, view: Any, group: Any) -> np.ndarray:
        state = view.state
        carrot = view.desired_position + view.desired_velocity * self.lookahead_s
        delta = carrot - view.position
        horizontal = float(np.hypot(delta[0], delta[1]))
        psi_d = float(np.arctan2(delta[1], delta[0])) if horizontal > 1e-6 else view.leader_heading
        theta_d = float(
            np.clip(np.arctan2(-delta[2], max(horizontal, 1e-6)), -self.max_pitch, self.max_pitch)
        )
        u_d = float(np.clip(np.linalg.norm(delta) / self.lookahead_s, 0.0, self.max_surge))
        u, theta, q, r = state[5], state[3], state[8], state[9]
        nu_dot_d = np.array(
            [
                1.0 * (u_d - u),
                2.0 * (theta_d - theta) - 3.0 * q,
                2.0 * _wrap(psi_d - view.heading) - 3.0 * r,
            ]
        )
        free, b_matrix = self._affine(group, state)
        rows = list(UNDERACTUATED_ROWS)
        tau, *_ = np.linalg.lstsq(b_matrix[rows], nu_dot_d - free[rows], rcond=None)
        return tau


def kinematic_formation_controls(spec: Any, state: Any, xp: Any, k_p: float = 0.8,
                                 k_psi: float = 1.5) -> tuple:
    """The ``kinematic_auv`` law of :class:`FormationPD` as a pure function of the core state.

    Computes, for every follower at once and from onboard information only (the core's
    leader estimate from held messages), the same command as ``FormationPD`` does from a
    LocalView: v = v_d + k_p (p_d − p) rotated into the body frame, r = k_ψ wrap(ψ̂_L − ψ),
    with v_d = v̂_L + (δ(t + dt) − δ(t)) / dt. Works with numpy and ``jax.numpy``, so the batched
    JAX env can run it inside its jitted step (trigger mode).

    Args:
        spec: The CoreSpec; every group must be of kind ``kinematic``.
        state: The core state.
        xp: Array namespace.
        k_p: Position gain [1/s].
        k_psi: Heading gain [1/s].

    Returns:
        One (n_g, 4) array of physical commands [u, v, w, r] per group.

    Raises:
        ValueError: If a group is not a kinematic AUV.
    """
    for group in spec.groups:
        if group.model.kind != "kinematic":
            raise ValueError(
                "kinematic_formation_controls drives kinematic_auv groups only; "
                f"{', '.join(group.agent_names)} are {group.model.name!r}"
            )
    t = state.step * spec.dt
    estimate = core.leader_estimate(spec, state, xp)
    offsets = core.formation_offsets(spec, t, estimate.heading, xp)
    offsets_next = core.formation_offsets(spec, t + spec.dt, estimate.heading, xp)
    desired_velocity = estimate.velocity + (offsets_next - offsets) / spec.dt
    pos = core.positions(spec, state, xp)
    psi = core.headings(spec, state, xp)
    world = desired_velocity + k_p * (estimate.position + offsets - pos)
    c, s = xp.cos(psi), xp.sin(psi)
    heading_error = xp.arctan2(xp.sin(estimate.heading - psi), xp.cos(estimate.heading - psi))
    commands = xp.stack(
        [c * world[:, 0] + s * world[:, 1], -s * world[:, 0] + c * world[:, 1], world[:, 2],
         k_psi * heading_error],
        axis=-1,
    )
    return tuple(commands[g.start:g.start + g.count] for g in spec.groups)
