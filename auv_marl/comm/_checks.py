"""Validation helpers for the frozen parameter dataclasses of :mod:`auv_marl.comm`."""

from __future__ import annotations

import math
from numbers import Integral, Real


def check_int(owner: str, name: str, value: object, minimum: int = 0) -> int:
    """Return ``value`` as ``int`` or raise ``ValueError`` naming ``owner.name``."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise ValueError(f"{owner}.{name} = {value!r}: expected an integer >= {minimum}")
    if int(value) < minimum:
        raise ValueError(f"{owner}.{name} = {value!r}: expected an integer >= {minimum}")
    return int(value)


def check_float(
    owner: str,
    name: str,
    value: object,
    minimum: float = -math.inf,
    maximum: float = math.inf,
    allow_inf: bool = False,
) -> float:
    """Return ``value`` as ``float`` in ``[minimum, maximum]`` or raise naming ``owner.name``."""
    ok = isinstance(value, Real) and not isinstance(value, bool)
    number = float(value) if ok else math.nan
    if not ok or math.isnan(number) or (math.isinf(number) and not allow_inf):
        raise ValueError(f"{owner}.{name} = {value!r}: expected a finite number")
    if not minimum <= number <= maximum:
        raise ValueError(f"{owner}.{name} = {value!r}: expected a number in [{minimum}, {maximum}]")
    return number
