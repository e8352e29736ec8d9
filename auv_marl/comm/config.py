"""Build the network objects from a scenario's ``comm`` section: graphs, delays, losses, channels.

A scenario keeps each channel's ``graph``, ``delay`` and ``loss`` as plain mappings
(:class:`auv_marl.scenario.ChannelConfig`); this module turns them into :class:`Graph`,
:class:`DelayModel`, :class:`LossModel` and :class:`ChannelSpec` objects. Every error is a
:class:`~auv_marl.config.ConfigError` naming the key path (``comm.channels[0].loss.p``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from auv_marl.comm.delay import AcousticDelay, FixedDelay, NoDelay, RandomDelay, TimeVaryingDelay
from auv_marl.comm.graph import Graph
from auv_marl.comm.loss import BernoulliLoss, GilbertElliottLoss, NoLoss
from auv_marl.comm.network import ChannelSpec
from auv_marl.config import ConfigError

DELAYS = {
    "none": NoDelay,
    "fixed": FixedDelay,
    "time_varying": TimeVaryingDelay,
    "random": RandomDelay,
    "acoustic": AcousticDelay,
}
"""Delay models by the ``type`` of a channel's ``delay`` mapping."""

LOSSES = {"none": NoLoss, "bernoulli": BernoulliLoss, "gilbert_elliott": GilbertElliottLoss}
"""Loss models by the ``type`` of a channel's ``loss`` mapping."""


def construct(registry: dict[str, type], spec: dict, what: str) -> Any:
    """Instantiate ``registry[spec['type']]`` with the remaining keys of ``spec``.

    Raises:
        ConfigError: Naming ``what`` (the key path) and the unknown type or key, or the
            constructor's complaint.

    """
    if not isinstance(spec, dict) or "type" not in spec:
        raise ConfigError(f"{what}: expected a mapping with a 'type' key, got {spec!r}")
    kind = spec["type"]
    if kind not in registry:
        raise ConfigError(f"{what}.type: unknown {kind!r} (valid: {', '.join(sorted(registry))})")
    cls = registry[kind]
    kwargs = {k: v for k, v in spec.items() if k != "type"}
    valid = {f.name for f in dataclasses.fields(cls)}
    for key in kwargs:
        if key not in valid:
            raise ConfigError(
                f"{what}.{key}: unknown key for {kind!r} (valid: {', '.join(sorted(valid))})"
            )
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as error:
        raise ConfigError(f"{what}: {error}") from error


def make_graph(spec: dict, n_followers: int, what: str = "graph") -> Graph:
    """Build a Graph from a config mapping.

    Forms: ``{type: complete|chain|ring|star, weight: 1.0, pinned: [1, ...] | all,
    bidirectional: false}`` (``pinned`` lists exactly the follower numbers 1..N that hear the
    leader, default ``[1]``; ``star`` pins every follower and takes no ``pinned``;
    ``chain``/``ring`` link i → i+1, both ways when ``bidirectional``), or
    ``{adjacency: [[...]], pinning: [...]}``, or ``{laplacian: [[...]], leader_pinning: [...]}``.

    Raises:
        ConfigError: Naming ``what`` (the key path) and the offending key or value.
    """
    try:
        graph = _graph_from(dict(spec), n_followers, what)
    except ConfigError:
        raise
    except (ValueError, TypeError) as error:
        raise ConfigError(f"{what}: {error}") from error
    if graph.n_followers != n_followers:
        raise ConfigError(
            f"{what}: graph has {graph.n_followers} followers, the team has {n_followers}"
        )
    return graph


def _graph_from(spec: dict, n_followers: int, what: str) -> Graph:
    if "laplacian" in spec:
        _only(spec, {"laplacian", "leader_pinning"}, what)
        return Graph.from_laplacian(
            np.asarray(spec["laplacian"], float),
            np.asarray(spec.get("leader_pinning", np.zeros(n_followers)), float),
        )
    if "adjacency" in spec:
        _only(spec, {"adjacency", "pinning"}, what)
        if "pinning" not in spec:
            raise ConfigError(f"{what}.pinning: required with 'adjacency' (leader gains b_i)")
        return Graph(np.asarray(spec["adjacency"], float), np.asarray(spec["pinning"], float))
    kind = spec.pop("type", "complete")
    _only(spec, {"weight", "pinned", "bidirectional"}, what)
    weight = float(spec.get("weight", 1.0))
    pinned = spec.get("pinned", [1])
    if pinned == "all":
        pinned_nodes: tuple = tuple(range(1, n_followers + 1))
    elif isinstance(pinned, (list, tuple)) and all(
        isinstance(node, int) and not isinstance(node, bool) for node in pinned
    ):
        pinned_nodes = tuple(pinned)
    else:
        raise ConfigError(f"{what}.pinned: expected a list of follower numbers or 'all', "
                          f"got {pinned!r}")
    for node in pinned_nodes:
        if not 1 <= node <= n_followers:
            raise ConfigError(f"{what}.pinned: follower {node} out of range 1..{n_followers}")
    if kind == "complete":
        return Graph.complete(n_followers, weight, pinned=pinned_nodes)
    if kind == "star":
        if "pinned" in spec:
            raise ConfigError(f"{what}.pinned: a 'star' graph pins every follower")
        return Graph.star_from_leader(n_followers, weight)
    if kind in ("chain", "ring"):
        make = Graph.chain if kind == "chain" else Graph.ring
        base = make(n_followers, weight, bidirectional=bool(spec.get("bidirectional", False)))
        pin = np.zeros(n_followers)
        pin[[node - 1 for node in pinned_nodes]] = weight
        return Graph(base.adjacency, pin)
    raise ConfigError(f"{what}.type: unknown {kind!r} (valid: chain, complete, ring, star)")


def _only(spec: dict, allowed: set[str], what: str) -> None:
    for key in spec:
        if key not in allowed:
            raise ConfigError(f"{what}.{key}: unknown key (valid: {', '.join(sorted(allowed))})")


def make_channel(
    config: Any, n_followers: int, dt: float, payload_dim: int, what: str = "channel"
) -> ChannelSpec:
    """Build one :class:`ChannelSpec` from a ``ChannelConfig`` of a scenario's ``comm`` section.

    Args:
        config: The channel's config (``name``, ``graph``, ``delay``, ``loss``,
            ``range_limit`` (None: unlimited), ``max_age_steps``, ``cost_per_transmission``).
        n_followers: Followers N of the team (graph size).
        dt: Env step [s] (the delay buffer is sized for it).
        payload_dim: Length of one message.
        what: Key path of the channel, e.g. ``comm.channels[0]``.

    Raises:
        ConfigError: Naming the key path of the invalid part.

    """
    graph = make_graph(config.graph, n_followers, f"{what}.graph")
    delay = construct(DELAYS, config.delay, f"{what}.delay")
    loss = construct(LOSSES, config.loss, f"{what}.loss")
    try:
        channel = ChannelSpec(
            name=config.name,
            graph=graph,
            payload_dim=payload_dim,
            delay=delay,
            loss=loss,
            range_limit=math.inf if config.range_limit is None else config.range_limit,
            max_age_steps=config.max_age_steps,
            cost_per_transmission=config.cost_per_transmission,
        )
        channel.buffer_slots(dt)
    except ValueError as error:
        raise ConfigError(f"{what}: {error}") from error
    return channel


def make_channels(
    comm: Any, n_followers: int, dt: float, payload_dim: int
) -> tuple[ChannelSpec, ...]:
    """Build every channel of a scenario's ``comm`` section (a ``CommSpec``), in order.

    Raises:
        ConfigError: Naming ``comm.channels[i]`` and the key of the invalid part.

    """
    return tuple(
        make_channel(config, n_followers, dt, payload_dim, f"comm.channels[{i}]")
        for i, config in enumerate(comm.channels)
    )
