"""Strict conversion of YAML mappings into frozen dataclasses.

Every config object in auv_marl is a frozen dataclass. ``from_mapping`` builds one from a plain
mapping (as loaded from YAML) and rejects what a typo would otherwise hide: unknown keys, missing
required keys and values of the wrong type, each with a message that names the file and the
dotted key path, e.g. ``"configs/x.yaml: team[1].count: expected int, got 'two'"``.

Supported field annotations: ``int``, ``float``, ``bool``, ``str``, nested dataclasses,
``tuple[T, ...]``, ``tuple[A, B]``, ``X | None`` and ``Mapping`` / ``dict`` (kept as an immutable
plain ``dict`` copy for the builders in ``world``/``comm``/``dynamics``, which validate their own
keys).
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

T = TypeVar("T")


class ConfigError(ValueError):
    """A config value is invalid; the message names the file and key path."""


def _type_name(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})"


def _convert(annotation: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if annotation is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for option in args:
            if option is type(None):
                continue
            try:
                return _convert(option, value, where)
            except ConfigError as error:
                errors.append(str(error))
        raise ConfigError(
            errors[0] if len(errors) == 1 else f"{where}: no option matched: {errors}"
        )
    if dataclasses.is_dataclass(annotation):
        return from_mapping(annotation, value, where)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected a list, got {_type_name(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"{where}: expected {len(args)} items, got {len(value)}")
        return tuple(_convert(a, v, f"{where}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
    if origin in (dict, Mapping) or annotation in (dict, Mapping):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: expected a mapping, got {_type_name(value)}")
        return dict(value)
    if annotation is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true/false, got {_type_name(value)}")
        return value
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {_type_name(value)}")
        return value
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {_type_name(value)}")
        return float(value)
    if annotation is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {_type_name(value)}")
        return value
    raise TypeError(f"{where}: unsupported annotation {annotation!r}")


def from_mapping(cls: type[T], data: Any, where: str = "") -> T:
    """Build the frozen dataclass ``cls`` from ``data``, rejecting unknown or missing keys.

    Args:
        cls: A dataclass type.
        data: A mapping of field name to value (nested mappings for nested dataclasses).
        where: Location prefix for error messages (file name and key path).

    Returns:
        An instance of ``cls``.

    Raises:
        ConfigError: On unknown keys, missing required keys, wrong types, or when the
            dataclass's own validation (``__post_init__``) rejects a value.

    """
    if isinstance(data, cls):
        return data
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where or cls.__name__}: expected a mapping, got {_type_name(data)}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields))
    prefix = f"{where}." if where else ""
    if unknown:
        raise ConfigError(
            f"{prefix}{unknown[0]}: unknown key (valid keys for {cls.__name__}: "
            f"{', '.join(sorted(fields))})"
        )
    kwargs = {}
    for name, field in fields.items():
        if name in data:
            kwargs[name] = _convert(hints[name], data[name], f"{prefix}{name}")
        elif field.default is dataclasses.MISSING and field.default_factory is dataclasses.MISSING:
            raise ConfigError(f"{prefix}{name}: required key is missing")
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except ValueError as error:
        raise ConfigError(f"{where or cls.__name__}: {error}") from error
