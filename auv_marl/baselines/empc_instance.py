"""One EMPC follower's OCP instance: reference, neighbours, their parameters, warm start.

What a follower knows and plans with at one step, as pure numpy helpers of
``empc.EMPCPolicy``: [EMPC] eq. 3 (reference), eq. 24/39 (collision margins), eq. 30–31
(φ_ij) and the shifted warm start of Algorithm 1.  The parameter layout is
``empc_ocp.OCPLayout``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from auv_marl.baselines.empc_assumed import align_plan

OFF_RADIUS = 1e3
"""A switched-off constraint's parameter [m]: compatibility radius, or the distance of an
unused neighbour slot; far from binding, so the row is inactive but not degenerate."""


def reference(view: Any, n: int, limits: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """p_d over the horizon (N+1, 3), ψ_d, u_d (N, 4) from a LocalView.

    p_d(t + m T_p) = p_d(t) + m T_p ṗ_d (the leader estimate + δ_i, extrapolated at its
    velocity); ψ_d = the leader's heading; u_d = ṗ_d in the ψ_d body frame, r_d = 0, clipped.
    So p_d[0] is ``view.desired_position`` and ψ_d ``view.leader_heading``.
    """
    v = view.desired_velocity
    p_des = view.desired_position + v * (np.arange(n + 1)[:, None] * view.dt)
    psi_d = view.leader_heading
    c, s = math.cos(psi_d), math.sin(psi_d)
    vx, vy, vz = float(v[0]), float(v[1]), float(v[2])
    body = np.array([c * vx + s * vy, -s * vx + c * vy, vz, 0.0])
    u_d = np.minimum(np.maximum(body, -limits), limits)
    return p_des, psi_d, np.repeat(u_d[None, :], n, axis=0)


def plan_changes(view: Any, plans: Any, seen: dict, threshold: float) -> tuple[bool, dict]:
    """Did a newly received neighbour plan move by more than ``threshold``?

    Args:
        view: The follower's LocalView.
        plans: Its held plan messages (``PolicyChannel.held``): N+1 positions per sender.
        seen: sender → (step sent, plan) of the plans already seen.
        threshold: [m] A newly received plan counts as changed if it is the sender's first
            or moved by more than this from the one held before (both aligned to now).

    Returns:
        (changed, the updated ``seen``; the same object if no new plan arrived).
    """
    n1 = plans.payload.shape[1] // 3
    changed, updated = False, None
    for k, (j, age, valid) in enumerate(zip(plans.senders.tolist(), plans.age_steps.tolist(),
                                            plans.valid.tolist())):
        sent = view.step - age
        previous = seen.get(j)
        if not valid or j == 0 or (previous is not None and previous[0] == sent):
            continue
        plan = plans.payload[k].reshape(n1, 3)
        if previous is None:
            changed = True
        else:
            moved = align_plan(plan, age, view.dt) - align_plan(
                previous[1], view.step - previous[0], view.dt)
            changed |= float(np.max(np.sqrt(np.sum(moved * moved, axis=1)))) > threshold
        updated = dict(seen) if updated is None else updated
        updated[j] = (sent, plan)
    return changed, seen if updated is None else updated


def neighbor_trajectories(view: Any, plans: Any, state_channel: str,
                          leader_is_vehicle: bool) -> list:
    """The neighbours' assumed trajectories as this follower holds them.

    Args:
        view: The follower's LocalView.
        plans: Its held plan messages (``PolicyChannel.held``): N+1 positions per sender.
        state_channel: Name of the env channel whose state messages stand in for a
            neighbour's plan until its first plan arrives.
        leader_is_vehicle: Whether the leader is a vehicle (then its constant-velocity
            prediction from the leader estimate is an assumed trajectory; it sends no plan).

    Returns:
        [(node, (N+1, 3))]: received plans aligned by their age and extended at constant
        velocity (``align_plan``); a neighbour with only a state message is extrapolated at
        its velocity.
    """
    n1 = plans.payload.shape[1] // 3
    m = np.arange(n1)[:, None] * view.dt
    out = []
    if view.leader_known and leader_is_vehicle:
        out.append((0, view.leader_position + view.leader_velocity * m))
    states = None
    for k, j in enumerate(plans.senders.tolist()):
        if j == 0:
            continue
        if plans.valid[k]:
            plan = plans.payload[k].reshape(n1, 3)
            out.append((j, align_plan(plan, int(plans.age_steps[k]), view.dt)))
            continue
        if states is None:
            states = view.messages[state_channel]
            by_sender = {int(i): r for r, i in enumerate(states.senders)}
        if j in by_sender and states.valid[by_sender[j]]:
            msg = states.payload[by_sender[j]]
            age = states.age_steps[by_sender[j]] * view.dt
            out.append((j, msg[:3] + msg[5:8] * (m + age)))
    return out


@dataclass(frozen=True)
class NeighborBlocks:
    """The neighbour part of the OCP parameters (``OCPLayout`` blocks) and what eq. 30–34 need.

    Attributes:
        p_nb: (3, (N+1) · slots) assumed trajectories, slot after slot (unused: OFF_RADIUS away).
        d_nb: (3, slots) desired relative positions d_ij = δ_i − δ_j (0 for the leader).
        nb_form: (slots,) 1 where the formation term applies (followers), else 0.
        nb_margin: (slots,) collision margins R_o + φ_ij [m].
        trajectories: per used slot, (trajectory (N+1, 3), d_ij (3,), φ_ij) for eq. 30–34.

    """

    p_nb: np.ndarray
    d_nb: np.ndarray
    nb_form: np.ndarray
    nb_margin: np.ndarray
    trajectories: list


def neighbor_blocks(neighbors: list, own: np.ndarray, position: np.ndarray,
                    offset: np.ndarray, follower_offsets: np.ndarray, slots: int, safe: float,
                    margin_cap: float) -> NeighborBlocks:
    """Collision and formation parameters against the neighbours' assumed trajectories.

    Args:
        neighbors: [(node, (N+1, 3) assumed trajectory)], node 0 = leader; the first
            ``slots`` are used.
        own: (N+1, 3) own assumed trajectory p̂_i.
        position: (3,) own position.
        offset: (3,) own formation offset δ_i.
        follower_offsets: (n_followers, 3) every follower's offset (row j − 1 = node j).
        slots: neighbour slots of the OCP.
        safe: R_o [m].
        margin_cap: cap on φ_ij in the margin R_o + φ_ij [m] (reconstruction).

    φ_ij = (min_s ‖p̂_j − p̂_i‖ − R_o)/2 (eq. 30–31), clipped to [0, cap]; the leader, which
    broadcasts no plan (its prediction is a constant-velocity guess), always gets the full
    cap.  The margin never exceeds the current gap − 0.25 m (nor falls below R_o), so that a
    neighbour already inside R_o + φ_ij does not make the first stage infeasible.
    """
    n1 = own.shape[0]
    p_nb = np.empty((3, n1 * slots))
    p_nb[:] = (position + OFF_RADIUS)[:, None]
    d_nb, nb_form = np.zeros((3, slots)), np.zeros(slots)
    margin = np.full(slots, float(safe))
    trajectories = []
    for slot, (j, traj) in enumerate(neighbors[:slots]):
        p_nb[:, slot * n1:(slot + 1) * n1] = traj.T
        gap = traj - own
        phi = 0.5 * (float(np.min(np.sqrt(np.sum(gap * gap, axis=1)))) - safe)
        step = traj[1] - position
        now = math.sqrt(float(step.dot(step)))
        extra = margin_cap if j == 0 else min(max(phi, 0.0), margin_cap)
        margin[slot] = min(safe + extra, max(safe, now - 0.25))
        if j > 0:
            d_nb[:, slot] = offset - follower_offsets[j - 1]
            nb_form[slot] = 1.0
        trajectories.append((traj, d_nb[:, slot], phi))
    return NeighborBlocks(p_nb, d_nb, nb_form, margin, trajectories)


def warm_start(own: np.ndarray, plan_u: np.ndarray | None, shift: int, eta: np.ndarray,
               u_des: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The shifted previous solution as the OCP's initial guess: (X (N+1, 4), U (N, 4)).

    X is the assumed trajectory ``own`` (the previous plan shifted, extended by −K_i) from the
    measured state ``eta``; U the previous inputs shifted by ``shift``, the last one held
    to fill the horizon (``u_des`` if the last event was the terminal controller's, which
    stores no input sequence).  The held tail is slightly inconsistent with X's
    terminal-controller tail; measured, it needs fewer NLP iterations than the consistent
    terminal-controller inputs (docs/baselines/empc.md, "Solver").
    """
    n = u_des.shape[0]
    guess_x = own.copy()
    guess_x[0] = eta
    if plan_u is None:
        return guess_x, u_des.copy()
    guess_u = plan_u[min(shift, n - 1):]
    return guess_x, np.vstack([guess_u, np.tile(guess_u[-1], (n - len(guess_u), 1))])
