"""Policy-side message channels: payloads other than the state, over the scenario's network.

The env broadcasts each vehicle's *state* (10-vector). Some controllers also exchange other
data — EMPC's assumed trajectories, DRPSC's leader estimates, a path parameter γ. Those must
reach neighbours only through the communication layer, with the scenario's graph, delays,
losses, range and age limits. :class:`PolicyChannel` gives a policy its own instance of a
scenario channel (same :class:`~auv_marl.comm.ChannelSpec`, except the payload size), driven by
the pure ``comm.channel_step`` with its own seeded RNG, and counts every transmission.

Call ``reset(seed)`` at the policy's reset, then ``step(step_index, transmit, payloads,
positions)`` exactly once per env step (consecutive step indices), then read
``held(receiver)``.

A step in which nothing is sent and nothing is in flight, on a channel whose loss model has
no state (``NoLoss``), leaves the channel state unchanged, so :meth:`PolicyChannel.step`
skips ``channel_step`` there (its noise is still drawn, so the random stream is the same);
tested against ``channel_step`` on every step.  The graph is static: each receiver's senders
and weights are computed once.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from auv_marl.comm import (
    ChannelSpec,
    ChannelState,
    channel_step,
    init_channel_state,
    sample_channel_noise,
)
from auv_marl.comm.loss import NoLoss


@dataclasses.dataclass(frozen=True)
class HeldMessages:
    """What one receiver holds on a policy channel.

    Attributes:
        senders: (k,) node ids it listens to (0 = leader).
        payload: (k, d) last received payloads.
        age_steps: (k,) steps since each was sent (0 where never received).
        valid: (k,) bool, something was received from that sender.
        weights: (k,) graph weights (b_i for the leader, a_ij otherwise).

    """

    senders: np.ndarray
    payload: np.ndarray
    age_steps: np.ndarray
    valid: np.ndarray
    weights: np.ndarray


class PolicyChannel:
    """A policy's own channel over a scenario channel's graph, delay and loss models.

    Args:
        env: The FormationEnv (its ``spec_core.channels`` provide the network).
        payload_dim: Length of one message.
        channel: Name of the scenario channel to copy (default: the first).
        name: Name of this channel (for error messages and stats).

    """

    def __init__(
        self, env: Any, payload_dim: int, channel: str | None = None, name: str = "policy"
    ) -> None:
        channels = {c.name: c for c in env.spec_core.channels}
        if channel is None:
            base = env.spec_core.channels[0]
        elif channel in channels:
            base = channels[channel]
        else:
            raise ValueError(
                f"PolicyChannel {name!r}: scenario has no channel {channel!r} "
                f"(channels: {', '.join(channels)})"
            )
        self.spec: ChannelSpec = dataclasses.replace(base, name=name, payload_dim=payload_dim)
        self.dt = env.spec_core.dt
        self.n_nodes = env.spec_core.n_followers + 1
        self._rng = np.random.default_rng(0)
        self.state: ChannelState = init_channel_state(self.spec, self.n_nodes, np, dt=self.dt)
        self._step = -1
        self._in_flight = False
        self._stateless_loss = isinstance(self.spec.loss, NoLoss)
        graph = self.spec.graph
        self._senders = [np.asarray(graph.in_neighbors(node), dtype=int)
                         for node in range(self.n_nodes)]
        self._weights = [np.array([graph.pinning[node - 1] if j == 0
                                   else graph.adjacency[node - 1, j - 1] for j in senders],
                                  dtype=float)
                         for node, senders in enumerate(self._senders)]

    def reset(self, seed: int | None) -> None:
        """Empty the channel and reseed its loss/delay randomness."""
        self._rng = np.random.default_rng(None if seed is None else seed + 7919)
        self.state = init_channel_state(self.spec, self.n_nodes, np, dt=self.dt)
        self._step = -1
        self._in_flight = False

    def step(
        self, step_index: int, transmit: np.ndarray, payloads: np.ndarray, positions: np.ndarray
    ) -> None:
        """Advance one env step: nodes with ``transmit`` broadcast ``payloads``.

        Args:
            step_index: The env step k (must follow the previous call's by exactly one).
            transmit: (N + 1,) bool over nodes (node 0 = leader).
            payloads: (N + 1, payload_dim).
            positions: (N + 1, 3) node positions (range limit, acoustic delay).

        """
        if step_index != self._step + 1:
            raise ValueError(
                f"PolicyChannel {self.spec.name!r}: step {step_index} after step {self._step}; "
                "call step() once per env step with consecutive indices"
            )
        transmit = np.asarray(transmit, bool)
        noise = sample_channel_noise(self._rng, self.n_nodes)
        if self._stateless_loss and not self._in_flight and not transmit.any():
            # channel_step would return an equal state (module docstring); it would also
            # have checked the shapes.
            shapes = {"transmit": (transmit.shape, (self.n_nodes,)),
                      "payloads": (np.shape(payloads), (self.n_nodes, self.spec.payload_dim)),
                      "positions": (np.shape(positions), (self.n_nodes, 3))}
            for what, (got, expected) in shapes.items():
                if got != expected:
                    raise ValueError(f"PolicyChannel {self.spec.name!r}: {what} has shape "
                                     f"{got}, expected {expected}")
            self._step = step_index
            return
        self.state = channel_step(
            self.spec,
            self.state,
            step_index,
            self.dt,
            transmit,
            np.asarray(payloads, float),
            np.asarray(positions, float),
            noise,
            np,
        )
        self._step = step_index
        self._in_flight = bool((self.state.flight_send_step >= 0).any())

    def held(self, receiver_node: int) -> HeldMessages:
        """Messages held by node ``receiver_node`` (follower i is node i + 1)."""
        if not 0 <= receiver_node < self.n_nodes:
            raise ValueError(
                f"PolicyChannel {self.spec.name!r}: receiver node {receiver_node} out of "
                f"range 0..{self.n_nodes - 1}"
            )
        senders = self._senders[receiver_node]
        sent = self.state.held_send_step[receiver_node, senders]
        got = sent >= 0
        return HeldMessages(
            senders=senders.copy(),
            payload=self.state.held_payload[receiver_node, senders],
            age_steps=(self._step - sent) * got,
            valid=got,
            weights=self._weights[receiver_node].copy(),
        )

    @property
    def transmissions(self) -> np.ndarray:
        """(N + 1,) broadcasts per node so far."""
        return np.asarray(self.state.transmissions)
