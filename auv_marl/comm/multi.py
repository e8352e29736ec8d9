"""A network of several channels sharing the same nodes (e.g. position and velocity).

[LMI] (LMI) uses two independent topologies ``G_p`` and ``G_v`` with their own delays;
DRPSC ([DRPSC]) counts transmissions per channel. A :class:`NetworkSpec` is a tuple of
:class:`~auv_marl.comm.network.ChannelSpec` with distinct names over the same node set; the
network state is a ``dict`` name -> :class:`~auv_marl.comm.network.ChannelState` (a JAX
pytree), and :func:`network_step` steps every channel with its own transmit pattern,
payloads and noise.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from auv_marl.comm.network import (
    ChannelNoise,
    ChannelSpec,
    ChannelState,
    channel_step,
    init_channel_state,
    sample_channel_noise,
)


@dataclass(frozen=True)
class NetworkSpec:
    """Channels over one node set (leader = node 0, followers ``1..N``).

    Attributes:
        channels: One or more channel specs with distinct names and equal ``n_nodes``.

    Raises:
        ValueError: If there are no channels, a name repeats, or node counts differ.

    """

    channels: tuple[ChannelSpec, ...]

    def __post_init__(self) -> None:
        channels = tuple(self.channels)
        object.__setattr__(self, "channels", channels)
        if not channels:
            raise ValueError("NetworkSpec.channels: need at least one channel")
        seen: set[str] = set()
        for c in channels:
            if not isinstance(c, ChannelSpec):
                raise ValueError(f"NetworkSpec.channels: expected ChannelSpec, got {c!r}")
            if c.name in seen:
                raise ValueError(f"NetworkSpec.channels: channel name {c.name!r} repeats")
            seen.add(c.name)
            if c.n_nodes != channels[0].n_nodes:
                raise ValueError(
                    f"NetworkSpec.channels: channel {c.name!r} has {c.n_nodes} nodes, "
                    f"channel {channels[0].name!r} has {channels[0].n_nodes}"
                )

    @property
    def names(self) -> tuple[str, ...]:
        """Channel names in order."""
        return tuple(c.name for c in self.channels)

    @property
    def n_nodes(self) -> int:
        """Number of nodes ``n = N + 1``."""
        return self.channels[0].n_nodes

    def channel(self, name: str) -> ChannelSpec:
        """Return the channel called ``name``.

        Raises:
            KeyError: Naming the unknown channel and the known ones.

        """
        for c in self.channels:
            if c.name == name:
                return c
        raise KeyError(f"no channel {name!r}; channels are {list(self.names)}")


def init_network_state(
    spec: NetworkSpec, xp: Any = np, *, dt: float | None = None
) -> dict[str, ChannelState]:
    """Empty state of every channel, keyed by name (see :func:`init_channel_state`)."""
    return {c.name: init_channel_state(c, None, xp, dt=dt) for c in spec.channels}


def sample_network_noise(rng: np.random.Generator, spec: NetworkSpec) -> dict[str, ChannelNoise]:
    """One step of noise for every channel, in channel order, from a numpy ``Generator``."""
    return {c.name: sample_channel_noise(rng, c.n_nodes) for c in spec.channels}


def sample_network_noise_jax(key: Any, spec: NetworkSpec) -> dict[str, ChannelNoise]:
    """One step of noise for every channel from a JAX PRNG key (a single uniform draw).

    Channel ``c`` gets slice ``c`` of one ``(n_channels, 3, n, n)`` uniform array, laid out
    as in :func:`~auv_marl.comm.network.sample_channel_noise_jax`.
    """
    import jax

    n = spec.n_nodes
    u = jax.random.uniform(key, (len(spec.channels), 3, n, n))
    return {c.name: ChannelNoise(u[i, 0], u[i, 1:]) for i, c in enumerate(spec.channels)}


def _require_keys(what: str, mapping: Mapping[str, Any], spec: NetworkSpec) -> None:
    if set(mapping) != set(spec.names):
        raise ValueError(
            f"network_step: {what} has channels {sorted(mapping)}, expected {sorted(spec.names)}"
        )


def network_step(
    spec: NetworkSpec,
    states: Mapping[str, ChannelState],
    step_index: Any,
    dt: Any,
    transmit: Mapping[str, Any],
    payloads: Mapping[str, Any],
    positions: Any,
    noise: Mapping[str, ChannelNoise],
    xp: Any = np,
) -> dict[str, ChannelState]:
    """Step every channel once (see :func:`~auv_marl.comm.network.channel_step`).

    Args:
        spec: The network (static under ``jit``).
        states: Channel name -> state.
        step_index: Current step ``k``.
        dt: Step length [s].
        transmit: Channel name -> ``(n,)`` bool; each channel triggers independently.
        payloads: Channel name -> ``(n, d_channel)`` float.
        positions: ``(n, 3)`` [m] node positions, shared by all channels.
        noise: Channel name -> :class:`~auv_marl.comm.network.ChannelNoise`.
        xp: Array namespace.

    Returns:
        Channel name -> new state.

    Raises:
        ValueError: If a mapping's channel names differ from the spec's.

    """
    for what, mapping in (
        ("states", states),
        ("transmit", transmit),
        ("payloads", payloads),
        ("noise", noise),
    ):
        _require_keys(what, mapping, spec)
    return {
        c.name: channel_step(
            c,
            states[c.name],
            step_index,
            dt,
            transmit[c.name],
            payloads[c.name],
            positions,
            noise[c.name],
            xp,
        )
        for c in spec.channels
    }
