"""Distributed predefined-time state observer of the virtual leader (PTSO, eq. 19).

Every follower i keeps χ̂_L1,i = [x̂, ŷ, ẑ, ψ̂] and χ̂_L2,i = [x̂̇, ŷ̇, ẑ̇, ψ̂̇] and integrates
(explicit Euler, one env step)

    χ̂̇_L1,i = χ̂_L2,i − Γ_o1(V_i,1) ψ_i,1 − g₁ sgn(ψ_i,1)
    χ̂̇_L2,i =        − Γ_o2(V_i,2) ψ_i,2 − g₂ sgn(ψ_i,2)
    ψ_i,j = Σ_k a_ik (χ̂_Lj,i − χ̂_Lj,k) + b_i (χ̂_Lj,i − χ_L,j),   V_i,j = ½‖ψ_i,j‖²

with Γ_oj = exp(V^ι_oj) V^(−ι_oj) / (ι_oj T_ob) (``ptime.pt_gain``, c = 1).

Information: χ̂_k of neighbour k is the last estimate it broadcast on this observer's own
channel (a copy of the scenario's channel spec, stepped with the pure ``comm.channel_step``,
so the scenario's delays and losses apply; ``comm.ideal_channel_step``, which gives the
same states, when the channel has no delay, loss or range limit), advanced by its age
(position part + velocity part · age); χ_L is the leader's held message on the env's
``state`` channel (node 0, pinned followers only), advanced by its age. A neighbour (or the
leader) never heard from is left out of the sum.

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

:meth:`LeaderObserver.step` is pure (state in, state out) and takes the array namespace
``xp``, so the same code runs in the numpy policy and in the jitted closed loop
(``rollout.scan_from`` with ``baselines.pure.DRPSCController``). :func:`held_leader` reads
the leader message of the env's ``state`` channel from the env state (what the policy reads
from its LocalViews).
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import numpy as np

from auv_marl.baselines.drpsc.ptime import pt_gain
from auv_marl.comm import ChannelSpec, channel_step, ideal_channel_step, init_channel_state

PAYLOAD_DIM = 8  # [x̂, ŷ, ẑ, ψ̂, x̂̇, ŷ̇, ẑ̇, ψ̂̇]
LEADER_POS = (0, 1, 2, 4)  # x, y, z, ψ in the 10-vector state message
LEADER_VEL = (5, 6, 7, 9)  # ẋ, ẏ, ż, ψ̇
CHANNEL_NAME = "ptso_estimates"
SEED_OFFSET = 7919  # the estimate channel's RNG seed is the policy seed + this


def _wrap(a: Any) -> Any:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def _wrap_heading(d: Any, xp: Any) -> Any:
    """Wrap component 3 (ψ) of the last axis of an (…, 8) difference."""
    return xp.concatenate([d[..., :3], _wrap(d[..., 3:4]), d[..., 4:]], axis=-1)


def held_leader(spec: Any, state: Any, xp: Any) -> tuple[Any, Any]:
    """((N, 8) leader message held per follower, advanced by its age; (N,) valid).

    Read from the env's ``state`` channel in ``state`` (an ``envs.core.CoreState`` of
    ``spec``): the quantities the policy extracts from ``LocalView.messages["state"]``; only
    pinned followers listen to the leader.
    """
    index = [c.name for c in spec.channels].index("state")
    channel, chan_state = spec.channels[index], state.channels[index]
    sent = chan_state.held_send_step[1:, 0]
    row = chan_state.held_payload[1:, 0]
    valid = (sent >= 0) & xp.asarray(np.asarray(channel.graph.pinning) > 0)
    age = xp.where(valid, state.step - sent, 0) * spec.dt
    pos = xp.stack([row[:, j] for j in LEADER_POS], axis=1)
    vel = xp.stack([row[:, j] for j in LEADER_VEL], axis=1)
    leader = xp.concatenate([pos + age[:, None] * vel, vel], axis=1)
    return xp.where(valid[:, None], leader, 0.0), valid


class ObserverState(NamedTuple):
    """PTSO state (a pytree under JAX).

    Attributes:
        estimate: (N, 8) χ̂ = [x̂, ŷ, ẑ, ψ̂, x̂̇, ŷ̇, ẑ̇, ψ̂̇] per follower [m, rad, m/s, rad/s].
        rate: (N, 8) last χ̂̇ (its velocity part is the leader-acceleration estimate).
        channel: ``ChannelState`` of the estimate channel (node 0 = leader, silent).

    """

    estimate: Any
    rate: Any
    channel: Any


class LeaderObserver:
    """PTSO (eq. 19) for all followers of one env, vectorized over followers.

    Args:
        env_spec: The env's ``CoreSpec`` (its ``state`` channel gives graph, delay, loss).
        iota_o1: ι_o1 ∈ (0, 0.5) (paper: 0.1).
        iota_o2: ι_o2 ∈ (0, 0.5) (paper: 0.02).
        t_ob: T_ob [s], predefined observer time (paper: 5).
        g1: g₁ > 0, sign gain of the position estimate (paper: 0.1).
        g2: g₂ > 0, sign gain of the velocity estimate (paper: 0.05).
        initial: (N, 8) initial estimates, or None (the first received leader message is
            copied at step 0).
        sign_width: Boundary layer of the smoothed sgn, tanh(ψ / width).

    """

    def __init__(self, env_spec: Any, iota_o1: float = 0.1, iota_o2: float = 0.02,
                 t_ob: float = 5.0, g1: float = 0.1, g2: float = 0.05,
                 initial: np.ndarray | None = None, sign_width: float = 0.01) -> None:
        for name, value in (("iota_o1", iota_o1), ("iota_o2", iota_o2)):
            if not 0.0 < value < 0.5:
                raise ValueError(f"PTSO {name}: expected 0 < value < 0.5, got {value}")
        self.iota_o1, self.iota_o2, self.t_ob, self.g1, self.g2 = iota_o1, iota_o2, t_ob, g1, g2
        self.sign_width = sign_width
        self.dt = env_spec.dt
        self.n = env_spec.n_followers
        base = next(c for c in env_spec.channels if c.name == "state")
        self.channel_spec: ChannelSpec = dataclasses.replace(
            base, name=CHANNEL_NAME, payload_dim=PAYLOAD_DIM)
        graph = self.channel_spec.graph
        self.adjacency = np.asarray(graph.adjacency, float)  # (N, N) a_ik, row = receiver
        self.pinning = np.asarray(graph.pinning, float)  # (N,) b_i
        self.initial = None if initial is None else np.asarray(initial, float).reshape(self.n, 8)

    def init(self, first_leader: np.ndarray) -> ObserverState:
        """χ̂(0) (given initial, else the leader's first message) and an empty channel."""
        est = self.initial.copy() if self.initial is not None else np.tile(first_leader,
                                                                           (self.n, 1))
        chan = init_channel_state(self.channel_spec, self.n + 1, np, dt=self.dt)
        return ObserverState(est, np.zeros_like(est), chan)

    def step(self, state: ObserverState, step_index: Any, positions: Any, leader: Any,
             leader_valid: Any, noise: Any, xp: Any = np) -> ObserverState:
        """Broadcast, receive and integrate one step (pure).

        Args:
            state: Observer state after the previous step.
            step_index: Env step k.
            positions: (N, 3) follower positions (for range/acoustic delay of the channel).
            leader: (N, 8) each follower's held leader message, age-advanced (pos, vel).
            leader_valid: (N,) bool, a leader message is held (pinned followers only).
            noise: ``ChannelNoise`` of this step for the estimate channel.
            xp: Array namespace.

        """
        n, est = self.n, state.estimate
        transmit = xp.asarray(np.arange(n + 1) > 0)  # the virtual leader runs no observer
        payloads = xp.concatenate([xp.zeros((1, PAYLOAD_DIM)), est], axis=0)
        lead_pos = xp.where(xp.any(leader_valid), leader[xp.argmax(leader_valid), :3], 0.0)
        node_pos = xp.concatenate([lead_pos[None, :], positions], axis=0)
        if self.channel_spec.is_ideal:  # same result, fewer operations (see comm)
            chan = ideal_channel_step(self.channel_spec, state.channel, step_index, transmit,
                                      payloads, xp)
        else:
            chan = channel_step(self.channel_spec, state.channel, step_index, self.dt,
                                transmit, payloads, node_pos, noise, xp)
        sent = chan.held_send_step[1:, 1:]  # (N, N) receiver × sender
        held = chan.held_payload[1:, 1:]  # (N, N, 8)
        got = (sent >= 0) & xp.asarray(self.adjacency > 0)
        age = xp.where(got, step_index - sent, 0) * self.dt
        neigh = xp.concatenate([held[..., :4] + held[..., 4:] * age[..., None], held[..., 4:]],
                               axis=-1)
        w = xp.where(got, xp.asarray(self.adjacency), 0.0)
        diff = _wrap_heading(est[:, None, :] - neigh, xp)  # (N, N, 8)
        psi = xp.sum(w[..., None] * diff, axis=1)
        b = xp.where(leader_valid, xp.asarray(self.pinning), 0.0)
        psi = psi + b[:, None] * _wrap_heading(est - leader, xp)
        psi1, psi2 = psi[:, :4], psi[:, 4:]
        v1 = 0.5 * xp.sum(psi1 * psi1, axis=1, keepdims=True)
        v2 = 0.5 * xp.sum(psi2 * psi2, axis=1, keepdims=True)
        active = (xp.sum(w, axis=1) + b)[:, None] > 0
        corr1 = pt_gain(v1, self.iota_o1, self.t_ob, 1.0, xp) * psi1 + self.g1 * xp.tanh(
            psi1 / self.sign_width)
        corr2 = pt_gain(v2, self.iota_o2, self.t_ob, 1.0, xp) * psi2 + self.g2 * xp.tanh(
            psi2 / self.sign_width)
        rate = xp.concatenate([est[:, 4:] - xp.where(active, corr1, 0.0),
                               -xp.where(active, corr2, 0.0)], axis=1)
        return ObserverState(est + self.dt * rate, rate, chan)
