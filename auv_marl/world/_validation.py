"""Validation helpers shared by the frozen dataclasses and config builders of :mod:`auv_marl.world`.

Dataclass fields are validated only when their values are *concrete* (Python numbers, lists
or tuples of numbers, numpy arrays and scalars).  Anything else, notably JAX tracers, is
accepted unchanged so that the classes can be built inside ``jax.jit`` (docs/architecture.md,
"Conventions").  Concrete array fields are stored as read-only ``float64`` numpy arrays.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from numbers import Real
from typing import Any

import numpy as np


def _owner(obj: object) -> str:
    return type(obj).__name__


def _is_concrete(value: object) -> bool:
    if isinstance(value, bool):
        return True
    return isinstance(value, (Real, np.ndarray, np.generic, list, tuple, str))


def check_scalar(
    obj: object,
    name: str,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    allow_inf: bool = False,
    nonzero: bool = False,
) -> None:
    """Validate the scalar field ``obj.name`` in place (concrete values only).

    Python numbers and 0-d numpy arrays are converted to ``float``; other values are left as
    they are.

    Raises:
        ValueError: Naming ``Owner.name``, the value and the expectation.

    """
    value = getattr(obj, name)
    if not _is_concrete(value):
        return
    where = f"{_owner(obj)}.{name} = {value!r}"
    if isinstance(value, (bool, list, tuple, str)):
        raise ValueError(f"{where}: expected a real number")
    array = np.asarray(value)
    if array.shape != () or not np.issubdtype(array.dtype, np.number):
        raise ValueError(f"{where}: expected a real scalar, got shape {array.shape}")
    number = float(array)
    if math.isnan(number) or (math.isinf(number) and not allow_inf):
        raise ValueError(f"{where}: expected a finite number")
    if positive and not number > 0:
        raise ValueError(f"{where}: expected a number > 0")
    if nonnegative and not number >= 0:
        raise ValueError(f"{where}: expected a number >= 0")
    if nonzero and number == 0:
        raise ValueError(f"{where}: expected a nonzero number")
    object.__setattr__(obj, name, number)


def check_array(
    obj: object,
    name: str,
    shape: tuple[int | None, ...],
    *,
    positive: bool = False,
    nonnegative: bool = False,
    label: str | None = None,
) -> None:
    """Validate the array field ``obj.name`` in place (concrete values only).

    Args:
        obj: The dataclass instance (frozen; the field is replaced via ``object.__setattr__``).
        name: Field name.
        shape: Expected shape; ``None`` entries match any length.
        positive: Require every entry to be > 0.
        nonnegative: Require every entry to be >= 0.
        label: Name shown in messages when it differs from the attribute (constructor
            argument name).

    Raises:
        ValueError: Naming ``Owner.name``, the value and the expectation.

    """
    value = getattr(obj, name)
    if not _is_concrete(value):
        return
    where = f"{_owner(obj)}.{label or name} = {value!r}"
    try:
        array = np.array(value, dtype=float)
    except TypeError:  # e.g. a list holding JAX tracers: not concrete, accept as is.
        return
    except ValueError as error:
        raise ValueError(f"{where}: expected a numeric array ({error})") from None
    expected = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
    if array.ndim != len(shape) or any(
        s is not None and s != got for s, got in zip(shape, array.shape, strict=True)
    ):
        raise ValueError(f"{where}: expected shape {expected}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{where}: expected finite entries")
    if positive and not np.all(array > 0):
        raise ValueError(f"{where}: expected all entries > 0")
    if nonnegative and not np.all(array >= 0):
        raise ValueError(f"{where}: expected all entries >= 0")
    array.flags.writeable = False
    object.__setattr__(obj, name, array)


def check_choice(obj: object, name: str, choices: Iterable[str]) -> None:
    """Raise ``ValueError`` unless the string field ``obj.name`` is one of ``choices``."""
    value = getattr(obj, name)
    choices = tuple(choices)
    if value not in choices:
        raise ValueError(f"{_owner(obj)}.{name} = {value!r}: expected one of {choices}")


# ---------------------------------------------------------------------------- config dicts


def spec_type(spec: object, where: str, known: Iterable[str]) -> str:
    """Return ``spec['type']`` after checking that ``spec`` is a mapping with a known type."""
    known = tuple(known)
    if not isinstance(spec, Mapping):
        raise ValueError(f"{where}: expected a mapping with a 'type' key, got {spec!r}")
    if "type" not in spec:
        raise ValueError(f"{where}: missing key 'type' (one of {', '.join(known)})")
    kind = spec["type"]
    if kind not in known:
        raise ValueError(f"{where}: unknown type {kind!r} (expected one of {', '.join(known)})")
    return kind


def check_keys(
    spec: Mapping[str, Any],
    where: str,
    allowed: Iterable[str],
    required: Iterable[str] = (),
) -> None:
    """Reject unknown keys (other than ``type``) and missing required keys, naming the key."""
    allowed = set(allowed) | {"type"}
    unknown = sorted(set(spec) - allowed)
    if unknown:
        raise ValueError(
            f"{where}: unknown key {unknown[0]!r} (valid keys: {', '.join(sorted(allowed))})"
        )
    for key in required:
        if key not in spec:
            raise ValueError(f"{where}: missing required key {key!r}")


def pop_angle(
    spec: dict[str, Any], name: str, where: str, default: Any = None
) -> Any:
    """Remove and return the angle ``name`` [rad] or ``name_deg`` [deg → rad] from ``spec``.

    Angles (and angular rates) may be given in radians under ``name`` or in degrees under
    ``name + '_deg'`` at the config edge, never both.  Sequences are converted elementwise.
    """
    deg_key = f"{name}_deg"
    if name in spec and deg_key in spec:
        raise ValueError(f"{where}: give {name!r} [rad] or {deg_key!r} [deg], not both")
    if deg_key in spec:
        return np.deg2rad(np.asarray(spec.pop(deg_key), dtype=float))
    return spec.pop(name, default)


def pop_radius(spec: dict[str, Any], where: str, required: bool = True) -> Any:
    """Remove and return ``radius`` or ``diameter / 2`` from ``spec`` (not both)."""
    if "radius" in spec and "diameter" in spec:
        raise ValueError(f"{where}: give 'radius' or 'diameter', not both")
    if "diameter" in spec:
        return np.asarray(spec.pop("diameter"), dtype=float) / 2.0
    if required and "radius" not in spec:
        raise ValueError(f"{where}: missing required key 'radius' (or 'diameter')")
    return spec.pop("radius", None)


def per_follower(value: Any, n: int, name: str, where: str, width: int | None = None) -> Any:
    """Broadcast a scalar (or one row) to ``n`` followers; check a list has ``n`` entries."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: {name} = {value!r}: expected numbers") from None
    row_ndim = 0 if width is None else 1
    if array.ndim == row_ndim:
        return np.broadcast_to(array, (n,) + array.shape).copy()
    if array.ndim != row_ndim + 1 or array.shape[0] != n:
        got = array.shape[0] if array.ndim == row_ndim + 1 else f"shape {array.shape}"
        raise ValueError(f"{where}: {name} has {got} entries, expected n_followers = {n}")
    return array
