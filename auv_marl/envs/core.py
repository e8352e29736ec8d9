"""The pure core of FormationEnv: transition, onboard observation, reward terms.

Everything here is a pure function of ``(spec, state, params, inputs, noise)`` written against an
array namespace ``xp`` (numpy for the reference env, ``jax.numpy`` for the batched core in
``auv_marl.envs.vector``), so both run the same code. The env shell owns the RNG and turns
dicts into arrays; nothing here draws random numbers.

Node indexing: node 0 is the leader, node ``i + 1`` is follower ``i`` (agent order of
``Scenario.agent_names``). Every node broadcasts a 10-vector message
``[x, y, z, θ, ψ, ẋ, ẏ, ż, θ̇, ψ̇]`` (world-frame pose and pose rates; θ = 0 for vehicles without
pitch, z = 0 for surface vessels).

Timing of one step ``k → k + 1`` (dt seconds):
1. controls are saturated to the vehicle's input limits, then the vehicles are integrated over
   dt with the disturbance and current held constant during the step (zero-order hold); the
   leader moves (virtual: exactly on the reference at ``t_{k+1}``; vehicle: a kinematic AUV
   steered onto the reference); the Gauss–Markov current (if any) takes one exact step;
2. each node that transmits (the transmit decision taken at ``k``) broadcasts its state at
   ``k + 1``, with send step ``k + 1``; the network delivers it after the link delay ``d``, so
   it is in the observation at ``k + 1 + d`` with age ``d`` (delay 0: seen at once, age 0, as
   in the papers' delay-free case).
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import numpy as np

from auv_marl.comm import ChannelNoise, channel_step, ideal_channel_step, init_channel_state
from auv_marl.dynamics import integrate_model
from auv_marl.dynamics.base import stack_last
from auv_marl.envs.build import CoreSpec
from auv_marl.envs.layout import BLOCKS, LAYOUT, observation_scale
from auv_marl.world.obstacles import select_nearest

MESSAGE_DIM = 10  # [x, y, z, θ, ψ, ẋ, ẏ, ż, θ̇, ψ̇]
NEVER = -(2**30)  # step index meaning "never happened"


class CoreState(NamedTuple):
    """Complete simulation state (a pytree under JAX).

    Attributes:
        step: () int, steps taken so far (t = step · dt).
        leader: (8,) [x, y, z, ψ, ẋ, ẏ, ż, ψ̇] leader pose and world-frame rates
            [m, rad, m/s, rad/s].
        groups: one (n_g, state_dim_g) array per vehicle group (η then ν, model order).
        applied: one (n_g, input_dim_g) array per group: the inputs applied in the last step
            (after saturation) [N, N·m or m/s, rad/s, m/s² depending on the model].
        channels: one ``ChannelState`` per network channel.
        current: (3,) world-frame water velocity [m/s].
        last_transmit: (N,) int, step of each follower's last transmission (NEVER if none).

    """

    step: Any
    leader: Any
    groups: tuple
    applied: tuple
    channels: tuple
    current: Any
    last_transmit: Any


class CoreNoise(NamedTuple):
    """Random inputs of one transition (drawn by the caller)."""

    channels: tuple  # one comm ChannelNoise per channel
    current: Any  # (3,) standard normal draws for the Gauss–Markov current


def _wrap(angle, xp):
    return xp.arctan2(xp.sin(angle), xp.cos(angle))


def _rows(vector, count, xp):
    """(count, d) array whose rows are the (d,) ``vector`` (values exact, signed zeros kept)."""
    return xp.ones((count, 1)) * vector


def group_messages(spec: CoreSpec, state: CoreState, xp) -> Any:
    """(N, 10) follower messages ``[pose5, pose5 rates]`` from the current state."""
    rows = []
    for group, x, applied in zip(spec.groups, state.groups, state.applied):
        model = group.model
        zero_dist = xp.zeros((group.count, model.disturbance_dim), dtype=x.dtype)
        current = _rows(state.current, group.count, xp)
        eta_dot = model.derivative(x, applied, zero_dist, current, group.params_nominal, xp)
        # One gather from [x, ẋ, 0]: the zero column stands for components the model lacks.
        index = _message_index(group.pose5_index, x.shape[-1], eta_dot.shape[-1])
        if xp is not np:
            # A fresh int32 copy: JAX keeps the array it made from a numpy constant, and one
            # made under ``jax.enable_x64`` (int64) breaks later float32 traces.
            index = np.array(index, dtype=np.int32)
        zero = xp.zeros((group.count, 1), dtype=x.dtype)
        rows.append(xp.concatenate([x, eta_dot, zero], axis=-1)[:, index])
    return xp.concatenate(rows, axis=0)


@functools.lru_cache(maxsize=64)
def _message_index(layout: tuple, width: int, rate_width: int) -> np.ndarray:
    """(10,) read-only columns of ``[x, ẋ, 0]`` holding a group's ``[pose5, pose5 rates]``.

    ``layout`` is ``GroupSpec.pose5_index`` (None: a component the model lacks, read from the
    zero column); ``width`` and ``rate_width`` are the widths of x and ẋ.
    """
    zero_column = width + rate_width
    index = [zero_column if j is None else j for j in layout]
    index += [zero_column if j is None else width + j for j in layout]
    index = np.asarray(index, dtype=int)
    index.flags.writeable = False
    return index


def leader_message(state: CoreState, xp) -> Any:
    """(10,) leader message from the leader state."""
    lead = state.leader
    zero = xp.zeros((1,), dtype=lead.dtype)
    return xp.concatenate([lead[:3], zero, lead[3:7], zero, lead[7:]])


def positions(spec: CoreSpec, state: CoreState, xp) -> Any:
    """(N, 3) follower positions [m]."""
    return xp.concatenate(
        [g.model.position(x, xp) for g, x in zip(spec.groups, state.groups)], axis=0
    )


def headings(spec: CoreSpec, state: CoreState, xp) -> Any:
    """(N,) follower headings ψ [rad]."""
    return xp.concatenate([g.model.heading(x, xp) for g, x in zip(spec.groups, state.groups)])


def body_velocities(spec: CoreSpec, state: CoreState, xp) -> Any:
    """(N, 5) follower body velocities, zero-padded to 5 components (model order)."""
    rows = []
    for group, x, applied in zip(spec.groups, state.groups, state.applied):
        nu = group.model.body_velocity(x, applied, xp)
        pad = 5 - nu.shape[-1]
        if pad:
            nu = xp.concatenate([nu, xp.zeros((group.count, pad), dtype=nu.dtype)], axis=-1)
        rows.append(nu)
    return xp.concatenate(rows, axis=0)


def leader_step(spec: CoreSpec, leader, t_next, xp):
    """Advance the leader to ``t_next``; returns the new (8,) leader state."""
    if spec.leader_kind == "virtual":
        ref = spec.reference.sample(t_next, xp)
        return xp.concatenate(
            [
                ref.position,
                xp.reshape(ref.heading, (1,)),
                ref.velocity,
                xp.reshape(ref.yaw_rate, (1,)),
            ]
        )
    lead = spec.leader
    ref_now = spec.reference.sample(t_next - spec.dt, xp)
    pos, psi = leader[:3], leader[3]
    world_cmd = ref_now.velocity + lead.gain * (ref_now.position - pos)
    c, s = xp.cos(psi), xp.sin(psi)
    body = stack_last(
        [c * world_cmd[0] + s * world_cmd[1], -s * world_cmd[0] + c * world_cmd[1], world_cmd[2]],
        xp,
    )
    body = xp.minimum(xp.maximum(body, -lead.max_speed), lead.max_speed)  # clip
    yaw_rate = ref_now.yaw_rate + lead.gain * _wrap(ref_now.heading - psi, xp)
    yaw_rate = xp.minimum(xp.maximum(yaw_rate, -lead.max_yaw_rate), lead.max_yaw_rate)
    tau = xp.reshape(xp.concatenate([body, xp.reshape(yaw_rate, (1,))]), (1, 4))
    model = spec.leader_model
    zeros = xp.zeros((1, 4), dtype=tau.dtype)
    still = xp.zeros((1, 3), dtype=tau.dtype)
    pose = xp.reshape(leader[:4], (1, 4))
    new_pose = integrate_model(
        model,
        pose,
        spec.dt,
        spec.substeps,
        spec.method,
        tau,
        zeros,
        still,
        spec.leader_params,
        xp,
    )
    world_velocity = model.world_velocity(new_pose, tau, still, xp)[0]
    return xp.concatenate([new_pose[0], world_velocity, xp.reshape(yaw_rate, (1,))])


def transition(
    spec: CoreSpec, state: CoreState, params: tuple, controls: tuple, transmit, noise: CoreNoise, xp
) -> CoreState:
    """One step of the whole system (see the module docstring for the timing).

    Args:
        spec: Static scenario structure.
        state: State at step k.
        params: One model-params object per group for this episode (with model uncertainty).
        controls: One (n_g, input_dim_g) array per group, physical units, before saturation.
        transmit: (N,) bool, followers that broadcast their message at step k.
        noise: Random draws for the network and the current.
        xp: Array namespace.

    Returns:
        The state at step k + 1.

    """
    step = state.step
    t = step * spec.dt
    new_groups, new_applied = [], []
    for group, x, p, u in zip(spec.groups, state.groups, params, controls):
        limit = xp.asarray(group.input_limit)
        applied = xp.minimum(xp.maximum(u, -limit), limit)  # clip, in fewer numpy calls
        if group.disturbance is None:
            dist = xp.zeros((group.count, group.model.disturbance_dim), dtype=x.dtype)
        else:
            dist = _rows(group.disturbance.value(t, xp), group.count, xp)
        current = _rows(state.current, group.count, xp)
        new_x = integrate_model(
            group.model,
            x,
            spec.dt,
            spec.substeps,
            spec.method,
            applied,
            dist,
            current,
            p,
            xp,
        )
        new_groups.append(new_x)
        new_applied.append(applied)

    current = state.current
    if spec.current_model is not None and hasattr(spec.current_model, "step"):
        current = spec.current_model.step(current, spec.dt, noise.current, xp)

    moved = CoreState(
        step=step + 1,
        leader=leader_step(spec, state.leader, (step + 1) * spec.dt, xp),
        groups=tuple(new_groups),
        applied=tuple(new_applied),
        channels=state.channels,
        current=current,
        last_transmit=xp.where(transmit, step + 1, state.last_transmit),
    )
    messages = xp.concatenate(
        [xp.reshape(leader_message(moved, xp), (1, MESSAGE_DIM)), group_messages(spec, moved, xp)]
    )
    leader_sends = ((step + 1) % spec.leader.transmit_period_steps) == 0
    node_transmit = xp.concatenate([xp.reshape(leader_sends, (1,)), transmit])
    channels = step_channels(spec, state.channels, step + 1, node_transmit, messages, noise, xp)
    return moved._replace(channels=channels)


def step_channels(spec: CoreSpec, states: tuple, step_index, node_transmit, messages, noise, xp):
    """Step every channel once: ``comm.channel_step``, or its equal ``ideal_channel_step``.

    Args:
        spec: Static scenario structure.
        states: One ``ChannelState`` per channel, after step ``step_index - 1``.
        step_index: Step k of the broadcast.
        node_transmit: (N + 1,) bool, nodes that broadcast (node 0 the leader).
        messages: (N + 1, 10) node messages; their first 3 columns are the node positions.
        noise: The transition's ``CoreNoise`` (its channel draws).
        xp: Array namespace.

    Returns:
        One ``ChannelState`` per channel, after step k.

    """
    return tuple(
        ideal_channel_step(ch, ch_state, step_index, node_transmit, messages, xp)
        if ch.is_ideal
        else channel_step(
            ch,
            ch_state,
            step_index,
            spec.dt,
            node_transmit,
            messages,
            messages[:, :3],
            ch_noise,
            xp,
        )
        for ch, ch_state, ch_noise in zip(spec.channels, states, noise.channels)
    )


def _rotate_to_body(vectors, psi, xp):
    """Rotate world vectors (N, ..., 3) into each agent's yaw frame; psi is (N,)."""
    c, s = xp.cos(psi), xp.sin(psi)
    extra = vectors.ndim - 2
    if extra:
        c = xp.reshape(c, (-1,) + (1,) * extra)
        s = xp.reshape(s, (-1,) + (1,) * extra)
    vx, vy, vz = vectors[..., 0], vectors[..., 1], vectors[..., 2]
    return stack_last([c * vx + s * vy, -s * vx + c * vy, vz], xp)


def base_offsets(spec: CoreSpec, t, xp):
    """(N, 3) formation offsets δ_i(t) at leader heading 0."""
    return spec.formation.offsets(t, xp.zeros(()), xp)


def formation_offsets(spec: CoreSpec, t, leader_headings, xp, base=None):
    """(N, 3) world-frame formation offsets δ_i(t) for the given (N,) (or one) leader headings.

    ``base`` may pass precomputed ``base_offsets(spec, t, xp)``.
    """
    if base is None:
        base = base_offsets(spec, t, xp)
    if not spec.formation_rotates:
        return base
    c, s = xp.cos(leader_headings), xp.sin(leader_headings)
    return stack_last(
        [c * base[:, 0] - s * base[:, 1], s * base[:, 0] + c * base[:, 1], base[:, 2]], xp
    )


class LeaderEstimate(NamedTuple):
    """Each follower's onboard estimate of the leader (from received messages only)."""

    position: Any  # (N, 3) [m]
    velocity: Any  # (N, 3) [m/s]
    heading: Any  # (N,) [rad]
    known: Any  # (N,) bool: any leader or neighbour information received


def neighbor_messages(spec: CoreSpec, state: CoreState, xp):
    """Held neighbour messages of the first channel: (payload (N,K,10), age (N,K), valid (N,K))."""
    channel = state.channels[0]
    recv = spec.neighbor_index_recv  # (N, K) receiving node ids
    send = spec.neighbor_index_send  # (N, K) sending node ids
    payload = channel.held_payload[recv, send]
    sent = channel.held_send_step[recv, send]
    valid = spec.neighbor_mask & (sent >= 0)
    age = xp.where(valid, state.step - sent, 0)
    return payload, age, valid


def leader_estimate(
    spec: CoreSpec, state: CoreState, xp, base=None, neighbors=None
) -> LeaderEstimate:
    """Estimate the leader from received messages only.

    The held leader message (extrapolated by its age) when pinned, else the a_ij-weighted mean
    of the neighbours' implied leader positions p_j + v_j·age − δ_j. ``base`` and ``neighbors``
    may pass precomputed ``base_offsets`` and ``neighbor_messages``.
    """
    channel = state.channels[0]
    lead_msg = channel.held_payload[1:, 0]  # (N, 10): what each follower holds from node 0
    lead_sent = channel.held_send_step[1:, 0]
    lead_valid = spec.pinned & (lead_sent >= 0)
    lead_age = xp.where(lead_valid, state.step - lead_sent, 0) * spec.dt
    lead_pos = lead_msg[:, :3] + lead_msg[:, 5:8] * lead_age[:, None]
    lead_psi = lead_msg[:, 4] + lead_msg[:, 9] * lead_age
    if neighbors is None:
        neighbors = neighbor_messages(spec, state, xp)
    payload, age, valid = neighbors
    t = state.step * spec.dt
    age_s = age * spec.dt
    nbr_psi = payload[..., 4]
    nbr_pos = payload[..., :3] + payload[..., 5:8] * age_s[..., None]
    nbr_offsets = formation_offsets_for(spec, t, nbr_psi, xp, base)  # (N, K, 3)
    weights = xp.where(valid, spec.neighbor_weight, 0.0)
    # One weighted sum over the slots for [implied p_L (3), v (3), sin ψ, cos ψ, 1].
    features = xp.concatenate(
        [
            nbr_pos - nbr_offsets,
            payload[..., 5:8],
            stack_last([xp.sin(nbr_psi), xp.cos(nbr_psi), xp.ones_like(nbr_psi)], xp),
        ],
        axis=-1,
    )
    sums = xp.sum(weights[..., None] * features, axis=1)  # (N, 9)
    total = sums[:, 8]
    has_nbr = total > 0
    mean = sums[:, :6] / xp.where(has_nbr, total, 1.0)[:, None]
    nbr = xp.concatenate([mean, xp.arctan2(sums[:, 6:7], sums[:, 7:8])], axis=-1)
    lead = xp.concatenate([lead_pos, lead_msg[:, 5:8], lead_psi[:, None]], axis=-1)
    chosen = xp.where(lead_valid[:, None], lead, xp.where(has_nbr[:, None], nbr, 0.0))
    position, velocity, heading = chosen[:, :3], chosen[:, 3:6], chosen[:, 6]
    return LeaderEstimate(position, velocity, heading, lead_valid | has_nbr)


def formation_offsets_for(spec: CoreSpec, t, nbr_headings, xp, base=None):
    """(N, K, 3) offsets δ_j of each agent's neighbours j, with headings (N, K)."""
    if base is None:
        base = base_offsets(spec, t, xp)
    base = xp.concatenate([base, xp.zeros((1, 3), dtype=base.dtype)])  # pad row for masked slots
    rows = base[spec.neighbor_follower_index]  # (N, K, 3)
    if not spec.formation_rotates:
        return rows
    c, s = xp.cos(nbr_headings), xp.sin(nbr_headings)
    return stack_last(
        [c * rows[..., 0] - s * rows[..., 1], s * rows[..., 0] + c * rows[..., 1], rows[..., 2]],
        xp,
    )


class Perception(NamedTuple):
    """One state as the agents perceive it, shared by the observation, step terms and views.

    Everything except ``clearance`` is onboard information: own state, held messages, and the
    obstacles within sensing range.
    """

    positions: Any  # (N, 3) follower positions [m]
    headings: Any  # (N,) follower headings ψ [rad]
    base_offsets: Any  # (N, 3) formation offsets δ_i(t) at leader heading 0 [m]
    neighbors: tuple  # held neighbour messages: payload (N, K, 10), age (N, K), valid (N, K)
    leader: LeaderEstimate
    offsets: Any  # (N, 3) world-frame δ_i(t) for the estimated leader heading [m]
    obstacle_vectors: Any  # (N, k, 3) world vectors to the closest points [m] (0 if invalid)
    obstacle_distances: Any  # (N, k) their signed distances [m] (0 if invalid)
    obstacle_valid: Any  # (N, k) bool: slot holds an obstacle within sensing range
    clearance: Any  # (N,) smallest signed distance to any obstacle [m] (inf if none)


def perceive(spec: CoreSpec, state: CoreState, xp) -> Perception:
    """Compute the :class:`Perception` of ``state``.

    The obstacle slots are ``ObstacleField.nearest`` of the follower positions with
    ``sensing.k_obstacles`` slots and ``sensing.range``; they and ``clearance`` come from one
    distance query of every follower against every obstacle.
    """
    pos = positions(spec, state, xp)
    t = state.step * spec.dt
    base = base_offsets(spec, t, xp)
    neighbors = neighbor_messages(spec, state, xp)
    est = leader_estimate(spec, state, xp, base, neighbors)
    n, k = spec.n_followers, spec.sensing.k_obstacles
    if spec.obstacles.n_obstacles == 0:
        rel, dist = xp.zeros((n, k, 3)), xp.zeros((n, k))
        valid = xp.zeros((n, k), dtype=bool)
        clearance = xp.full((n,), xp.inf)
    else:
        sd, grad = spec.obstacles.signed_distance_and_gradient(pos, xp)
        rel, dist, valid = select_nearest(sd, grad, k, spec.sensing.range, xp)
        clearance = xp.min(sd, axis=-1)
    return Perception(
        positions=pos,
        headings=headings(spec, state, xp),
        base_offsets=base,
        neighbors=neighbors,
        leader=est,
        offsets=formation_offsets(spec, t, est.heading, xp, base),
        obstacle_vectors=rel,
        obstacle_distances=dist,
        obstacle_valid=valid,
        clearance=clearance,
    )


def observe(spec: CoreSpec, state: CoreState, xp, perception: Perception | None = None):
    """(N, obs_dim) float32 observations, built from onboard information only.

    Computes every block of ``envs.layout.LAYOUT`` by name and concatenates them in that
    order, divided by ``layout.observation_scale`` and clipped to ``sensing.clip``.
    ``perception`` may pass a precomputed ``perceive(spec, state, xp)``.
    """
    if perception is None:
        perception = perceive(spec, state, xp)
    sens = spec.sensing
    pos, psi, est = perception.positions, perception.headings, perception.leader
    n_slots, k = spec.n_neighbor_slots, sens.k_obstacles
    dims = spec.layout_dims
    payload, age, valid = perception.neighbors
    error = (pos - (est.position + perception.offsets)) * spec.vertical_weight
    world = [error[:, None, :], est.velocity[:, None, :], payload[..., :3] - pos[:, None, :]]
    world.append(payload[..., 5:8])
    if k > 0 and spec.obstacles.n_obstacles > 0:
        world.append(perception.obstacle_vectors)
    body = _rotate_to_body(xp.concatenate(world, axis=1), psi, xp)  # one rotation for all
    heading_error = _wrap(psi - est.heading, xp) * est.known
    vf = valid[..., None]
    nbr = xp.concatenate(
        [
            body[:, 2 : 2 + n_slots] * vf,
            body[:, 2 + n_slots : 2 + 2 * n_slots] * vf,
            age[..., None] * vf,
            vf * 1.0,
        ],
        axis=-1,
    )
    blocks = {
        "vehicle_type": spec.model_onehot,
        "formation_error": body[:, 0] * est.known[:, None],
        "heading_error": stack_last([xp.sin(heading_error), xp.cos(heading_error)], xp),
        "own_velocity": body_velocities(spec, state, xp),
        "leader_velocity": body[:, 1],
        "leader_known": est.known[:, None] * 1.0,
        "neighbors": xp.reshape(nbr, (spec.n_followers, -1)),
    }
    if k > 0 and spec.obstacles.n_obstacles == 0:
        blocks["obstacles"] = xp.zeros((spec.n_followers, BLOCKS["obstacles"].size(dims)))
    elif k > 0:
        mf = perception.obstacle_valid[..., None]
        obs_feat = xp.concatenate(
            [
                body[:, 2 + 2 * n_slots :] * mf,
                perception.obstacle_distances[..., None] * mf,
                mf * 1.0,
            ],
            axis=-1,
        )
        blocks["obstacles"] = xp.reshape(obs_feat, (spec.n_followers, -1))
    since = state.step - state.last_transmit
    blocks["steps_since_transmit"] = xp.reshape(xp.minimum(since, 10**6), (-1, 1))
    parts = [blocks[b.name] for b in LAYOUT if b.name in blocks]  # k = 0: no obstacle block
    obs = xp.concatenate([xp.asarray(p, dtype=pos.dtype) for p in parts], axis=-1)
    scale = observation_scale(dims, sens)
    obs = obs / xp.asarray(scale, dtype=pos.dtype)
    return xp.minimum(xp.maximum(obs, -sens.clip), sens.clip).astype(xp.float32)


class StepTerms(NamedTuple):
    """Per-agent quantities of the current state used for rewards, metrics and episode end."""

    positions: Any  # (N, 3) follower positions [m]
    formation_error: Any  # (N,) true ‖p_i − (p_L + δ_i)‖ [m] (horizontal for surface vessels)
    obstacle_clearance: Any  # (N,) min signed distance to any obstacle [m] (inf if none)
    vehicle_distance: Any  # (N,) min distance to any other vehicle [m] (inf if alone)
    collided: Any  # (N,) bool


def step_terms(
    spec: CoreSpec, state: CoreState, xp, perception: Perception | None = None
) -> StepTerms:
    """Compute the true (privileged) per-agent terms of ``state`` for reward and metrics.

    ``perception`` may pass a precomputed ``perceive(spec, state, xp)`` (its positions,
    clearance and base offsets are reused).
    """
    t = state.step * spec.dt
    if perception is None:
        pos = positions(spec, state, xp)
        base = base_offsets(spec, t, xp)
        if spec.obstacles.n_obstacles > 0:
            clearance = xp.min(spec.obstacles.signed_distance(pos, xp), axis=-1)
        else:
            clearance = xp.full((spec.n_followers,), xp.inf)
    else:
        pos, base, clearance = perception.positions, perception.base_offsets, perception.clearance
    desired = state.leader[:3] + formation_offsets(spec, t, state.leader[3], xp, base)
    error = xp.sqrt(xp.sum(((pos - desired) * spec.vertical_weight) ** 2, axis=-1))
    if spec.leader_kind == "vehicle":
        others = xp.concatenate([pos, xp.reshape(state.leader[:3], (1, 3))])
    else:
        others = pos
    diff = pos[:, None, :] - others[None, :, :]
    dist = xp.sqrt(xp.sum(diff**2, axis=-1) + 0.0)
    self_mask = spec.self_mask_with_leader if spec.leader_kind == "vehicle" else spec.self_mask
    dist = xp.where(self_mask, xp.inf, dist)
    vehicle_distance = (
        xp.min(dist, axis=-1) if others.shape[0] > 1 else xp.full((spec.n_followers,), xp.inf)
    )
    collided = (clearance < spec.vehicle_radius) | (vehicle_distance < spec.collision_radius)
    return StepTerms(pos, error, clearance, vehicle_distance, collided)


def reward_components(spec: CoreSpec, terms: StepTerms, applied: tuple, transmit, xp) -> dict:
    """Named per-agent reward terms (each ≤ 0, already weighted), arrays of shape (N,)."""
    w = spec.reward
    formation = -w.formation * xp.minimum(terms.formation_error, w.formation_cap)
    proximity = (w.obstacle_margin - terms.obstacle_clearance) / w.obstacle_margin
    proximity = xp.minimum(xp.maximum(proximity, 0.0), 1.0)  # clip to [0, 1]
    obstacle = -w.obstacle * proximity if w.obstacle_margin > 0 else formation * 0.0
    collision = -w.collision * terms.collided
    comm = -(w.comm + spec.cost_per_transmission) * transmit
    efforts = [
        xp.sum((a / xp.asarray(g.input_limit)) ** 2, axis=-1) / a.shape[-1]  # mean, cheaper
        for g, a in zip(spec.groups, applied)
    ]
    effort = -w.effort * xp.concatenate(efforts)
    return {
        "formation": formation,
        "obstacle": obstacle,
        "collision": collision * 1.0,
        "comm": comm * 1.0,
        "effort": effort,
    }


def total_reward(spec: CoreSpec, components: dict, xp):
    """(N,) reward: (1 − β)·Σ own terms + β·(team mean of Σ terms), β = reward.team_share."""
    own = sum(components.values())
    share = spec.reward.team_share
    if share == 0:
        return own
    return (1.0 - share) * own + share * xp.mean(own)


def jitter_initial_positions(spec: CoreSpec, group_states: tuple, unit_draws: tuple, xp=np):
    """Add ``initial_position_jitter · draw`` to each follower's initial x, y (and z).

    Args:
        spec: Core spec; ``spec.scenario.initial_position_jitter`` is the half-width [m].
        group_states: Per group, ``(count, state_dim)`` initial states.
        unit_draws: Per group, ``(count, len(group.position_index))`` draws uniform on [−1, 1].
        xp: Array namespace.

    Returns:
        The perturbed group states (new arrays; the inputs are not modified).

    """
    jitter = spec.scenario.initial_position_jitter
    out = []
    for group, state, draw in zip(spec.groups, group_states, unit_draws):
        select = np.zeros((len(group.position_index), group.model.state_dim))
        select[np.arange(len(group.position_index)), group.position_index] = 1.0
        out.append(xp.asarray(state) + jitter * (xp.asarray(draw) @ xp.asarray(select)))
    return tuple(out)


def initial_state(
    spec: CoreSpec, group_states: tuple, current, noise: CoreNoise, xp=np
) -> CoreState:
    """Build the state at step 0: initial vehicle states and the leader's first broadcast.

    The leader transmits at step 0 (as at every multiple of its period); followers have not
    transmitted yet. ``noise`` drives that first channel step (delays and losses apply).
    """
    state = CoreState(
        step=0,
        leader=xp.asarray(spec.initial_leader),
        groups=tuple(xp.asarray(x) for x in group_states),
        applied=tuple(xp.zeros((g.count, g.model.input_dim)) for g in spec.groups),
        channels=tuple(
            init_channel_state(ch, spec.n_followers + 1, xp, dt=spec.dt) for ch in spec.channels
        ),
        current=xp.asarray(current, dtype=float),
        last_transmit=xp.full((spec.n_followers,), NEVER),
    )
    messages = xp.concatenate(
        [xp.reshape(leader_message(state, xp), (1, MESSAGE_DIM)), group_messages(spec, state, xp)]
    )
    node_transmit = xp.concatenate(
        [xp.ones((1,), dtype=bool), xp.zeros((spec.n_followers,), dtype=bool)]
    )
    return state._replace(
        channels=step_channels(spec, state.channels, 0, node_transmit, messages, noise, xp)
    )


__all__ = [
    "MESSAGE_DIM",
    "ChannelNoise",
    "CoreNoise",
    "CoreState",
    "LeaderEstimate",
    "Perception",
    "StepTerms",
    "initial_state",
    "jitter_initial_positions",
    "leader_estimate",
    "observe",
    "perceive",
    "reward_components",
    "step_channels",
    "step_terms",
    "transition",
]
