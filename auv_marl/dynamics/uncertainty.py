"""Multiplicative model uncertainty: per-vehicle random perturbation of physical coefficients.

[DRPSC] (DRPSC) states the model uncertainty as a fraction of each nominal coefficient (10 %
for the AUV, 20 % for the USV). :func:`perturb_params` draws, independently per vehicle and per
coefficient, ``c_i = c · (1 + U(−fraction, fraction))`` for every field marked as a physical
coefficient (``base.coefficient``: masses, inertias, added mass, damping, restoring). Input
bounds (``base.limit``) are left untouched, so saturation and action scaling do not change.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

import numpy as np

from auv_marl.dynamics.base import PERTURB_KEY

P = TypeVar("P")


def physical_fields(params_type: type) -> tuple[str, ...]:
    """Names of the fields of a params dataclass that model uncertainty perturbs."""
    return tuple(
        f.name for f in dataclasses.fields(params_type) if f.metadata.get(PERTURB_KEY, False)
    )


def perturb_params(params: P, fraction: float, n: int, rng: np.random.Generator) -> P:
    """Copy ``params`` with each physical coefficient scaled per vehicle by 1 + U(−f, f).

    Fields are visited in declaration order and each draws ``n`` uniforms from ``rng``, so the
    same generator state gives the same perturbation. ``fraction = 0`` returns the coefficients
    broadcast to ``(n,)`` with their nominal values. Signs are preserved (``fraction < 1``), and
    the perturbed instance is validated again by the params class.

    Args:
        params: A params dataclass instance (coefficients: floats or ``(n,)`` arrays).
        fraction: Relative bound f, ``0 <= f < 1``.
        n: Number of vehicles, ≥ 1.
        rng: Source of randomness.

    Returns:
        Same type as ``params``; physical fields become ``(n,)`` float64 arrays, limits unchanged.

    Raises:
        ValueError: ``fraction`` outside [0, 1), ``n < 1``, or a coefficient array whose shape
            does not broadcast to ``(n,)``.

    """
    if not 0.0 <= fraction < 1.0:
        raise ValueError(f"fraction must be in [0, 1), got {fraction!r}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be an int >= 1, got {n!r}")
    updates: dict[str, Any] = {}
    for name in physical_fields(type(params)):
        nominal = np.asarray(getattr(params, name), dtype=float)
        try:
            nominal = np.broadcast_to(nominal, (n,))
        except ValueError:
            raise ValueError(
                f"{type(params).__name__}.{name} has shape {nominal.shape}, "
                f"which does not broadcast to ({n},)"
            ) from None
        factor = 1.0 + rng.uniform(-fraction, fraction, size=n)
        updates[name] = nominal * factor
    return dataclasses.replace(params, **updates)
