"""Turn a validated :class:`~auv_marl.scenario.Scenario` into the static :class:`CoreSpec`.

The CoreSpec holds every object and index table the pure core needs (models, parameters,
reference, formation, obstacles, channels, neighbour tables), built once per env. It is
immutable and contains only numpy arrays and frozen objects, so the JAX core can close over it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from auv_marl.comm import (
    AcousticDelay,
    BernoulliLoss,
    ChannelSpec,
    FixedDelay,
    GilbertElliottLoss,
    Graph,
    NoDelay,
    NoLoss,
    RandomDelay,
    TimeVaryingDelay,
)
from auv_marl.config import ConfigError
from auv_marl.dynamics import get_model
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

MODEL_ORDER = ("kinematic_auv", "double_integrator_auv", "auv5", "auv5_full", "usv3")
"""Vehicle models in the order of the observation's one-hot type block."""

# Which state index holds each of [x, y, z, θ, ψ] (None: identically zero for this model).
POSE5_INDEX = {
    "kinematic_auv": (0, 1, 2, None, 3),
    "double_integrator_auv": (0, 1, 2, 3, 4),
    "auv5": (0, 1, 2, 3, 4),
    "auv5_full": (0, 1, 2, 3, 4),
    "usv3": (0, 1, None, None, 2),
}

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
    model_onehot: np.ndarray  # (N, len(MODEL_ORDER))
    vertical_weight: np.ndarray  # (N, 3): [1, 1, 0] for surface vessels (z is not theirs to track)
    self_mask: np.ndarray  # (N, N) bool
    self_mask_with_leader: np.ndarray  # (N, N + 1) bool
    sensing: SensingSpec
    reward: RewardWeights
    vehicle_radius: float
    collision_radius: float
    max_input_dim: int
    static_base_offsets: np.ndarray | None = None  # (N, 3) heading-0 offsets if time-invariant
    # Every follower holds a leader message in every state reached from initial_state: channel
    # 0 is ideal and links every follower to the leader, who broadcasts at step 0.
    leader_always_held: bool = False

    @property
    def n_neighbor_slots(self) -> int:
        """K: neighbour slots per agent in the observation."""
        return self.neighbor_mask.shape[1]

    @property
    def obs_dim(self) -> int:
        """Length of one agent's observation vector."""
        from auv_marl.envs.core import NEIGHBOR_FEATURES, OBSTACLE_FEATURES

        return (
            len(MODEL_ORDER)
            + 3
            + 2
            + 5
            + 3
            + 1
            + self.n_neighbor_slots * NEIGHBOR_FEATURES
            + self.sensing.k_obstacles * OBSTACLE_FEATURES
            + 1
        )


def _construct(registry: dict[str, type], spec: dict, what: str) -> Any:
    """Instantiate ``registry[spec['type']]`` with the remaining keys, naming bad keys."""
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


DELAYS = {
    "none": NoDelay,
    "fixed": FixedDelay,
    "time_varying": TimeVaryingDelay,
    "random": RandomDelay,
    "acoustic": AcousticDelay,
}
LOSSES = {"none": NoLoss, "bernoulli": BernoulliLoss, "gilbert_elliott": GilbertElliottLoss}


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
                pose5_index=POSE5_INDEX[model.name],
                position_index=tuple(i for i in POSE5_INDEX[model.name][:3] if i is not None),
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

    channels = []
    for ci, cconf in enumerate(scenario.comm.channels):
        where = f"comm.channels[{ci}]"
        graph = make_graph(cconf.graph, n, f"{where}.graph")
        delay = _construct(DELAYS, cconf.delay, f"{where}.delay")
        loss = _construct(LOSSES, cconf.loss, f"{where}.loss")
        try:
            channel = ChannelSpec(
                name=cconf.name,
                graph=graph,
                payload_dim=MESSAGE_DIM,
                delay=delay,
                loss=loss,
                range_limit=math.inf if cconf.range_limit is None else cconf.range_limit,
                max_age_steps=cconf.max_age_steps,
                cost_per_transmission=cconf.cost_per_transmission,
            )
            channel.buffer_slots(scenario.dt)
        except ValueError as error:
            raise ConfigError(f"{where}: {error}") from error
        channels.append(channel)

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
    onehot = np.zeros((n, len(MODEL_ORDER)))
    for g in groups:
        onehot[g.start : g.start + g.count, MODEL_ORDER.index(g.model.name)] = 1.0
    vertical = np.ones((n, 3))
    for g in groups:
        if POSE5_INDEX[g.model.name][2] is None:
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
        channels=tuple(channels),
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
        static_base_offsets=(
            np.asarray(formation.offsets(0.0, np.zeros(()), np))
            if getattr(formation, "time_invariant", False)
            else None
        ),
        leader_always_held=bool(
            channels[0].is_ideal
            and np.all(graph0.pinning > 0)
            and np.all(channels[0].receive[1:, 0])
        ),
    )
