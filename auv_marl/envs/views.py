"""LocalView: what one agent knows onboard, for scripted and learned policies alike.

DESIGN principle 5: every policy, scripted or learned, acts on the same onboard information —
its own state, the last *received* messages with their ages, its leader estimate (from those
messages only), the formation design and the obstacles within sensing range. Privileged
global state is only available through ``FormationEnv.state()``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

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


class HeldMessages(NamedTuple):
    """Held messages of one channel for every agent, in its in-neighbour slots.

    Slot j of agent i is ``ChannelLinks.padded[i, j]`` (the first ``len(senders[i])`` slots
    are real, the rest repeat node 0 and are sliced away by ``build_views``).
    """

    payload: Any  # (N, K, 10) last received message per slot
    age_steps: Any  # (N, K) steps since each held message was sent (0 where never received)
    valid: Any  # (N, K) bool, a message has been received in the slot


class Views(NamedTuple):
    """What every agent knows onboard at one step, batched over agents (a pytree).

    The fields of :class:`LocalView` with a leading agent axis (N, in agent order); the
    vehicle states and applied inputs per group. ``LocalView`` is one agent's slice of it.
    """

    step: Any  # () step index k
    t: Any  # () time [s]
    states: tuple  # per group (n_g, state_dim)
    applied: tuple  # per group (n_g, input_dim)
    positions: Any  # (N, 3) [m]
    headings: Any  # (N,) [rad]
    leader_position: Any  # (N, 3) leader estimate [m]
    leader_velocity: Any  # (N, 3) [m/s]
    leader_heading: Any  # (N,) [rad]
    leader_known: Any  # (N,) bool
    offsets: Any  # (N, 3) δ_i(t) for the estimated leader heading [m]
    desired_position: Any  # (N, 3) leader estimate + δ_i (own z for surface vessels) [m]
    desired_velocity: Any  # (N, 3) leader velocity estimate + dδ_i/dt [m/s]
    messages: tuple  # per channel a HeldMessages
    obstacle_vectors: Any  # (N, k, 3) [m]
    obstacle_distances: Any  # (N, k) [m]
    obstacle_valid: Any  # (N, k) bool
    steps_since_transmit: Any  # (N,) steps
    observations: Any  # (N, obs_dim) float32


def batched_views(
    spec: CoreSpec,
    state: core.CoreState,
    observations: Any,
    perception: core.Perception | None = None,
    links: tuple[ChannelLinks, ...] | None = None,
    xp: Any = np,
) -> Views:
    """The :class:`Views` of every agent from the core state (numpy or JAX, jittable).

    ``perception`` and ``links`` may pass precomputed ``core.perceive(spec, state, xp)`` and
    ``link_tables(spec)``.
    """
    if perception is None:
        perception = core.perceive(spec, state, xp)
    if links is None:
        links = link_tables(spec)
    pos, est = perception.positions, perception.leader
    t = state.step * spec.dt
    offsets = perception.offsets
    ahead = core.formation_offsets(spec, t + spec.dt, est.heading, xp)
    held = []
    for ch_state, table in zip(state.channels, links):
        sent = ch_state.held_send_step[table.receivers, table.padded]
        got = sent >= 0
        held.append(HeldMessages(ch_state.held_payload[table.receivers, table.padded],
                                 xp.where(got, state.step - sent, 0), got))
    return Views(
        step=state.step,
        t=t,
        states=tuple(state.groups),
        applied=tuple(state.applied),
        positions=pos,
        headings=perception.headings,
        leader_position=est.position,
        leader_velocity=est.velocity,
        leader_heading=est.heading,
        leader_known=est.known,
        offsets=offsets,
        desired_position=xp.where(spec.vertical_weight > 0, est.position + offsets, pos),
        desired_velocity=est.velocity + (ahead - offsets) / spec.dt,
        messages=tuple(held),
        obstacle_vectors=perception.obstacle_vectors,
        obstacle_distances=perception.obstacle_distances,
        obstacle_valid=perception.obstacle_valid,
        steps_since_transmit=xp.minimum(state.step - xp.asarray(state.last_transmit), 2**30),
        observations=observations,
    )


def build_views(
    spec: CoreSpec,
    state: core.CoreState,
    observations: np.ndarray,
    agents: list[str] | None = None,
    perception: core.Perception | None = None,
    links: tuple[ChannelLinks, ...] | None = None,
) -> dict[str, LocalView]:
    """LocalViews of the listed agents (default: all): slices of :func:`batched_views` (numpy).

    Every array of a view is a read-only view of the batched arrays.
    """
    if links is None:
        links = link_tables(spec)
    views = batched_views(spec, state, observations, perception, links, np)
    desired, desired_velocity = _frozen(views.desired_position), _frozen(views.desired_velocity)
    observations = _frozen(views.observations)
    since = views.steps_since_transmit.tolist()
    heading, leader_heading = views.headings.tolist(), views.leader_heading.tolist()
    known = views.leader_known.tolist()
    step, t = int(state.step), float(views.t)
    wanted = None if agents is None else set(agents)
    held = [(_frozen(m.payload), _frozen(m.age_steps), _frozen(m.valid)) for m in views.messages]
    result = {}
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
            result[name] = LocalView(
                agent=name,
                index=i,
                model=group.model.name,
                step=step,
                t=t,
                dt=spec.dt,
                state=np.asarray(x[local]),
                applied=np.asarray(applied[local]),
                input_limit=limit,
                position=views.positions[i],
                heading=heading[i],
                leader_position=views.leader_position[i],
                leader_velocity=views.leader_velocity[i],
                leader_heading=leader_heading[i],
                leader_known=known[i],
                offset=views.offsets[i],
                desired_position=desired[i],
                desired_velocity=desired_velocity[i],
                messages=messages,
                obstacle_vectors=views.obstacle_vectors[i],
                obstacle_distances=views.obstacle_distances[i],
                obstacle_valid=views.obstacle_valid[i],
                steps_since_transmit=since[i],
                observation=observations[i],
            )
    return result
