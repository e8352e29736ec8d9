"""LocalView: what one agent knows onboard, for scripted and learned policies alike.

DESIGN principle 5: every policy, scripted or learned, acts on the same onboard information —
its own state, the last *received* messages with their ages, its leader estimate (from those
messages only), the formation design and the obstacles within sensing range. Privileged
global state is only available through ``FormationEnv.state()``.
"""

from __future__ import annotations

from dataclasses import dataclass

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


def build_views(
    spec: CoreSpec, state: core.CoreState, observations: np.ndarray, agents: list[str] | None = None
) -> dict[str, LocalView]:
    """LocalViews of the listed agents (default: all) from the core state (numpy)."""
    pos = core.positions(spec, state, np)
    psi = core.headings(spec, state, np)
    est = core.leader_estimate(spec, state, np)
    t = state.step * spec.dt
    offsets = core.formation_offsets(spec, t, est.heading, np)
    offset_rates = (core.formation_offsets(spec, t + spec.dt, est.heading, np) - offsets) / spec.dt
    if spec.sensing.k_obstacles > 0:
        rel, dist, valid = spec.obstacles.nearest(
            pos, spec.sensing.k_obstacles, spec.sensing.range, np
        )
    else:
        rel = np.zeros((spec.n_followers, 0, 3))
        dist = np.zeros((spec.n_followers, 0))
        valid = np.zeros((spec.n_followers, 0), dtype=bool)
    wanted = set(spec.agent_names if agents is None else agents)
    views = {}
    for group, x, applied in zip(spec.groups, state.groups, state.applied):
        for local, name in enumerate(group.agent_names):
            if name not in wanted:
                continue
            i = group.start + local
            messages = {}
            for channel, ch_state in zip(spec.channels, state.channels):
                senders = np.asarray(channel.graph.in_neighbors(i + 1), dtype=int)
                sent = ch_state.held_send_step[i + 1, senders]
                got = sent >= 0
                weights = np.array(
                    [
                        channel.graph.pinning[i] if j == 0 else channel.graph.adjacency[i, j - 1]
                        for j in senders
                    ]
                )
                messages[channel.name] = ReceivedMessages(
                    senders=senders,
                    payload=np.asarray(ch_state.held_payload[i + 1, senders]),
                    age_steps=np.where(got, state.step - sent, 0),
                    valid=got,
                    weights=weights,
                )
            views[name] = LocalView(
                agent=name,
                index=i,
                model=group.model.name,
                step=int(state.step),
                t=float(t),
                dt=spec.dt,
                state=np.asarray(x[local]),
                applied=np.asarray(applied[local]),
                input_limit=group.input_limit,
                position=pos[i],
                heading=float(psi[i]),
                leader_position=est.position[i],
                leader_velocity=est.velocity[i],
                leader_heading=float(est.heading[i]),
                leader_known=bool(est.known[i]),
                offset=offsets[i],
                desired_position=np.where(
                    spec.vertical_weight[i] > 0, est.position[i] + offsets[i], pos[i]
                ),
                desired_velocity=est.velocity[i] + offset_rates[i],
                messages=messages,
                obstacle_vectors=rel[i],
                obstacle_distances=dist[i],
                obstacle_valid=valid[i],
                steps_since_transmit=int(min(state.step - state.last_transmit[i], 2**30)),
                observation=observations[i],
            )
    return views
