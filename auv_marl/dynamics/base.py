"""The uniform vehicle-model interface and the validation helpers of the parameter classes.

Every vehicle model in :mod:`auv_marl.dynamics` is described by one :class:`VehicleModel`: a
frozen record of pure functions plus the sizes the environment core needs. The functions are
batched over a leading vehicle axis ``n`` and take an array namespace ``xp`` (numpy or
``jax.numpy``); they use only array-API style operations (``xp.stack``, ``xp.sin``, reading
slices), never slice assignment, in-place updates or Python branching on array values.

State layout: ``state = [η, ν]`` (pose, then velocity part), shape ``(n, state_dim)``.

Frame conventions (docs/architecture.md, "Conventions"): right-handed world frame, x forward/
east, y left/north, z **up** (depth d = −z); heading ψ from +x towards +y (counter-clockwise
seen from above). Dynamic models use a right-handed body frame x forward, y left (port), z up,
so pitch θ (rotation about body y) is positive **nose-down** and yaw rate r is positive
counter-clockwise. Dynamic-model velocities ν are relative to the water (the irrotational
constant-current model of Fossen 2021, ch. 10): ``η̇ = J(η) ν + [V_c; 0]`` and the kinetics
use ν directly; for a slowly varying current this is the usual quasi-static approximation.

Parameter classes are frozen dataclasses whose fields are Python floats (shared by all vehicles)
or ``(n,)`` arrays (one value per vehicle, e.g. after :func:`~auv_marl.dynamics.perturb_params`).
``__post_init__`` validates concrete values only (Python numbers, numpy arrays and scalars) and
silently accepts anything else (JAX tracers), so the classes can be rebuilt inside ``jax.jit``.
Fields made with :func:`coefficient` are physical coefficients (perturbed by model uncertainty);
fields made with :func:`limit` are input bounds (never perturbed).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from numbers import Real
from typing import Any, TypeAlias

import numpy as np

ParamValue: TypeAlias = Any
"""A parameter value: a Python float, a ``(n,)`` array (per vehicle) or a JAX tracer."""

PERTURB_KEY = "perturb"  # dataclass field metadata key marking physical coefficients

_PARAMS_CLASSES: list[type] = []
_PYTREES_REGISTERED = False


def coefficient(default: float) -> Any:
    """Make a physical-coefficient field (masses, damping, restoring), perturbed by uncertainty.

    Args:
        default: Default value (SI units).

    Returns:
        A ``dataclasses.field`` carrying ``metadata={"perturb": True}``.

    """
    return field(default=default, metadata={PERTURB_KEY: True})


def limit(default: float) -> Any:
    """Make an input-bound field (saturation, action scaling), never perturbed.

    Args:
        default: Default value (SI units).

    Returns:
        A ``dataclasses.field`` carrying ``metadata={"perturb": False}``.

    """
    return field(default=default, metadata={PERTURB_KEY: False})


def params_class(cls: type) -> type:
    """Class decorator: remember a params dataclass so it can be registered as a JAX pytree."""
    _PARAMS_CLASSES.append(cls)
    if _PYTREES_REGISTERED:
        _register(cls)
    return cls


def _register(cls: type) -> None:
    import jax

    names = [f.name for f in dataclasses.fields(cls)]
    jax.tree_util.register_dataclass(cls, data_fields=names, meta_fields=[])


def register_jax_pytrees() -> None:
    """Register every params class as a JAX pytree (all fields are data leaves). Idempotent.

    Call once before passing params objects as arguments to ``jax.jit``/``jax.vmap``
    functions. It is not done at import time so that numpy-only users never import JAX.
    """
    global _PYTREES_REGISTERED
    if _PYTREES_REGISTERED:
        return
    for cls in _PARAMS_CLASSES:
        _register(cls)
    _PYTREES_REGISTERED = True


def is_concrete(value: object) -> bool:
    """Tell whether validation can inspect ``value`` (Python reals, numpy arrays/scalars)."""
    return isinstance(value, (Real, np.ndarray, np.generic))


_RELATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "> 0": lambda a: a > 0,
    ">= 0": lambda a: a >= 0,
    "<= 0": lambda a: a <= 0,
}


def require(obj: object, name: str, relation: str, note: str = "") -> None:
    """Check the field ``obj.name`` (scalar or ``(n,)`` array) against ``relation``.

    Non-concrete values (JAX tracers, ``None`` placeholders used by pytree utilities) pass.

    Args:
        obj: The params instance.
        name: Field name.
        relation: One of ``"> 0"``, ``">= 0"``, ``"<= 0"``.
        note: Optional reason appended in parentheses to the message.

    Raises:
        ValueError: e.g. ``"AUV5Params.m11 must be > 0, got -3.0"``; for arrays the first
            offending vehicle's value and index are named.

    """
    value = getattr(obj, name)
    if not is_concrete(value):
        return
    owner = f"{type(obj).__name__}.{name}"
    array = np.asarray(value, dtype=float)
    if array.ndim > 1:
        raise ValueError(f"{owner} must be a scalar or a (n,) array, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{owner} must be finite, got {value!r}")
    ok = _RELATIONS[relation](array)
    if np.all(ok):
        return
    suffix = f" ({note})" if note else ""
    if array.ndim == 0:
        raise ValueError(f"{owner} must be {relation}{suffix}, got {float(array)!r}")
    index = int(np.argmin(ok))
    raise ValueError(
        f"{owner} must be {relation}{suffix}, got {float(array[index])!r} (vehicle {index})"
    )


def all_concrete(obj: object) -> bool:
    """Tell whether every field of the dataclass ``obj`` is concrete (derived checks possible)."""
    return all(is_concrete(getattr(obj, f.name)) for f in dataclasses.fields(obj))


def stack_last(arrays: Any, xp: Any) -> Any:
    """``xp.stack(arrays, axis=-1)`` for equally shaped arrays, in fewer array calls.

    The values are exactly those of ``xp.stack`` (a copy); numpy's ``stack`` costs several
    times more per call on the small arrays of the env's hot path. Namespaces other than
    numpy (``jax.numpy``, the CasADi shim, which has no ``[..., None]`` indexing) get their
    own ``stack``.
    """
    if xp is not np:
        return xp.stack(arrays, axis=-1)
    return xp.concatenate([a[..., None] for a in arrays], axis=-1)


def stack_limits(*values: ParamValue) -> np.ndarray:
    """Stack input bounds into a float64 array.

    Returns:
        ``(input_dim,)`` for scalar bounds, ``(n, input_dim)`` when a bound is a ``(n,)`` array.

    """
    arrays = np.broadcast_arrays(*[np.asarray(v, dtype=float) for v in values])
    return np.stack(arrays, axis=-1)


KINDS = (
    "kinematic",
    "pose_double_integrator",
    "underactuated_auv",
    "fully_actuated_auv",
    "surface_vessel",
)
"""Dynamic structures of :class:`VehicleModel` (its ``kind``).

``kinematic``: pose kinematics with body-velocity inputs ([EMPC] eq. (1));
``pose_double_integrator``: every pose component a double integrator with pose-acceleration
inputs ([LMI]); ``underactuated_auv``: 5-DOF AUV kinetics with inputs τ_u, τ_q, τ_r
([PT-ADRC] eq. (1); [DRPSC] eq. (14)–(15)); ``fully_actuated_auv``: the same kinetics with a
force or moment on every DOF; ``surface_vessel``: 3-DOF surface-vessel kinetics in surge,
sway and yaw ([DRPSC] eq. (6)).
"""


@dataclass(frozen=True, eq=False)
class VehicleModel:
    """One vehicle model: sizes, input names and the pure functions the env core calls.

    All array arguments carry a leading vehicle axis ``n``; ``xp`` is numpy or ``jax.numpy``.
    Models compare and hash by identity (they are registry singletons), so a model can be a
    static argument of ``jax.jit``; they pickle and copy by name (``dynamics.registry``).

    Attributes:
        name: Registry key, e.g. ``"auv5"``.
        state_dim: Length of the state vector ``[η, ν]``.
        eta_dim: Length of the pose part η (the first ``eta_dim`` state components).
        nu_dim: Length of the velocity part reported by ``body_velocity`` (kinematic models:
            the commanded velocities, which are inputs, not state).
        input_dim: Number of actuated channels (= env action components).
        input_names: Name of each input channel, e.g. ``("tau_u", "tau_q", "tau_r")``.
        input_units: SI unit of each input channel, e.g. ``("N", "N·m", "N·m")``.
        pose_index: The state index of each of ``[x, y, z, θ, ψ]`` (the common 5-DOF pose of
            messages and controllers), ``None`` where the model lacks the component (it is
            then identically zero: z of a surface vessel, θ of a kinematic AUV).
        prefix: Agent-name prefix of this model's vehicles (``auv`` → ``auv_1``, …).
        kind: Dynamic structure, one of :data:`KINDS`; controllers written for one structure
            check it instead of the model name (several models may share a kind).
        params_type: The params dataclass of this model.
        derivative: ``(state, tau, disturbance, current, params, xp) -> state_dot``; shapes
            ``(n, state_dim)``, ``(n, input_dim)`` (already saturated by the caller),
            ``(n, disturbance_dim)``, ``(n, 3)`` world-frame water velocity [m/s], params,
            namespace; returns ``(n, state_dim)``.
        position: ``(state, xp) -> (n, 3)`` world position ``[x, y, z]`` [m], z up.
        heading: ``(state, xp) -> (n,)`` yaw ψ [rad].
        body_velocity: ``(state, tau, xp) -> (n, nu_dim)`` velocity part (kinematic: ``tau``).
        world_velocity: ``(state, tau, current, xp) -> (n, 3)`` ground velocity [m/s].
        input_limit: ``(params) -> np.ndarray`` symmetric saturation bound, ``(input_dim,)``
            (``(n, input_dim)`` if a bound is given per vehicle).
        disturbance_dim: Size of the generalized disturbance vector: body-frame forces/moments
            per ν DOF (dynamic models) or world-frame velocity perturbation (kinematic).
        presets: Named parameter sets; see :meth:`default_params`.
        default_preset: Preset used when ``default_params()`` gets no name.

    """

    name: str
    state_dim: int
    eta_dim: int
    nu_dim: int
    input_dim: int
    input_names: tuple[str, ...]
    params_type: type
    derivative: Callable[..., Any]
    position: Callable[..., Any]
    heading: Callable[..., Any]
    body_velocity: Callable[..., Any]
    world_velocity: Callable[..., Any]
    input_limit: Callable[[Any], np.ndarray]
    disturbance_dim: int
    presets: Mapping[str, Any]
    default_preset: str
    input_units: tuple[str, ...]
    pose_index: tuple[int | None, int | None, int | None, int | None, int | None]
    prefix: str
    kind: str

    def __post_init__(self) -> None:
        for what, names in (("input_names", self.input_names), ("input_units", self.input_units)):
            if len(names) != self.input_dim:
                raise ValueError(
                    f"model {self.name!r}: {len(names)} {what} for input_dim {self.input_dim}"
                )
        if len(self.pose_index) != 5 or any(
            j is not None and not 0 <= j < self.eta_dim for j in self.pose_index
        ):
            raise ValueError(
                f"model {self.name!r}: pose_index must give 5 pose indices below eta_dim "
                f"{self.eta_dim} (or None), got {self.pose_index}"
            )
        if None in (self.pose_index[0], self.pose_index[1], self.pose_index[4]):
            raise ValueError(f"model {self.name!r}: pose_index needs x, y and ψ")
        if self.kind not in KINDS:
            raise ValueError(
                f"model {self.name!r}: unknown kind {self.kind!r} (valid: {', '.join(KINDS)})"
            )
        if self.default_preset not in self.presets:
            raise ValueError(f"model {self.name!r}: unknown default_preset {self.default_preset!r}")

    @property
    def has_depth(self) -> bool:
        """Whether the vehicle moves in z (False: a surface vessel, z ≡ 0)."""
        return self.pose_index[2] is not None

    @property
    def has_pitch(self) -> bool:
        """Whether the pose has a pitch angle θ."""
        return self.pose_index[3] is not None

    @property
    def position_index(self) -> tuple[int, ...]:
        """State indices of the position components the model has (x, y, and z if any)."""
        return tuple(j for j in self.pose_index[:3] if j is not None)

    def default_params(self, preset: str | None = None) -> Any:
        """Return the named parameter preset (``None``: ``default_preset``).

        Raises:
            ValueError: Unknown preset; the message lists the valid names.

        """
        key = self.default_preset if preset is None else preset
        if key not in self.presets:
            valid = ", ".join(repr(k) for k in self.presets)
            raise ValueError(f"model {self.name!r} has no preset {key!r}; valid presets: {valid}")
        return self.presets[key]
