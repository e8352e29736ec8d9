"""Scenario configuration: frozen, validated dataclasses loaded from YAML.

A :class:`Scenario` says everything an episode needs: the leader and its reference, the team
(grouped by vehicle model), the formation, obstacles, ocean, the acoustic network, sensing,
reward weights and episode length. Bundled scenarios live in ``auv_marl/configs/scenarios``
(``configs/`` at the repository root links there); ``load_scenario`` accepts a bundled name,
a path or a ``Scenario``.

Sub-specifications that belong to another layer (``leader.reference``, ``formation``,
``obstacles``, ``ocean.current``, a group's ``disturbance``, a channel's ``graph``/``delay``/
``loss``) stay plain mappings here and are validated by that layer's builder when the
scenario is loaded, so every error still names the file and key. The ``baseline:`` section is
validated against the controllers' parameter sets (:mod:`auv_marl.baseline_params`).

Overrides (:func:`load_scenario`, :func:`parse_override`) replace a top-level field
(``max_steps=200``) or one value at a key path with list indices
(``comm.channels[0].loss.p``, ``team[0].count``, ``baseline.T_c``).
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auv_marl.baseline_params import BaselineParams, known_baseline_keys
from auv_marl.config import ConfigError, from_mapping, load_yaml, parse_yaml
from auv_marl.dynamics import MODELS

SCENARIO_DIR = Path(__file__).parent / "configs" / "scenarios"

@dataclass(frozen=True)
class IntegratorSpec:
    """Numerical integration of the continuous-time vehicle models."""

    method: str = "rk4"  # "rk4" or "euler"
    substeps: int = 1  # integration substeps per env step

    def __post_init__(self) -> None:
        if self.method not in ("rk4", "euler"):
            raise ValueError(f"integrator.method: expected 'rk4' or 'euler', got {self.method!r}")
        if self.substeps < 1:
            raise ValueError(f"integrator.substeps: expected >= 1, got {self.substeps}")


@dataclass(frozen=True)
class VehicleGroupSpec:
    """A group of followers sharing one vehicle model.

    Initial states come from ``initial_states`` (one row per vehicle: the pose only, or the full
    state) or are drawn uniformly per episode from ``[initial_low, initial_high]`` (pose only;
    velocities start at ``initial_velocity`` or zero).
    """

    model: str
    count: int
    prefix: str = ""  # agent-name prefix ("" → "auv"/"usv" by model)
    preset: str | None = None  # named parameter preset of the model
    params: dict = field(default_factory=dict)  # overrides of preset parameters
    uncertainty: float = 0.0  # multiplicative model uncertainty fraction, resampled per episode
    initial_states: tuple[tuple[float, ...], ...] | None = None
    initial_low: tuple[float, ...] | None = None
    initial_high: tuple[float, ...] | None = None
    initial_velocity: tuple[float, ...] | None = None
    disturbance: dict | None = None  # ocean.make_disturbance spec (generalized, body frame)

    def __post_init__(self) -> None:
        if self.count < 1:
            raise ValueError(f"count: expected >= 1, got {self.count}")
        if not 0.0 <= self.uncertainty < 1.0:
            raise ValueError(f"uncertainty: expected in [0, 1), got {self.uncertainty}")
        if self.initial_states is not None and len(self.initial_states) != self.count:
            raise ValueError(
                f"initial_states: expected {self.count} rows (count), "
                f"got {len(self.initial_states)}"
            )
        if self.initial_states is None and (self.initial_low is None or self.initial_high is None):
            raise ValueError("give initial_states, or both initial_low and initial_high")

    @property
    def agent_prefix(self) -> str:
        """Agent-name prefix for this group (default: the vehicle model's ``prefix``)."""
        if self.prefix:
            return self.prefix
        return MODELS[self.model].prefix if self.model in MODELS else "agent"


@dataclass(frozen=True)
class LeaderSpec:
    """The formation leader: a virtual point on the reference, or a scripted kinematic AUV.

    A ``vehicle`` leader is a kinematic AUV ([EMPC]) starting at ``initial_pose``
    ``[x, y, z, ψ]`` and steered onto the reference by a saturated proportional law with
    feed-forward (speed bound ``max_speed`` per axis, yaw-rate bound ``max_yaw_rate``).
    """

    reference: dict
    kind: str = "virtual"  # "virtual" or "vehicle"
    initial_pose: tuple[float, float, float, float] | None = None
    gain: float = 1.0  # [1/s] position gain of the scripted leader
    max_speed: float = 2.0  # [m/s]
    max_yaw_rate: float = 1.0  # [rad/s]
    transmit_period_steps: int = 1  # the leader broadcasts every this many steps

    def __post_init__(self) -> None:
        if self.kind not in ("virtual", "vehicle"):
            raise ValueError(f"kind: expected 'virtual' or 'vehicle', got {self.kind!r}")
        if self.kind == "vehicle" and self.initial_pose is None:
            raise ValueError("initial_pose: required for a 'vehicle' leader")
        if self.transmit_period_steps < 1:
            raise ValueError(
                f"transmit_period_steps: expected >= 1, got {self.transmit_period_steps}"
            )
        for name in ("gain", "max_speed", "max_yaw_rate"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: expected a finite number > 0, got {value}")


@dataclass(frozen=True)
class ChannelConfig:
    """One broadcast channel of the acoustic network (see ``auv_marl.comm``)."""

    name: str = "state"
    graph: dict = field(default_factory=lambda: {"type": "complete"})
    delay: dict = field(default_factory=lambda: {"type": "none"})
    loss: dict = field(default_factory=lambda: {"type": "none"})
    range_limit: float | None = None  # [m]; None = unlimited
    max_age_steps: int | None = None  # messages delayed longer count as lost
    cost_per_transmission: float = 0.0


@dataclass(frozen=True)
class CommSpec:
    """The acoustic network: one or more channels (e.g. separate position and velocity)."""

    channels: tuple[ChannelConfig, ...] = (ChannelConfig(),)

    def __post_init__(self) -> None:
        if not self.channels:
            raise ValueError("channels: at least one channel is required")
        names = [c.name for c in self.channels]
        if len(set(names)) != len(names):
            raise ValueError(f"channels: names must be unique, got {names}")


@dataclass(frozen=True)
class SensingSpec:
    """Onboard sensing and observation scaling."""

    range: float = 30.0  # [m] obstacle sensing range ([EMPC]: only obstacles within h count)
    k_obstacles: int = 3  # obstacle slots in the observation
    position_scale: float = 10.0  # [m] divides positions in the observation
    velocity_scale: float = 2.0  # [m/s] divides velocities in the observation
    age_scale: float = 50.0  # [steps] divides message ages in the observation
    clip: float = 10.0  # observation components are clipped to [-clip, clip]

    def __post_init__(self) -> None:
        for name in ("range", "position_scale", "velocity_scale", "age_scale", "clip"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: expected > 0, got {getattr(self, name)}")
        if self.k_obstacles < 0:
            raise ValueError(f"k_obstacles: expected >= 0, got {self.k_obstacles}")


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the named reward terms (each term is ≤ 0; see FormationEnv)."""

    formation: float = 1.0
    obstacle: float = 1.0
    collision: float = 10.0
    comm: float = 0.05
    effort: float = 0.01
    formation_cap: float = 20.0  # [m] formation error is capped here in the reward
    obstacle_margin: float = 2.0  # [m] proximity penalty starts at this clearance
    team_share: float = 0.0  # reward = (1 − β)·own terms + β·team mean of the terms

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{f.name}: expected a finite number >= 0, got {value}")
        if self.team_share > 1:
            raise ValueError(f"team_share: expected in [0, 1], got {self.team_share}")


@dataclass(frozen=True)
class OceanSpec:
    """Ocean current (world frame); per-vehicle disturbances are set per group."""

    current: dict | None = None  # ocean.make_current spec; None = still water


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario."""

    name: str
    leader: LeaderSpec
    team: tuple[VehicleGroupSpec, ...]
    formation: dict
    dt: float = 0.1  # [s] env step
    max_steps: int = 500
    description: str = ""
    paper: str = ""  # work reproduced (docs/references.md), e.g. "[EMPC] scenario A"
    seed: int = 0  # default seed for the CLI
    integrator: IntegratorSpec = IntegratorSpec()
    obstacles: tuple[dict, ...] = ()
    comm: CommSpec = CommSpec()
    sensing: SensingSpec = SensingSpec()
    reward: RewardWeights = RewardWeights()
    ocean: OceanSpec = OceanSpec()
    collision_radius: float = 1.0  # [m] R_o: inter-vehicle distances below it are collisions
    vehicle_radius: float = 0.5  # [m] obstacle signed distances below it are collisions
    terminate_on_collision: bool = True
    # [m] half-width of a uniform per-episode perturbation of every follower's initial
    # position (x, y and, where the model has it, z), drawn from the episode seed after the
    # model-uncertainty, initial-state and current draws (those stay the seed's; the channel
    # noise drawn after it differs); 0 leaves episodes untouched. Closed-loop claims are
    # measured as rates over starts perturbed this way (1e-6 m swamps last-bit rounding).
    initial_position_jitter: float = 0.0
    # the controllers' settings (baseline_params; a plain mapping given here is validated)
    baseline: BaselineParams = BaselineParams()

    def __post_init__(self) -> None:
        if not isinstance(self.baseline, BaselineParams):
            object.__setattr__(self, "baseline",
                               BaselineParams.from_config_mapping(self.baseline, "baseline"))
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise ValueError(f"dt: expected a finite number > 0, got {self.dt}")
        if self.max_steps < 1:
            raise ValueError(f"max_steps: expected >= 1, got {self.max_steps}")
        if self.seed < 0:
            raise ValueError(f"seed: expected an integer >= 0, got {self.seed}")
        if self.n_followers > MAX_FOLLOWERS:
            raise ValueError(
                f"team: {self.n_followers} followers, more than the {MAX_FOLLOWERS} supported "
                "(the channels hold (N + 1)² links per step)"
            )
        if not self.team:
            raise ValueError("team: at least one vehicle group is required")
        for name in ("collision_radius", "vehicle_radius"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}: expected a finite number >= 0, got {value}")
        jitter = self.initial_position_jitter
        if not (math.isfinite(jitter) and jitter >= 0):
            raise ValueError(
                f"initial_position_jitter: expected a finite number >= 0, got {jitter}"
            )

    @property
    def n_followers(self) -> int:
        """Total number of followers (agents)."""
        return sum(g.count for g in self.team)

    @property
    def agent_names(self) -> tuple[str, ...]:
        """Agent names in node order: ``{prefix}_{k}`` with k = 1..N over all groups."""
        names, k = [], 1
        for group in self.team:
            for _ in range(group.count):
                names.append(f"{group.agent_prefix}_{k}")
                k += 1
        return tuple(names)


MAX_FOLLOWERS = 1024

ENV_VERSION = 0  # version of the env ids (``auv_marl/<CamelCaseName>-v0``)


def scenario_env_id(name: str) -> str:
    """Return the versioned id of a bundled scenario, e.g. ``auv_marl/EmpcObstacles-v0``."""
    camel = "".join(part.capitalize() for part in name.split("_"))
    return f"auv_marl/{camel}-v{ENV_VERSION}"


def list_scenarios() -> list[str]:
    """Names of the bundled scenarios, sorted."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def _resolve_path(name_or_path: str | Path) -> Path:
    if not isinstance(name_or_path, (str, Path)):
        raise ConfigError(
            f"scenario: expected a bundled name, a .yaml path or a Scenario, got "
            f"{type(name_or_path).__name__} {name_or_path!r:.60}"
        )
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") and path.exists():
        return path
    bundled = SCENARIO_DIR / f"{name_or_path}.yaml"
    if bundled.exists():
        return bundled
    raise ConfigError(
        f"scenario {str(name_or_path)!r}: no such file, and not a bundled scenario "
        f"(bundled: {', '.join(list_scenarios())})"
    )


def scenario_from_mapping(data: Any, source: str = "<mapping>") -> Scenario:
    """Build and fully validate a scenario from a mapping; errors are prefixed by ``source``."""
    try:
        scenario = from_mapping(Scenario, data, "")
    except ConfigError as error:
        raise ConfigError(f"{source}: {error}") from error
    validate_scenario(scenario, source)
    return scenario


def validate_scenario(scenario: Scenario, source: str = "<scenario>") -> None:
    """Run every layer's builder on the scenario so that bad sub-specs fail at load time."""
    from auv_marl.envs.build import build_core_spec

    try:
        build_core_spec(scenario)
    except ConfigError as error:
        raise ConfigError(f"{source}: {error}") from error
    except (ValueError, KeyError, TypeError) as error:
        raise ConfigError(f"{source}: {error}") from error


def load_scenario(name_or_path: str | Path | Scenario, **overrides: Any) -> Scenario:
    """Load a bundled scenario by name, a YAML file by path, or pass a Scenario through.

    Args:
        name_or_path: Bundled scenario name (see :func:`list_scenarios`), a ``.yaml`` path, or a
            :class:`Scenario`.
        **overrides: Applied in order. A top-level field replaces it whole (``max_steps=200``,
            ``sensing={"range": 5.0}``); a key path with list indices replaces one value and
            keeps the rest (``**{"comm.channels[0].loss.p": 0.2}``, ``**{"team[0].count": 4}``,
            ``**{"baseline.T_c": 3.0}``); the result is validated once. ``n_followers=N``
            (applied last) resizes single-group scenarios whose formation and initial states
            are generated (``formation.type: ring`` and ``initial_low``/``initial_high``).

    Returns:
        The validated scenario.

    Raises:
        ConfigError: Naming the file and key of anything invalid, and the path of an
            override whose field, key or index does not exist.

    """
    if isinstance(name_or_path, Scenario):
        scenario, source = name_or_path, f"scenario {name_or_path.name!r}"
    else:
        path = _resolve_path(name_or_path)
        source = str(path)
        data = load_yaml(path)
        if not isinstance(data, dict):
            raise ConfigError(f"{source}: expected a mapping at the top level")
        try:
            scenario = from_mapping(Scenario, data, "")
        except ConfigError as error:
            raise ConfigError(f"{source}: {error}") from error
    if overrides:
        scenario = _apply_overrides(scenario, overrides, source)
    validate_scenario(scenario, source)
    return scenario


_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_PATH = re.compile(rf"{_NAME}(\[\d+\])*(\.{_NAME}(\[\d+\])*)*")
_SEGMENT = re.compile(rf"({_NAME})|\[(\d+)\]")


def parse_override_path(path: str) -> tuple[str | int, ...]:
    """Split a key path into its segments.

    ``"comm.channels[0].loss.p"`` → ``("comm", "channels", 0, "loss", "p")``.

    Raises:
        ConfigError: If ``path`` is not names joined by dots, each optionally followed by
            ``[index]`` (a non-negative integer).

    """
    if not isinstance(path, str) or not _PATH.fullmatch(path):
        raise ConfigError(f"override {path!r}: not a key path (names joined by '.', list "
                          "items as [index], e.g. comm.channels[0].loss.p)")
    return tuple(name if name else int(index) for name, index in _SEGMENT.findall(path))


def parse_override(text: str) -> tuple[str, Any]:
    """Parse one ``PATH=VALUE`` assignment (a command-line ``--set``) into ``(path, value)``.

    VALUE is read as YAML (``0.2``, ``4``, ``true``, ``[1, 0, 0]``, ``{type: none}``), the way
    the same value reads in a scenario file; pass the result to :func:`load_scenario` as
    ``**{path: value}``.

    Raises:
        ConfigError: If there is no ``=``, the path is malformed or VALUE is invalid YAML.

    """
    path, equals, value = text.partition("=")
    path = path.strip()
    if not equals:
        raise ConfigError(f"override {text!r}: expected PATH=VALUE (e.g. baseline.T_c=3.0)")
    parse_override_path(path)
    return path, parse_yaml(value, f"override {path}")


def _format_path(segments: tuple[str | int, ...]) -> str:
    """The key path of ``segments`` as written: ``("team", 0, "count")`` → ``team[0].count``."""
    text = ""
    for segment in segments:
        if isinstance(segment, int):
            text += f"[{segment}]"
        else:
            text += f".{segment}" if text else segment
    return text


def _set_at_path(node: Any, segments: tuple[str | int, ...], value: Any,
                 walked: tuple[str | int, ...], label: str) -> Any:
    """Return ``node`` as raw config data with the value at ``segments`` set to ``value``.

    ``node`` is reached by ``walked`` from the scenario. Along the path a dataclass becomes
    the mapping of its fields (unknown fields are errors here), a tuple a list, a mapping a
    copy (it may gain a key at the end of the path: the layer's builder or ``from_mapping``
    validates it); everything off the path stays as it is. ``from_mapping`` then rebuilds and
    validates the scenario once, so fields that must agree (``count`` and ``initial_states``)
    can be changed together. Errors are :class:`ConfigError` messages starting with ``label``.
    """
    if not segments:
        return value
    where = _format_path(walked) or "scenario"
    head, rest = segments[0], segments[1:]
    if isinstance(node, BaselineParams):
        node = dict(node)
        if rest and isinstance(head, str) and head not in node:
            if head not in known_baseline_keys():
                raise ConfigError(f"{label}: {where}.{head}: unknown key (known baseline "
                                  f"keys: {', '.join(known_baseline_keys())})")
            raise ConfigError(f"{label}: {where}.{head} is not set, so it has no "
                              f"{_format_path(rest).lstrip('.')}; set {where}.{head} whole")
    elif dataclasses.is_dataclass(node) and not isinstance(node, type):
        fields = [f.name for f in dataclasses.fields(node) if f.init]
        if not isinstance(head, str) or head not in fields:
            extra = "n_followers, " if isinstance(node, Scenario) else ""
            segment = f"[{head}]" if isinstance(head, int) else repr(head)
            raise ConfigError(f"{label}: {where} has no field {segment} (valid: {extra}"
                              f"{', '.join(sorted(fields))})")
        node = {name: getattr(node, name) for name in fields}
    if isinstance(node, Mapping):
        if not isinstance(head, str):
            raise ConfigError(f"{label}: {where} is a mapping, not a list (no index [{head}])")
        if rest and head not in node:
            raise ConfigError(f"{label}: {where} has no key {head!r} (keys: "
                              f"{', '.join(map(str, node)) or 'none'})")
        data = dict(node)
        data[head] = _set_at_path(node.get(head), rest, value, (*walked, head), label)
        return data
    if isinstance(node, (tuple, list)):
        if not isinstance(head, int):
            raise ConfigError(f"{label}: {where} is a list, not a mapping (no key {head!r})")
        if head >= len(node):
            raise ConfigError(f"{label}: {where}[{head}]: index out of range ({where} has "
                              f"{len(node)} item{'' if len(node) == 1 else 's'})")
        items = list(node)
        items[head] = _set_at_path(node[head], rest, value, (*walked, head), label)
        return items
    kind = "null" if node is None else f"{node!r} ({type(node).__name__})"
    raise ConfigError(f"{label}: {where} is {kind}, not a mapping or a list; set {where} whole")


def _apply_overrides(scenario: Scenario, overrides: dict[str, Any], source: str) -> Scenario:
    """Apply ``load_scenario``'s overrides in their order, ``n_followers`` last."""
    overrides = dict(overrides)
    n_followers = overrides.pop("n_followers", None)
    if overrides:
        data: Any = scenario
        for path, value in overrides.items():
            try:
                data = _set_at_path(data, parse_override_path(path), value, (), f"override {path}")
            except ConfigError as error:
                raise ConfigError(f"{source}: {error}") from error
        label = f"override{'s' if len(overrides) > 1 else ''} {', '.join(map(str, overrides))}"
        try:
            scenario = from_mapping(Scenario, data, "")
        except ConfigError as error:
            raise ConfigError(f"{source}: {label}: {error}") from error
    if n_followers is None:
        return scenario
    if isinstance(n_followers, np.integer):
        n_followers = int(n_followers)
    if isinstance(n_followers, bool) or not isinstance(n_followers, int) or n_followers < 1:
        raise ConfigError(
            f"{source}: override n_followers: expected an integer >= 1, got {n_followers!r}"
        )
    if len(scenario.team) != 1:
        raise ConfigError(f"{source}: n_followers override needs a single-group team")
    group = scenario.team[0]
    if group.initial_states is not None:
        raise ConfigError(
            f"{source}: n_followers override needs random initial states "
            "(initial_low/initial_high), not fixed initial_states"
        )
    if scenario.formation.get("type") != "ring":
        raise ConfigError(f"{source}: n_followers override needs formation.type 'ring'")
    try:
        return dataclasses.replace(scenario, team=(dataclasses.replace(group, count=n_followers),))
    except ValueError as error:
        raise ConfigError(f"{source}: {error}") from error
