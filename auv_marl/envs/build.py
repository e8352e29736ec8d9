"""Turn a validated :class:`~auv_marl.scenario.Scenario` into the static :class:`CoreSpec`.

The CoreSpec holds every object and index table the pure core needs (models, parameters,
reference, formation, obstacles, channels, neighbour tables), built once per env. It is
immutable and contains only numpy arrays and frozen objects, so the JAX core can close over it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from auv_marl.comm import ChannelSpec, make_channels
from auv_marl.config import ConfigError
from auv_marl.dynamics import get_model
from auv_marl.envs import layout
from auv_marl.envs.layout import LayoutDims, vehicle_types
from auv_marl.scenario import LeaderSpec, RewardWeights, Scenario, SensingSpec
from auv_marl.world import (
    LengthAzimuthFormation,
    ObstacleField,
    make_current,
    make_disturbance,
    make_formation,
    make_obstacles,
    make_reference,
)

MESSAGE_DIM = 10


@dataclass(frozen=True, eq=False)
class GroupSpec:
    """One vehicle group of the team, resolved."""

    model: Any  # dynamics.VehicleModel
    params_nominal: Any  # nominal parameters (what controllers may know)
    count: int
    start: int  # index of the group's first follower in agent order
    agent_names: tuple[str, ...]
    input_limit: np.ndarray  # (input_dim,) symmetric saturation bound
    pose5_index: tuple
    position_index: tuple[int, ...]  # state indices of x, y (and z where the model has it)
    disturbance: Any  # world.ocean disturbance or None
    uncertainty: float
    initial_states: np.ndarray | None  # (count, state_dim) or None
    initial_low: np.ndarray | None  # (eta_dim,)
    initial_high: np.ndarray | None
    initial_velocity: np.ndarray  # (state_dim - eta_dim,)


@dataclass(frozen=True, eq=False)
class CoreSpec:
    """Static structure of one scenario for the pure core (see ``core.py``)."""

    scenario: Scenario
    dt: float
    substeps: int
    method: str
    groups: tuple[GroupSpec, ...]
    n_followers: int
    agent_names: tuple[str, ...]
    leader: LeaderSpec
    leader_kind: str
    leader_model: Any
    leader_params: Any
    initial_leader: np.ndarray  # (8,)
    reference: Any
    formation: Any
    formation_rotates: bool
    obstacles: ObstacleField
    current_model: Any
    initial_current: np.ndarray  # (3,)
    channels: tuple[ChannelSpec, ...]
    cost_per_transmission: float
    pinned: np.ndarray  # (N,) bool: follower listens to the leader on channel 0
    neighbor_index_recv: np.ndarray  # (N, K) receiving node id (i + 1)
    neighbor_index_send: np.ndarray  # (N, K) sending node id (0 for padding)
    neighbor_follower_index: np.ndarray  # (N, K) follower index of the neighbour (N = pad)
    neighbor_mask: np.ndarray  # (N, K) bool
    neighbor_weight: np.ndarray  # (N, K) a_ij
    model_onehot: np.ndarray  # (N, T): one column per entry of ``vehicle_types``
    vertical_weight: np.ndarray  # (N, 3): [1, 1, 0] for surface vessels (z is not theirs to track)
    self_mask: np.ndarray  # (N, N) bool
    self_mask_with_leader: np.ndarray  # (N, N + 1) bool
    sensing: SensingSpec
    reward: RewardWeights
    vehicle_radius: float
    collision_radius: float
    max_input_dim: int
    # Every follower holds a leader message in every state reached from initial_state: channel
    # 0 is ideal and links every follower to the leader, who broadcasts at step 0.

    @property
    def n_neighbor_slots(self) -> int:
        """K: neighbour slots per agent in the observation."""
        return self.neighbor_mask.shape[1]

    @property
    def vehicle_types(self) -> tuple[str, ...]:
        """Model names of the one-hot columns (``envs.layout.vehicle_types`` of the team)."""
        return vehicle_types(g.model.name for g in self.groups)

    @property
    def layout_dims(self) -> LayoutDims:
        """The sizes of this scenario's observation layout (see ``envs.layout``)."""
        return LayoutDims(
            self.model_onehot.shape[1], self.n_neighbor_slots, self.sensing.k_obstacles
        )

    @property
    def obs_dim(self) -> int:
        """Length of one agent's observation vector (``envs.layout.obs_dim``)."""
        return layout.obs_dim(self.layout_dims)


def _params_for(model: Any, preset: str | None, overrides: dict, where: str) -> Any:
    params = model.default_params(preset)
    if overrides:
        valid = {f.name for f in dataclasses.fields(params)}
        for key in overrides:
            if key not in valid:
                raise ConfigError(
                    f"{where}.params.{key}: unknown parameter of {type(params).__name__} "
                    f"(valid: {', '.join(sorted(valid))})"
                )
        try:
            params = dataclasses.replace(params, **overrides)
        except ValueError as error:
            raise ConfigError(f"{where}.params: {error}") from error
    return params


def build_core_spec(scenario: Scenario) -> CoreSpec:
    """Resolve every sub-spec of ``scenario`` into the static core structure.

    Raises:
        ConfigError: Naming the key of any invalid sub-specification.

    """
    n = scenario.n_followers
    names = scenario.agent_names
    groups, start = [], 0
    for gi, gspec in enumerate(scenario.team):
        where = f"team[{gi}]"
        try:
            model = get_model(gspec.model)
        except ValueError as error:
            raise ConfigError(f"{where}.model: {error}") from error
        params = _params_for(model, gspec.preset, gspec.params, where)
        init = None
        if gspec.initial_states is not None:
            rows = np.asarray(gspec.initial_states, float)
            if rows.shape[1] == model.eta_dim and model.eta_dim != model.state_dim:
                velocity = np.asarray(
                    gspec.initial_velocity or [0.0] * (model.state_dim - model.eta_dim), float
                )
                rows = np.concatenate(
                    [rows, np.broadcast_to(velocity, (len(rows), len(velocity)))], axis=1
                )
            if rows.shape[1] != model.state_dim:
                raise ConfigError(
                    f"{where}.initial_states: rows have {rows.shape[1]} values, expected "
                    f"{model.eta_dim} (pose) or {model.state_dim} (full state) for {model.name}"
                )
            init = rows
        low = high = None
        if gspec.initial_low is not None:
            low, high = np.asarray(gspec.initial_low, float), np.asarray(gspec.initial_high, float)
            for key, arr in (("initial_low", low), ("initial_high", high)):
                if arr.shape != (model.eta_dim,):
                    raise ConfigError(
                        f"{where}.{key}: expected {model.eta_dim} values (pose of {model.name}), "
                        f"got {arr.shape[0]}"
                    )
            if np.any(low > high):
                raise ConfigError(f"{where}: initial_low must be <= initial_high")
        velocity = np.asarray(
            gspec.initial_velocity or [0.0] * (model.state_dim - model.eta_dim), float
        )
        if velocity.shape != (model.state_dim - model.eta_dim,):
            raise ConfigError(
                f"{where}.initial_velocity: expected {model.state_dim - model.eta_dim} values"
            )
        disturbance = None
        if gspec.disturbance is not None:
            try:
                disturbance = make_disturbance(gspec.disturbance)
            except ValueError as error:
                raise ConfigError(f"{where}.disturbance: {error}") from error
            dim = np.asarray(disturbance.value(0.0, np)).shape
            if dim != (model.disturbance_dim,):
                raise ConfigError(
                    f"{where}.disturbance: has {dim[0]} components, {model.name} expects "
                    f"{model.disturbance_dim}"
                )
        groups.append(
            GroupSpec(
                model=model,
                params_nominal=params,
                count=gspec.count,
                start=start,
                agent_names=names[start : start + gspec.count],
                input_limit=np.asarray(model.input_limit(params), float),
                pose5_index=model.pose_index,
                position_index=model.position_index,
                disturbance=disturbance,
                uncertainty=gspec.uncertainty,
                initial_states=init,
                initial_low=low,
                initial_high=high,
                initial_velocity=velocity,
            )
        )
        start += gspec.count

    try:
        reference = make_reference(scenario.leader.reference)
    except ValueError as error:
        raise ConfigError(f"leader.reference: {error}") from error
    leader_model = get_model("kinematic_auv")
    leader_params = dataclasses.replace(
        leader_model.default_params(None),
        max_linear_speed=scenario.leader.max_speed,
        max_yaw_rate=scenario.leader.max_yaw_rate,
    )
    ref0 = reference.sample(0.0, np)
    if scenario.leader.kind == "vehicle":
        pose = np.asarray(scenario.leader.initial_pose, float)
        initial_leader = np.concatenate([pose, np.zeros(4)])
    else:
        initial_leader = np.concatenate(
            [
                np.asarray(ref0.position, float),
                [float(ref0.heading)],
                np.asarray(ref0.velocity, float),
                [float(ref0.yaw_rate)],
            ]
        )

    try:
        formation = make_formation(scenario.formation, n)
    except ValueError as error:
        raise ConfigError(f"formation: {error}") from error
    rotates = (
        isinstance(formation, LengthAzimuthFormation)
        or getattr(formation, "frame", "world") == "leader"
    )

    try:
        obstacles = make_obstacles(list(scenario.obstacles))
    except ValueError as error:
        raise ConfigError(f"obstacles: {error}") from error

    current_model, current0 = None, np.zeros(3)
    if scenario.ocean.current is not None:
        try:
            current_model = make_current(scenario.ocean.current)
        except ValueError as error:
            raise ConfigError(f"ocean.current: {error}") from error
        current0 = np.asarray(
            getattr(current_model, "velocity", getattr(current_model, "mean", np.zeros(3))), float
        )

    channels = make_channels(scenario.comm, n, scenario.dt, MESSAGE_DIM)

    graph0 = channels[0].graph
    in_nbrs = [tuple(j for j in graph0.in_neighbors(i + 1) if j != 0) for i in range(n)]
    k_slots = max(1, max(len(x) for x in in_nbrs))
    recv = np.tile(np.arange(1, n + 1)[:, None], (1, k_slots))
    send = np.zeros((n, k_slots), dtype=int)
    fidx = np.full((n, k_slots), n, dtype=int)
    mask = np.zeros((n, k_slots), dtype=bool)
    weight = np.zeros((n, k_slots))
    for i, nbrs in enumerate(in_nbrs):
        for slot, j in enumerate(nbrs):
            send[i, slot], fidx[i, slot], mask[i, slot] = j, j - 1, True
            weight[i, slot] = graph0.adjacency[i, j - 1]
    types = vehicle_types(g.model.name for g in groups)
    onehot = np.zeros((n, len(types)))
    for g in groups:
        onehot[g.start : g.start + g.count, types.index(g.model.name)] = 1.0
    vertical = np.ones((n, 3))
    for g in groups:
        if not g.model.has_depth:
            vertical[g.start : g.start + g.count, 2] = 0.0
    self_mask = np.eye(n, dtype=bool)
    with_leader = np.concatenate([self_mask, np.zeros((n, 1), dtype=bool)], axis=1)

    return CoreSpec(
        scenario=scenario,
        dt=scenario.dt,
        substeps=scenario.integrator.substeps,
        method=scenario.integrator.method,
        groups=tuple(groups),
        n_followers=n,
        agent_names=names,
        leader=scenario.leader,
        leader_kind=scenario.leader.kind,
        leader_model=leader_model,
        leader_params=leader_params,
        initial_leader=initial_leader,
        reference=reference,
        formation=formation,
        formation_rotates=bool(rotates),
        obstacles=obstacles,
        current_model=current_model,
        initial_current=current0,
        channels=channels,
        cost_per_transmission=float(sum(c.cost_per_transmission for c in channels)),
        pinned=graph0.pinning > 0,
        neighbor_index_recv=recv,
        neighbor_index_send=send,
        neighbor_follower_index=fidx,
        neighbor_mask=mask,
        neighbor_weight=weight,
        model_onehot=onehot,
        vertical_weight=vertical,
        self_mask=self_mask,
        self_mask_with_leader=with_leader,
        sensing=scenario.sensing,
        reward=scenario.reward,
        vehicle_radius=scenario.vehicle_radius,
        collision_radius=scenario.collision_radius,
        max_input_dim=max(g.model.input_dim for g in groups),
    )
