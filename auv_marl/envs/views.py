"""LocalView: what one agent knows onboard, for scripted and learned policies alike.

DESIGN principle 5: every policy, scripted or learned, acts on the same onboard information —
its own state, the last *received* messages with their ages, its leader estimate (from those
messages only), the formation design and the obstacles within sensing range. Privileged
global state is only available through ``FormationEnv.state()``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from auv_marl.envs import core
from auv_marl.envs.build import CoreSpec


@dataclass(frozen=True)
class ReceivedMessages:
    """Held messages of one channel at one receiver (zero-order hold of the last received).

    Attributes:
        senders: (k,) node ids of the in-neighbours on this channel (0 = leader).
        payload: (k, 10) last received ``[x, y, z, θ, ψ, ẋ, ẏ, ż, θ̇, ψ̇]`` per sender.
        age_steps: (k,) steps since each held message was *sent* (0 where never received).
        valid: (k,) bool, a message from that sender has been received.
        weights: (k,) graph weights a_ij (b_i for the leader).

    """

    senders: np.ndarray
    payload: np.ndarray
    age_steps: np.ndarray
    valid: np.ndarray
    weights: np.ndarray


@dataclass(frozen=True)
class LocalView:
    """One agent's onboard information at one step.

    Attributes:
        agent: Agent name, e.g. ``"auv_1"``.
        index: Follower index (node id − 1).
        model: Vehicle model name (``auv_marl.dynamics`` registry key).
        step: Step index k; ``t = step · dt``.
        t: Time [s].
        dt: Env step [s].
        state: (state_dim,) own full state (η then ν, model order).
        applied: (input_dim,) inputs applied in the last step (physical units).
        input_limit: (input_dim,) symmetric saturation bounds.
        position: (3,) own world position [m].
        heading: own yaw ψ [rad].
        leader_position: (3,) leader position estimate [m] (from messages only).
        leader_velocity: (3,) leader velocity estimate [m/s].
        leader_heading: leader heading estimate [rad].
        leader_known: whether any leader or neighbour message has been received.
        offset: (3,) own world-frame formation offset δ_i(t) for the estimated leader heading.
        desired_position: (3,) leader estimate + δ_i [m] (own z for surface vessels).
        desired_velocity: (3,) leader velocity estimate + dδ_i/dt [m/s].
        messages: channel name → :class:`ReceivedMessages`.
        obstacle_vectors: (k, 3) world vectors to the closest points of the nearest obstacles
            within sensing range [m] (zero where invalid).
        obstacle_distances: (k,) their signed distances [m].
        obstacle_valid: (k,) bool.
        steps_since_transmit: steps since this agent last transmitted (large if never).
        observation: the flat float32 observation of this agent.

    """

    agent: str
    index: int
    model: str
    step: int
    t: float
    dt: float
    state: np.ndarray
    applied: np.ndarray
    input_limit: np.ndarray
    position: np.ndarray
    heading: float
    leader_position: np.ndarray
    leader_velocity: np.ndarray
    leader_heading: float
    leader_known: bool
    offset: np.ndarray
    desired_position: np.ndarray
    desired_velocity: np.ndarray
    messages: dict
    obstacle_vectors: np.ndarray
    obstacle_distances: np.ndarray
    obstacle_valid: np.ndarray
    steps_since_transmit: int
    observation: np.ndarray


class ChannelLinks(NamedTuple):
    """Static in-neighbour table of one channel, for every agent (read-only arrays)."""

    senders: tuple  # per agent: (k_i,) in-neighbour node ids (0 = leader), ascending
    weights: tuple  # per agent: (k_i,) graph weights a_ij (b_i for the leader)
    padded: np.ndarray  # (N, max k_i) senders, right-padded with node 0 (sliced away)
    receivers: np.ndarray  # (N, 1) receiving node ids 1..N (the row index of the gathers)


def link_tables(spec: CoreSpec) -> tuple[ChannelLinks, ...]:
    """Static in-neighbour tables of every channel (what ``build_views`` gathers from)."""
    tables = []
    for channel in spec.channels:
        senders, weights = [], []
        for i in range(spec.n_followers):
            ids = np.asarray(channel.graph.in_neighbors(i + 1), dtype=int)
            w = np.array(
                [channel.graph.pinning[i] if j == 0 else channel.graph.adjacency[i, j - 1]
                 for j in ids]
            )
            ids.flags.writeable = False
            w.flags.writeable = False
            senders.append(ids)
            weights.append(w)
        width = max((len(ids) for ids in senders), default=0)
        padded = np.zeros((spec.n_followers, width), dtype=int)
        for i, ids in enumerate(senders):
            padded[i, : len(ids)] = ids
        padded.flags.writeable = False
        receivers = np.arange(1, spec.n_followers + 1)[:, None]
        receivers.flags.writeable = False
        tables.append(ChannelLinks(tuple(senders), tuple(weights), padded, receivers))
    return tuple(tables)


def _frozen(array) -> np.ndarray:
    """A read-only view of ``array`` (the array itself stays writable for its owner)."""
    view = np.asarray(array).view()
    view.flags.writeable = False
    return view


def build_views(
    spec: CoreSpec,
    state: core.CoreState,
    observations: np.ndarray,
    agents: list[str] | None = None,
    perception: core.Perception | None = None,
    links: tuple[ChannelLinks, ...] | None = None,
) -> dict[str, LocalView]:
    """LocalViews of the listed agents (default: all) from the core state (numpy).

    ``perception`` and ``links`` may pass precomputed ``core.perceive(spec, state, np)`` and
    ``link_tables(spec)``.
    """
    if perception is None:
        perception = core.perceive(spec, state, np)
    if links is None:
        links = link_tables(spec)
    pos, psi, est = perception.positions, perception.headings, perception.leader
    t = state.step * spec.dt
    offsets = perception.offsets
    ahead = core.formation_offsets(spec, t + spec.dt, est.heading, np)
    offset_rates = (ahead - offsets) / spec.dt
    desired = _frozen(np.where(spec.vertical_weight > 0, est.position + offsets, pos))
    desired_velocity = _frozen(est.velocity + offset_rates)
    observations = _frozen(observations)
    rel, dist, valid = (
        perception.obstacle_vectors,
        perception.obstacle_distances,
        perception.obstacle_valid,
    )
    since = np.minimum(state.step - np.asarray(state.last_transmit), 2**30).tolist()
    heading, leader_heading = psi.tolist(), est.heading.tolist()
    known = est.known.tolist()
    step, t = int(state.step), float(t)
    wanted = None if agents is None else set(agents)
    held = []  # per channel: payload (N, k, 10), age (N, k), valid (N, k), every agent at once
    for ch_state, table in zip(state.channels, links):
        sent = ch_state.held_send_step[table.receivers, table.padded]
        got = sent >= 0
        payload = np.asarray(ch_state.held_payload[table.receivers, table.padded])
        held.append((_frozen(payload), _frozen(np.where(got, state.step - sent, 0)),
                     _frozen(got)))
    views = {}
    for group, x, applied in zip(spec.groups, state.groups, state.applied):
        x, applied, limit = _frozen(x), _frozen(applied), _frozen(group.input_limit)
        for local, name in enumerate(group.agent_names):
            if wanted is not None and name not in wanted:
                continue
            i = group.start + local
            messages = {}
            for channel, table, (payload, age, got) in zip(spec.channels, links, held):
                k = len(table.senders[i])
                messages[channel.name] = ReceivedMessages(
                    senders=table.senders[i],
                    payload=payload[i, :k],
                    age_steps=age[i, :k],
                    valid=got[i, :k],
                    weights=table.weights[i],
                )
            views[name] = LocalView(
                agent=name,
                index=i,
                model=group.model.name,
                step=step,
                t=t,
                dt=spec.dt,
                state=np.asarray(x[local]),
                applied=np.asarray(applied[local]),
                input_limit=limit,
                position=pos[i],
                heading=heading[i],
                leader_position=est.position[i],
                leader_velocity=est.velocity[i],
                leader_heading=leader_heading[i],
                leader_known=known[i],
                offset=offsets[i],
                desired_position=desired[i],
                desired_velocity=desired_velocity[i],
                messages=messages,
                obstacle_vectors=rel[i],
                obstacle_distances=dist[i],
                obstacle_valid=valid[i],
                steps_since_transmit=since[i],
                observation=observations[i],
            )
    return views
