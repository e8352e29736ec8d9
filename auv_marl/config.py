"""Strict conversion of YAML mappings into frozen dataclasses.

Every config object in auv_marl is a frozen dataclass. ``from_mapping`` builds one from a plain
mapping (as loaded from YAML) and rejects what a typo would otherwise hide: unknown keys, missing
required keys and values of the wrong type, each with a message that names the file and the
dotted key path, e.g. ``"configs/x.yaml: team[1].count: expected int, got 'two'"``.

Supported field annotations: ``int``, ``float``, ``bool``, ``str``, nested dataclasses,
``tuple[T, ...]``, ``tuple[A, B]``, ``X | None`` and ``Mapping`` / ``dict`` (kept as an immutable
plain ``dict`` copy for the builders in ``world``/``comm``/``dynamics``, which validate their own
keys). A dataclass with a ``from_config_mapping(data, where)`` classmethod builds itself from
its mapping (``baseline_params.BaselineParams``: one flat section feeding several parameter
sets).
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import yaml

T = TypeVar("T")

MAX_CONFIG_BYTES = 1 << 20  # a config file larger than 1 MiB is a mistake
MAX_CONFIG_VALUES = 100_000  # values after expanding YAML aliases (an alias bomb stops here)


class ConfigError(ValueError):
    """A config value is invalid; the message names the file and key path."""


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader that also rejects duplicate keys in a mapping."""

    def construct_mapping(self, node, deep=False):  # noqa: D102 (PyYAML API)
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                mark = key_node.start_mark
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r} (line {mark.line + 1})", mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _count_values(data: Any, limit: int) -> int:
    """Values in ``data`` with aliases expanded, counting stops just past ``limit``."""
    count, stack = 0, [data]
    while stack:
        item = stack.pop()
        count += 1
        if count > limit:
            return count
        if isinstance(item, Mapping):
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
    return count


def load_yaml(path: str | Path) -> Any:
    """Read a YAML config file strictly; every problem is a :class:`ConfigError` naming it.

    UTF-8 only, at most ``MAX_CONFIG_BYTES``, safe tags only (no ``!!python/...``), no
    duplicate keys, and at most ``MAX_CONFIG_VALUES`` values once aliases are expanded.
    """
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{path}: is a directory, expected a YAML file")
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise ConfigError(f"{path}: cannot read: {error.strerror or error}") from error
    if len(raw) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{path}: {len(raw)} bytes, more than a config file may have "
                          f"({MAX_CONFIG_BYTES})")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError(f"{path}: not UTF-8 text (byte {error.start})") from error
    return parse_yaml(text, str(path))


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML text as strictly as :func:`load_yaml`; errors are prefixed by ``source``."""
    try:
        data = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as error:
        detail = " ".join(str(error).split())
        raise ConfigError(f"{source}: invalid YAML: {detail}") from error
    if _count_values(data, MAX_CONFIG_VALUES) > MAX_CONFIG_VALUES:
        raise ConfigError(f"{source}: expands to more than {MAX_CONFIG_VALUES} values "
                          "(YAML aliases?)")
    return data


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
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ConfigError(f"{where}: expected an integer, got {_type_name(value)}")
        return int(value)
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer,
                                                            np.floating)):
            raise ConfigError(f"{where}: expected a number, got {_type_name(value)}")
        if not math.isfinite(value):
            raise ConfigError(f"{where}: expected a finite number, got {value}")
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
    build = getattr(cls, "from_config_mapping", None)
    if build is not None:
        return build(data, where or cls.__name__)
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
