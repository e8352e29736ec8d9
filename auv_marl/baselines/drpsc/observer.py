"""Distributed predefined-time state observer of the virtual leader (PTSO, eq. 19).

Every follower i keeps χ̂_L1,i = [x̂, ŷ, ẑ, ψ̂] and χ̂_L2,i = [x̂̇, ŷ̇, ẑ̇, ψ̂̇] and integrates
(explicit Euler, one env step)

    χ̂̇_L1,i = χ̂_L2,i − Γ_o1(V_i,1) ψ_i,1 − g₁ sgn(ψ_i,1)
    χ̂̇_L2,i =        − Γ_o2(V_i,2) ψ_i,2 − g₂ sgn(ψ_i,2)
    ψ_i,j = Σ_k a_ik (χ̂_Lj,i − χ̂_Lj,k) + b_i (χ̂_Lj,i − χ_L,j),   V_i,j = ½‖ψ_i,j‖²

with Γ_oj = exp(V^ι_oj) V^(−ι_oj) / (ι_oj T_ob) (``ptime.pt_gain``, c = 1).

Information: χ̂_k of neighbour k is the last estimate it broadcast on this observer's own
:class:`~auv_marl.baselines.messaging.PolicyChannel` (so the scenario's delays and losses
apply), advanced by its age (position part + velocity part · age); χ_L is the leader's
held message on the env's ``state`` channel (node 0, pinned followers only), advanced by its
age. A neighbour (or the leader) never heard from is left out of the sum.

Reconstructions (the PDF lost operators):
- the χ̂_L2,i feed-forward in the first line: as printed, the estimate's rate is only the
  correction terms, which by the paper's own Theorem 1 needs g₁ ≥ ‖χ_L,2‖ (0.19 m/s here)
  but g₁ = 0.1 is given; the standard second-order distributed observer (the paper's
  ref. [45]) has the feed-forward, so we add it;
- V of eq. (21) sums over *all* agents (a global quantity); a follower can only compute its
  own ψ_i, so V_i = ½‖ψ_i‖² is used locally;
- the heading component of ψ is wrapped to (−π, π];
- sgn(ψ) is smoothed to tanh(ψ / 0.01): in discrete time (dt = 0.01 s) the sign term
  chatters by g·dt per step, which the high-gain controllers turn into actuator-command
  chatter that fires every event trigger at every sample (measured: 74–100 % of samples).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_marl.baselines.drpsc.ptime import pt_gain
from auv_marl.baselines.messaging import PolicyChannel

PAYLOAD_DIM = 8  # [x̂, ŷ, ẑ, ψ̂, x̂̇, ŷ̇, ẑ̇, ψ̂̇]
LEADER_POS = (0, 1, 2, 4)  # x, y, z, ψ in the 10-vector state message
LEADER_VEL = (5, 6, 7, 9)  # ẋ, ẏ, ż, ψ̇


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


class LeaderObserver:
    """PTSO (eq. 19) for all followers of one env, vectorized over followers.

    Args:
        env: The FormationEnv (graph and network of its first channel).
        iota_o1: ι_o1 ∈ (0, 0.5) (paper: 0.1).
        iota_o2: ι_o2 ∈ (0, 0.5) (paper: 0.02).
        t_ob: T_ob [s], predefined observer time (paper: 5).
        g1: g₁ > 0, sign gain of the position estimate (paper: 0.1).
        g2: g₂ > 0, sign gain of the velocity estimate (paper: 0.05).
        initial: (N, 8) initial estimates, or None for the paper's values (``PAPER_INITIAL``
            when N = 5, else the first received leader message is copied at step 0).
        sign_width: Boundary layer of the smoothed sgn, tanh(ψ / width).

    """

    def __init__(self, env: Any, iota_o1: float = 0.1, iota_o2: float = 0.02,
                 t_ob: float = 5.0, g1: float = 0.1, g2: float = 0.05,
                 initial: np.ndarray | None = None, sign_width: float = 0.01) -> None:
        for name, value in (("iota_o1", iota_o1), ("iota_o2", iota_o2)):
            if not 0.0 < value < 0.5:
                raise ValueError(f"PTSO {name}: expected 0 < value < 0.5, got {value}")
        self.iota_o1, self.iota_o2, self.t_ob, self.g1, self.g2 = iota_o1, iota_o2, t_ob, g1, g2
        self.sign_width = sign_width
        spec = env.spec_core
        self.dt = spec.dt
        self.n = spec.n_followers
        self.channel = PolicyChannel(env, PAYLOAD_DIM, name="ptso_estimates")
        graph = self.channel.spec.graph
        self.adjacency = np.asarray(graph.adjacency, float)  # (N, N) a_ik, row = receiver
        self.pinning = np.asarray(graph.pinning, float)  # (N,) b_i
        self._initial = None if initial is None else np.asarray(initial, float).reshape(self.n, 8)
        self.estimate = np.zeros((self.n, PAYLOAD_DIM))
        self.rate = np.zeros((self.n, PAYLOAD_DIM))  # last χ̂̇ (position rate, velocity rate)

    def reset(self, seed: int | None, first_leader: np.ndarray) -> None:
        """Empty the channel and set χ̂(0) (given initial, else the leader's first message)."""
        self.channel.reset(seed)
        if self._initial is not None:
            self.estimate = self._initial.copy()
        else:
            self.estimate = np.tile(first_leader, (self.n, 1))
        self.rate = np.zeros_like(self.estimate)

    def step(self, step_index: int, positions: np.ndarray, leader: np.ndarray,
             leader_valid: np.ndarray) -> np.ndarray:
        """Broadcast, receive and integrate one step; returns the (N, 8) estimates.

        Args:
            step_index: Env step k.
            positions: (N, 3) follower positions (for range/acoustic delay of the channel).
            leader: (N, 8) each follower's held leader message, age-advanced (pos, vel).
            leader_valid: (N,) bool, a leader message is held (pinned followers only).

        """
        transmit = np.ones(self.n + 1, bool)
        transmit[0] = False  # the virtual leader runs no observer; it reaches us via "state"
        payloads = np.zeros((self.n + 1, PAYLOAD_DIM))
        payloads[1:] = self.estimate
        node_pos = np.zeros((self.n + 1, 3))
        node_pos[1:] = positions
        node_pos[0] = leader[np.argmax(leader_valid), :3] if leader_valid.any() else 0.0
        self.channel.step(step_index, transmit, payloads, node_pos)
        state = self.channel.state
        sent = np.asarray(state.held_send_step)[1:, 1:]  # (N, N) receiver × sender
        held = np.asarray(state.held_payload)[1:, 1:]  # (N, N, 8)
        got = (sent >= 0) & (self.adjacency > 0)
        age = np.where(got, step_index - sent, 0) * self.dt
        neigh = held.copy()
        neigh[..., :4] += held[..., 4:] * age[..., None]
        w = np.where(got, self.adjacency, 0.0)
        diff = self.estimate[:, None, :] - neigh  # (N, N, 8)
        diff[..., 3] = _wrap(diff[..., 3])
        psi = np.einsum("ik,ikd->id", w, diff)
        b = np.where(leader_valid, self.pinning, 0.0)
        lead_diff = self.estimate - leader
        lead_diff[:, 3] = _wrap(lead_diff[:, 3])
        psi += b[:, None] * lead_diff
        psi1, psi2 = psi[:, :4], psi[:, 4:]
        v1 = 0.5 * np.sum(psi1 * psi1, axis=1, keepdims=True)
        v2 = 0.5 * np.sum(psi2 * psi2, axis=1, keepdims=True)
        active = (w.sum(axis=1) + b)[:, None] > 0
        corr1 = pt_gain(v1, self.iota_o1, self.t_ob, 1.0) * psi1 + self.g1 * np.tanh(
            psi1 / self.sign_width)
        corr2 = pt_gain(v2, self.iota_o2, self.t_ob, 1.0) * psi2 + self.g2 * np.tanh(
            psi2 / self.sign_width)
        self.rate[:, :4] = self.estimate[:, 4:] - np.where(active, corr1, 0.0)
        self.rate[:, 4:] = -np.where(active, corr2, 0.0)
        self.estimate = self.estimate + self.dt * self.rate
        return self.estimate
