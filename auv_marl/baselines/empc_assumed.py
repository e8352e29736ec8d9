"""Assumed trajectories, the terminal controller and the compatibility radius of EMPC.

[EMPC] eq. (9), (30)–(34).  The terminal controller is written once against an array
namespace (numpy for the applied control, ``casadi_ns.CASADI_NS`` inside
:class:`TerminalRollout`, whose closed-loop RK4 rollout on the plant's own model function is
one CasADi function: a Python loop of N numpy RK4 steps cost ~1–3 ms per rollout, measured in
docs/baselines/empc.md).
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from auv_marl.baselines.casadi_ns import (
    CASADI_NS,
    BufferedFunction,
    casadi_model_rhs,
    rk4_step,
)


def terminal_control(eta: Any, p_d: Any, v_d: Any, psi_d: Any, k_t: float, k_psi: float,
                     limits: np.ndarray, xp: Any = np) -> Any:
    """Terminal controller −K_i (eq. 9): body-frame [u, v, w, r], clipped to the bounds.

    v = v_d + k_t (p_d − p) in the world frame, rotated by −ψ; r = k_ψ wrap(ψ_d − ψ),
    wrap(a) = atan2(sin a, cos a).  ``eta`` (4,), ``p_d``, ``v_d`` (3,); with ``xp =
    CASADI_NS`` the same law on CasADi columns (4 × 1 result).
    """
    world = [v_d[i] + k_t * (p_d[i] - eta[i]) for i in range(3)]
    c, s = xp.cos(eta[3]), xp.sin(eta[3])
    turn = psi_d - eta[3]
    u = xp.stack([c * world[0] + s * world[1], -s * world[0] + c * world[1], world[2],
                  k_psi * xp.arctan2(xp.sin(turn), xp.cos(turn))], axis=0)
    return xp.minimum(xp.maximum(u, -limits), limits)


class TerminalRollout:
    """Nominal closed-loop trajectories under −K_i (eq. 9), built once as a CasADi function.

    RK4 with one step per T_p on the plant's model function (``casadi_ns``; no disturbance,
    no current), the terminal controller tracking a reference given per step.

    Args:
        model: The nominal vehicle model (``kinematic_auv``).
        params: Its nominal parameters.
        n: N, steps of a rollout.
        dt: T_p [s].
        k_t, k_psi: Terminal-controller gains [1/s].
        limits: (4,) input bounds.

    """

    def __init__(self, model: Any, params: Any, n: int, dt: float, k_t: float, k_psi: float,
                 limits: np.ndarray) -> None:
        self.n = int(n)
        rhs = casadi_model_rhs(model, params)
        zero_w = ca.DM.zeros(model.disturbance_dim, 1)
        start, refs = ca.SX.sym("start", 4), ca.SX.sym("refs", 3, self.n)
        v_d, psi_d = ca.SX.sym("v_d", 3), ca.SX.sym("psi_d")
        xs, us = [start], []
        for m in range(self.n):
            u = terminal_control(xs[-1], refs[:, m], v_d, psi_d, k_t, k_psi,
                                 np.asarray(limits, dtype=float), CASADI_NS)
            us.append(u)
            xs.append(rk4_step(rhs, xs[-1], u, zero_w, dt))
        self._rollout = BufferedFunction(ca.Function(
            "terminal_rollout", [start, refs, v_d, psi_d], [ca.horzcat(*xs), ca.horzcat(*us)]))

    def __call__(self, start: np.ndarray, refs: np.ndarray, v_d: np.ndarray, psi_d: float
                 ) -> tuple[np.ndarray, np.ndarray]:
        """States (N+1, 4) from ``start`` and inputs (N, 4); ``refs`` (N, 3): p_d per step."""
        inputs = self._rollout.inputs
        # refs (N, 3) in C order is the column-major flattening of CasADi's 3 × N.
        inputs[0][:], inputs[1][:], inputs[2][:], inputs[3][0] = start, refs.ravel(), v_d, psi_d
        xs, us = self._rollout.evaluate()
        return xs.reshape(self.n + 1, 4), us.reshape(self.n, 4)

    def assumed(self, plan: np.ndarray | None, shift: int, p_des: np.ndarray, v_d: np.ndarray,
                psi_d: float, start: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
        """Assumed state trajectory (N+1, 4) from now (eq. 9), and the extension's inputs.

        The previous plan shifted by ``shift`` steps (u*(s|t_k) for s ≤ t_k + T), then the
        terminal controller tracking ``p_des`` (N+1, 3) from the plan's last state: step m
        (m = len(head) − 1 … N − 1) tracks ``p_des[m]``.  With ``plan=None`` the whole
        trajectory is the terminal controller's from ``start``.  The second result holds the
        terminal controller's inputs, one per extended step (``plan=None``: the N inputs that
        produce the trajectory, a dynamically consistent cold-start guess for the OCP).
        """
        n = self.n
        if plan is None:
            head = np.asarray(start, dtype=float)[None, :]
        else:
            head = plan[min(shift, plan.shape[0] - 1):][: n + 1]
        m0 = head.shape[0] - 1
        refs = p_des[np.minimum(np.arange(m0, m0 + n), n)]
        xs, us = self(head[-1], refs, v_d, psi_d)
        return np.concatenate([head, xs[1:n + 1 - m0]]), us[:n - m0].copy()


def align_plan(plan: np.ndarray, age: int, dt: float) -> np.ndarray:
    """Neighbour plan (N+1, 3) sent ``age`` steps ago, as positions from now on (N+1, 3).

    Past its end the last point moves on with the plan's last velocity (constant-velocity
    extension of the assumed trajectory).
    """
    n = plan.shape[0] - 1
    velocity = (plan[-1] - plan[-2]) / dt
    idx = np.arange(n + 1) + age
    inside = np.minimum(idx, n)
    beyond = np.maximum(idx - n, 0)[:, None]
    return plan[inside] + velocity * beyond * dt


def bound_compatibility(eta: np.ndarray, p_d: np.ndarray, psi_d: float, own: np.ndarray,
                        neighbors: list, weights: Any, theta: float, horizon: float, dt: float,
                        safe: float, floor: float) -> float:
    """Compatibility radius min(φ_i, ψ_i) of eq. (34), floored (reconstruction).

    φ_i = min_j φ_ij (eq. 30–31) with φ_ij = (min_s ‖p̂_j − p̂_i‖ − R_o)/2, and
    ψ_i = ϑ (‖η_e‖²_P + Σ_j ‖p_ij‖²_Q) / ((T − T_p) Σ_j λ_max(Q)(2 e_ij + 3 φ_ij)) (eq. 32–33),
    e_ij = max_s ‖p̂_j − p̂_i + d_ji‖.  P, Q are w_p I, w_q I.  Result: max(floor, min(φ_i, ψ_i)):
    the floor keeps the OCP feasible when φ_i or ψ_i collapses (vehicles at their slots make
    ψ_i → 0, which would freeze every re-plan), documented in docs/baselines/empc.md.
    """
    if not neighbors:
        return floor
    phi_i = min(phi for _, _, phi in neighbors)
    pos_err = eta[:3] - p_d
    err = float(np.add.reduce(pos_err * pos_err)) * weights.position
    form, denom = 0.0, 0.0
    for traj, d_ij, phi in neighbors:
        rel = own[0] - traj[0] - d_ij
        form += weights.formation * float(rel @ rel)
        gap = traj - own - d_ij
        e_ij = float(np.max(np.sqrt(np.add.reduce(gap * gap, axis=1))))
        denom += weights.formation * (2 * e_ij + 3 * max(phi, 0.0))
    psi_i = math.inf if denom <= 0 else theta * (err + form) / ((horizon - dt) * denom)
    return max(floor, min(phi_i, psi_i))


def compatibility_conflicts(own: np.ndarray, neighbors: list, margins: np.ndarray,
                            radius: float) -> bool:
    """Whether the compatibility and collision constraints exclude each other at some stage.

    ``own`` (N+1, 3): the own assumed trajectory; ``neighbors``: their assumed trajectories
    (N+1, 3) with collision margins ``margins`` (R_o + φ_ij) and compatibility radius
    ``radius`` (eq. 35).  At stage k ≥ 1 every p with ‖p − p̂_i,k‖ ≤ radius has
    ‖p − p̂_j,k‖ ≤ ‖p̂_i,k − p̂_j,k‖ + radius; if that is < margin_j, no p satisfies both
    eq. (35) and eq. (39), so the OCP with the compatibility constraint is infeasible.
    """
    for traj, margin in zip(neighbors, margins):
        gap = own[1:] - traj[1:]
        if float(np.min(np.sqrt(np.add.reduce(gap * gap, axis=1)))) + radius < margin:
            return True
    return False
