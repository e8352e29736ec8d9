"""The parameter sets that scripted controllers read from a scenario's ``baseline:`` section.

A scenario's ``baseline:`` section is one flat YAML mapping of settings that belong to the
paper's controller rather than to the env (the env reads none of them). Each controller that
reads the section declares its keys here as one frozen, validated dataclass:

- :class:`EMPCParams` — ``empc`` and ``mpc`` ([EMPC]);
- :class:`CBFParams` — ``clf_cbf`` ([LYAP-OPT]);
- :class:`PathFollowingParams` — ``coop_path_following`` ([LYAP-OPT]);
- :class:`ConsensusParams` — ``lmi_consensus`` ([LMI]);
- :class:`PTADRCParams` — ``pt_adrc``, ``adrc`` and ``fixed_time`` ([PT-ADRC]).

:class:`BaselineParams` is the validated section (``Scenario.baseline``): a key feeds every
set that declares it (``safe_distance`` feeds both EMPC and CBF), and a key that no set
declares is a :class:`~auv_marl.config.ConfigError` that lists the known keys. Every field is
``None`` when the section does not give it; the controller then applies its documented
fallback. The module depends on ``auv_marl.config`` only, so ``auv_marl.scenario`` and the
controllers in ``auv_marl.baselines`` both import it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from auv_marl.config import ConfigError, from_mapping


def _check_number(name: str, value: float | None, *, strict: bool) -> None:
    """Raise ValueError unless ``value`` is None or a finite number > 0 (``>= 0``: not strict)."""
    if value is None:
        return
    bound = "> 0" if strict else ">= 0"
    if not (math.isfinite(value) and (value > 0 if strict else value >= 0)):
        raise ValueError(f"{name}: expected a finite number {bound}, got {value!r}")


def _check_vector(name: str, value: tuple[float, float, float] | None, *,
                  nonzero: bool = False) -> None:
    """Raise ValueError unless ``value`` is None or three finite numbers (not all 0: nonzero)."""
    if value is None:
        return
    if len(value) != 3 or not all(math.isfinite(v) for v in value):
        raise ValueError(f"{name}: expected [x, y, z] of finite numbers, got {value!r}")
    if nonzero and not any(value):
        raise ValueError(f"{name}: expected a non-zero vector, got {list(value)}")


@dataclass(frozen=True)
class EMPCParams:
    """Scenario settings of the event-triggered MPC of [EMPC] (policies ``empc``, ``mpc``).

    Attributes:
        safe_distance: R_o [m], the safe distance of [EMPC] §2.3 (inter-vehicle rows eq.
            (24)/(39), obstacle rows eq. (25)/(41)); None: the scenario's
            ``collision_radius``.
        obstacle_horizon: h [m] of [EMPC] eq. (7): obstacles farther than h lose their
            repulsive cost term; None: every obstacle counts (h = ∞).
        target: [x, y, z] [m], the target point printed for [EMPC] scenario A (reached at
            t = 20 s on the leader's reference); recorded with the scenario, no controller
            reads it (the leader's ``reference`` defines the path).

    """

    safe_distance: float | None = None
    obstacle_horizon: float | None = None
    target: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        _check_number("safe_distance", self.safe_distance, strict=False)
        _check_number("obstacle_horizon", self.obstacle_horizon, strict=True)
        _check_vector("target", self.target)


@dataclass(frozen=True)
class CBFParams:
    """Scenario settings of the CLF–CBF safety filter of [LYAP-OPT] (policy ``clf_cbf``).

    Attributes:
        safe_distance: d_o [m], the obstacle clearance of the CBFs h_j = sd_j(p) − d_o;
            None: ``max(vehicle_radius, collision_radius)`` of the scenario. The policy's
            ``obstacle_clearance`` argument, when given, takes precedence.

    """

    safe_distance: float | None = None

    def __post_init__(self) -> None:
        _check_number("safe_distance", self.safe_distance, strict=False)


@dataclass(frozen=True)
class PathFollowingParams:
    """Scenario settings of cooperative path following ([LYAP-OPT], after Rego et al. 2019).

    The paths are parallel straight lines p_i(γ) = o + δ_i + γ d (policy
    ``coop_path_following``, which needs both keys).

    Attributes:
        path_speed: v_d [m/s] > 0, the common path speed γ̇_i → v_d (the virtual leader).
        path_direction: d as [x, y, z], non-zero; the controller normalises it.

    """

    path_speed: float | None = None
    path_direction: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        _check_number("path_speed", self.path_speed, strict=True)
        _check_vector("path_direction", self.path_direction, nonzero=True)


@dataclass(frozen=True)
class ConsensusParams:
    """Scenario settings of the delayed dual-topology consensus of [LMI] (``lmi_consensus``).

    Attributes:
        k_p: k_p of the printed gain K_p = k_p I₅ of [LMI] eq. (18) [1/s²]; recorded with the
            scenario (the policy's own default equals the printed value and sets the gain).
        k_v: k_v of K_v = k_v I₅ of [LMI] eq. (18) [1/s]; recorded like ``k_p``.
        alpha1: α₁, the decay rate printed for the certificate of [LMI] Theorem 1; recorded
            with the scenario (``lmi.paper_problem`` holds the value the certificate uses).
        sampling_period: T [s] of the sampled-data law eq. (18), a whole multiple of the env
            step; None: T = dt. The policy's ``sampling_period`` argument takes precedence.

    """

    k_p: float | None = None
    k_v: float | None = None
    alpha1: float | None = None
    sampling_period: float | None = None

    def __post_init__(self) -> None:
        _check_number("k_p", self.k_p, strict=False)
        _check_number("k_v", self.k_v, strict=False)
        _check_number("alpha1", self.alpha1, strict=False)
        _check_number("sampling_period", self.sampling_period, strict=True)


@dataclass(frozen=True)
class PTADRCParams:
    """Scenario settings of the PT-ADRC formation laws of [PT-ADRC] (three policies).

    Read by ``pt_adrc``, ``adrc`` and ``fixed_time``.

    Attributes:
        T_c: T_c [s] > 0, the predefined-time parameter of [PT-ADRC] Lemma 2 / eq. (14)
            (Table 4: 6 s; the settling bound is T_p < 2 T_c); None: 6 s. The policy's
            ``t_c`` argument takes precedence.

    """

    T_c: float | None = None

    def __post_init__(self) -> None:
        _check_number("T_c", self.T_c, strict=True)


PARAMETER_SETS: dict[str, type] = {
    "empc": EMPCParams,
    "clf_cbf": CBFParams,
    "coop_path_following": PathFollowingParams,
    "lmi_consensus": ConsensusParams,
    "pt_adrc": PTADRCParams,
}
"""The parameter sets of :class:`BaselineParams`, by field name (the reading policy's name)."""


def known_baseline_keys() -> dict[str, tuple[str, ...]]:
    """Every key a ``baseline:`` section may hold, with the parameter sets that declare it."""
    owners: dict[str, list[str]] = {}
    for set_name, params_type in PARAMETER_SETS.items():
        for field in dataclasses.fields(params_type):
            owners.setdefault(field.name, []).append(set_name)
    return {key: tuple(owners[key]) for key in sorted(owners, key=str.lower)}


def _describe_known_keys() -> str:
    return ", ".join(f"{key} ({', '.join(sets)})" for key, sets in known_baseline_keys().items())


@dataclass(frozen=True)
class BaselineParams(Mapping):
    """A scenario's validated ``baseline:`` section: one parameter set per reading controller.

    Controllers read their typed set (``scenario.baseline.empc.safe_distance``). Read as a
    mapping, the section gives the keys that are set and their values
    (``scenario.baseline["safe_distance"]``, ``"T_c" in scenario.baseline``). A key shared by
    several sets must have one value.
    """

    empc: EMPCParams = EMPCParams()
    clf_cbf: CBFParams = CBFParams()
    coop_path_following: PathFollowingParams = PathFollowingParams()
    lmi_consensus: ConsensusParams = ConsensusParams()
    pt_adrc: PTADRCParams = PTADRCParams()

    def __post_init__(self) -> None:
        self._section()

    @classmethod
    def from_config_mapping(cls, data: Any, where: str = "baseline") -> BaselineParams:
        """Build the section from a flat mapping (as loaded from YAML), rejecting unknown keys.

        Args:
            data: Mapping of baseline key to value, or a ``BaselineParams`` (returned as is).
            where: Key path of the section in error messages.

        Raises:
            ConfigError: Naming ``where.key`` for a key no parameter set declares (with the
                known keys), a wrong type (expected and got) or a value out of range.

        """
        if isinstance(data, cls):
            return data
        if not isinstance(data, Mapping):
            raise ConfigError(f"{where}: expected a mapping, got {data!r} "
                              f"({type(data).__name__})")
        known = known_baseline_keys()
        for key in data:
            if key not in known:
                raise ConfigError(f"{where}.{key}: unknown key (known baseline keys: "
                                  f"{_describe_known_keys()})")
        sets = {}
        for set_name, params_type in PARAMETER_SETS.items():
            names = {field.name for field in dataclasses.fields(params_type)}
            sets[set_name] = from_mapping(
                params_type, {k: v for k, v in data.items() if k in names}, where)
        try:
            return cls(**sets)
        except ValueError as error:
            raise ConfigError(f"{where}: {error}") from error

    def _section(self) -> dict[str, Any]:
        """The keys that are set (not None) and their values; ValueError if two sets disagree."""
        section: dict[str, Any] = {}
        for set_name in PARAMETER_SETS:
            params = getattr(self, set_name)
            for field in dataclasses.fields(params):
                value = getattr(params, field.name)
                if value is None:
                    continue
                if field.name in section and section[field.name] != value:
                    raise ValueError(f"{field.name}: the parameter sets disagree "
                                     f"({section[field.name]!r} and {value!r} in {set_name})")
                section[field.name] = value
        return section

    def __getitem__(self, key: str) -> Any:
        return self._section()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._section())

    def __len__(self) -> int:
        return len(self._section())
