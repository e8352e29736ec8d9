"""Claims as rates over perturbed starts: the start set and the spread of a figure over it.

A closed-loop figure measured on one trajectory can move with last-bit floating-point
differences between CPUs (SIMD transcendental paths, summation order, BLAS kernels), most of
all in saturated loops. Every reproduction therefore runs each case from ``n`` *perturbed
starts* (episode seeds ``first_seed … first_seed + n − 1``, the followers' initial positions
moved by a uniform draw of half-width ``jitter``, ``Scenario.initial_position_jitter``, large
enough to swamp rounding) and reports each headline figure as its spread over them, and each
claim as the number of starts in which it holds.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

DEFAULT_STARTS = 10
DEFAULT_JITTER = 1e-6  # [m]


@dataclass(frozen=True)
class PerturbedStarts:
    """The start set: ``n`` consecutive seeds, initial positions jittered by ``jitter`` [m]."""

    n: int = DEFAULT_STARTS
    jitter: float = DEFAULT_JITTER
    first_seed: int = 0

    def __post_init__(self) -> None:
        if not (isinstance(self.n, int) and self.n >= 1):
            raise ValueError(f"PerturbedStarts.n: expected an int >= 1, got {self.n!r}")
        if not (isinstance(self.first_seed, int) and self.first_seed >= 0):
            raise ValueError(f"PerturbedStarts.first_seed: expected an int >= 0, "
                             f"got {self.first_seed!r}")
        if not (math.isfinite(self.jitter) and self.jitter >= 0):
            raise ValueError(f"PerturbedStarts.jitter: expected a finite number >= 0, "
                             f"got {self.jitter!r}")

    @property
    def seeds(self) -> range:
        """Episode seeds of the starts."""
        return range(self.first_seed, self.first_seed + self.n)

    def overrides(self) -> dict:
        """Scenario overrides that apply the jitter (pass to ``make_env``/``load_scenario``)."""
        return {"initial_position_jitter": self.jitter}


def spread(values: Iterable[float | None]) -> dict:
    """Median, min and max of a figure over starts; ``None`` entries (e.g. never settled) counted.

    Returns:
        ``{"median", "min", "max", "n", "n_none", "values"}``; the statistics are over the
        non-``None`` values (``None`` if there are none).

    Raises:
        ValueError: A value is NaN (a figure that was not measured must be ``None``).

    """
    values = list(values)
    finite = [float(v) for v in values if v is not None]
    if any(math.isnan(v) for v in finite):
        raise ValueError(f"spread: NaN among the values {values}; use None for 'not measured'")
    stats = (float(np.median(finite)), min(finite), max(finite)) if finite else (None,) * 3
    return {"median": stats[0], "min": stats[1], "max": stats[2], "n": len(values),
            "n_none": len(values) - len(finite),
            "values": [None if v is None else float(v) for v in values]}


def rate(holds: Sequence[bool]) -> dict:
    """How many of the starts a claim holds in: ``{"holds", "n", "fraction"}``."""
    holds = [bool(h) for h in holds]
    if not holds:
        raise ValueError("rate: no starts")
    return {"holds": sum(holds), "n": len(holds), "fraction": sum(holds) / len(holds)}


def format_spread(entry: dict, fmt: str = ".3g") -> str:
    """``median [min–max]`` (plus ``, k never`` when some starts gave ``None``)."""
    if entry["median"] is None:
        return f"none of {entry['n']}"
    text = f"{entry['median']:{fmt}} [{entry['min']:{fmt}}–{entry['max']:{fmt}}]"
    if entry["n_none"]:
        text += f", {entry['n_none']} of {entry['n']} none"
    return text
