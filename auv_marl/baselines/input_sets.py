"""Nonconvex control-input sets and the radial constraint operator S_U.

Implements Assumption 1 and eq. (17) of Yue et al., *J. Mar. Sci. Eng.* 2023, 11, 1362
([LMI], "LMI"). Every follower's input u_i must lie in a compact, possibly nonconvex set
U_i ⊂ R^d with 0 ∈ U_i. The paper's constraint operator is

    S_U(y) = (y / ‖y‖) · max{γ ∈ [0, ‖y‖] : β γ y/‖y‖ ∈ U for all β ∈ [0, 1]},  S_U(0) = 0,

i.e. the longest vector of U in the direction of y whose whole segment from the origin
stays in U (Fig. 4). With the *radial limit* r(ŷ) = sup{s ≥ 0 : [0, s]·ŷ ⊂ U} (the end of
the connected piece of the ray that starts at 0) this is S_U(y) = min(‖y‖, r(ŷ))·ŷ.

For a set that is star-shaped with respect to the origin, y ∈ U ⇔ ‖y‖ ≤ r(ŷ), so
S_U(y) = y inside U and r(ŷ)·ŷ outside. For a set that is not star-shaped (a ray leaves U
and re-enters it: the "gap" case) we keep the paper's definition: points beyond the gap
are mapped back to the end of the first segment, so [0, S_U(y)] ⊂ U always holds.

The paper's scaling factor of eq. (19) is h = ‖S_U(π)‖/‖π‖ ∈ (0, 1] (h = 1 for π = 0);
:func:`radial_scaling` returns it. Whenever ‖π‖ ≤ ρ̲ = min_ŷ r(ŷ), S_U is the identity; the
LMI certificate in :mod:`auv_marl.baselines.lmi` uses exactly this fact (``rho_lower``).

Reconstruction note (paper simulation set, §5): the conversion printed
``U_i = {y | {y | y [1,1,0,0,0] 1 {y | y [1,1,0,0,0] 1} y 1}}``: the norm bars, the
sign inside the second ball and the union symbols were lost. We read it as the union of
three unit balls centred at (1,1,0,0,0), −(1,1,0,0,0) and 0 (:func:`paper_input_set`).
This is nonconvex, symmetric, and gives ρ̲ = 1 exactly as the paper states: the unit ball
is contained in U and along any direction orthogonal to (1,1,0,0,0) the radial limit is 1;
the largest radial limit is ρ̄ = 1 + √2 along ±(1,1,0,0,0)/√2.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = [
    "MembershipSet",
    "StarShapedSet",
    "UnionOfBalls",
    "paper_input_set",
    "radial_projection",
    "radial_projection_batch",
    "radial_scaling",
]


@runtime_checkable
class StarShapedSet(Protocol):
    """A compact input set U ⊂ R^dim containing the origin (Assumption 1)."""

    def contains(self, y: np.ndarray) -> bool:
        """Return True if the vector ``y`` (shape (d,)) lies in U (closed set)."""
        ...

    def radial_limit(self, direction: np.ndarray) -> float:
        """Return sup{s ≥ 0 : [0, s]·direction ⊂ U} for a unit vector ``direction``."""
        ...


def _unit(direction: np.ndarray, dim: int) -> np.ndarray:
    d = np.asarray(direction, dtype=float)
    if d.shape != (dim,):
        raise ValueError(f"direction has shape {d.shape}, expected ({dim},)")
    norm = float(np.linalg.norm(d))
    if not np.isfinite(norm) or norm == 0.0:
        raise ValueError("direction must be a finite nonzero vector")
    return d / norm


@dataclass(frozen=True, eq=False)
class UnionOfBalls:
    """U = ∪_k {y : ‖y − c_k‖ ≤ r_k} with an exact, closed-form radial limit.

    Args:
        centers: (K, d) ball centres.
        radii: (K,) positive radii.
        tol: relative membership tolerance (absolute tolerance tol·(1 + max_k ‖c_k‖ + r_k)),
            so that boundary points produced by :func:`radial_projection` test as members.

    Raises:
        ValueError: on bad shapes, non-positive or non-finite radii, or if no ball
            contains the origin (Assumption 1 requires 0 ∈ U).

    """

    centers: np.ndarray
    radii: np.ndarray
    tol: float = 1e-9

    def __post_init__(self) -> None:
        c = np.array(self.centers, dtype=float, ndmin=2)
        r = np.array(self.radii, dtype=float, ndmin=1)
        if c.ndim != 2 or r.ndim != 1 or c.shape[0] != r.shape[0] or c.shape[0] == 0:
            raise ValueError(
                f"centers: expected shape (K, d) matching radii (K,), got {c.shape} and {r.shape}"
            )
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(r)) and np.all(r > 0)):
            raise ValueError("radii: must be finite and positive; centers must be finite")
        if not self.tol >= 0:
            raise ValueError(f"tol: must be >= 0, got {self.tol}")
        scale = 1.0 + float(np.max(np.linalg.norm(c, axis=1) + r))
        if not np.any(np.linalg.norm(c, axis=1) <= r + self.tol * scale):
            raise ValueError("centers/radii: the origin lies in no ball, but 0 ∈ U is required")
        c.setflags(write=False)
        r.setflags(write=False)
        object.__setattr__(self, "centers", c)
        object.__setattr__(self, "radii", r)
        object.__setattr__(self, "_atol", self.tol * scale)

    @property
    def dim(self) -> int:
        """Dimension d of the ambient space."""
        return int(self.centers.shape[1])

    def contains(self, y: np.ndarray) -> bool:
        """Return True if ``y`` lies in some ball (up to the membership tolerance)."""
        y = np.asarray(y, dtype=float)
        if y.shape != (self.dim,):
            raise ValueError(f"y has shape {y.shape}, expected ({self.dim},)")
        return bool(np.any(np.linalg.norm(y - self.centers, axis=1) <= self.radii + self._atol))

    def radial_limit(self, direction: np.ndarray) -> float:
        """Exact end of the connected piece of the ray {s·d, s ≥ 0} that starts at 0.

        Each ball meets the ray in the interval [t₁, t₂], the roots of
        t² − 2t(d·c) + (‖c‖² − r²) = 0; t₁ is computed as (‖c‖² − r²)/t₂ to avoid
        cancellation. Intervals are merged in order of their start, beginning at 0; the
        first interval that starts beyond the current reach (a gap) ends the segment.
        """
        d = _unit(direction, self.dim)
        b = self.centers @ d
        c0 = np.einsum("ij,ij->i", self.centers, self.centers) - self.radii**2
        disc = b * b - c0
        hit = disc >= 0.0
        t2 = b[hit] + np.sqrt(disc[hit])
        keep = t2 >= 0.0
        t2, c0h = t2[keep], c0[hit][keep]
        t1 = np.where(t2 > 0.0, c0h / np.where(t2 > 0.0, t2, 1.0), 0.0)
        order = np.argsort(np.maximum(t1, 0.0))
        reach = 0.0
        for start, end in zip(np.maximum(t1, 0.0)[order], t2[order], strict=True):
            if start > reach + self._atol:
                break
            reach = max(reach, float(end))
        return reach


@dataclass(frozen=True, eq=False)
class MembershipSet:
    """A compact set given only by a membership oracle; radial limit by scan + bisection.

    Along the ray the set is first sampled at ``scan_points`` equally spaced radii in
    (0, outer_radius] (this detects gaps wider than the spacing); the boundary is then
    bracketed between the last inside and the first outside sample and bisected until the
    bracket is shorter than ``tol``. The returned radius is the inside end of the bracket,
    so r(ŷ)·ŷ ∈ U always; it underestimates the exact limit by at most ``tol``.

    Args:
        contains_fn: membership test for a (d,) vector; must accept the origin.
        outer_radius: radius of a ball containing U (the largest radial limit ρ̄ or more).
        tol: bisection length tolerance (same units as y).
        dim: ambient dimension; if given, 0 ∈ U is checked at construction.
        scan_points: number of samples of the coarse scan along each ray.

    Raises:
        ValueError: on non-positive ``outer_radius``/``tol``/``scan_points``, or if the
            origin is not a member.

    """

    contains_fn: Callable[[np.ndarray], bool]
    outer_radius: float
    tol: float = 1e-9
    dim: int | None = None
    scan_points: int = 64

    def __post_init__(self) -> None:
        if not (np.isfinite(self.outer_radius) and self.outer_radius > 0):
            raise ValueError(f"outer_radius: must be finite and > 0, got {self.outer_radius}")
        if not (self.tol > 0):
            raise ValueError(f"tol: must be > 0, got {self.tol}")
        if self.scan_points < 1:
            raise ValueError(f"scan_points: must be >= 1, got {self.scan_points}")
        if self.dim is not None and not self.contains_fn(np.zeros(self.dim)):
            raise ValueError("contains_fn: the origin is not in the set, but 0 ∈ U is required")

    def contains(self, y: np.ndarray) -> bool:
        """Return ``contains_fn(y)``."""
        return bool(self.contains_fn(np.asarray(y, dtype=float)))

    def radial_limit(self, direction: np.ndarray) -> float:
        """Radial limit by coarse scan and bisection (see class docstring)."""
        d = np.asarray(direction, dtype=float)
        d = _unit(d, self.dim if self.dim is not None else (d.shape[0] if d.ndim == 1 else -1))
        if not self.contains(np.zeros_like(d)):
            raise ValueError("contains_fn: the origin is not in the set, but 0 ∈ U is required")
        lo, hi = 0.0, None
        for s in np.linspace(0.0, self.outer_radius, self.scan_points + 1)[1:]:
            if not self.contains(s * d):
                hi = float(s)
                break
            lo = float(s)
        if hi is None:
            return float(self.outer_radius)
        while hi - lo > self.tol:
            mid = 0.5 * (lo + hi)
            if self.contains(mid * d):
                lo = mid
            else:
                hi = mid
        return lo


def radial_projection(y: np.ndarray, input_set: StarShapedSet) -> np.ndarray:
    """Apply the constraint operator S_U of Assumption 1 / eq. (17) to one vector.

    Args:
        y: (d,) desired input π_i(k).
        input_set: the set U_i.

    Returns:
        S_U(y) = min(‖y‖, r(ŷ))·ŷ, a nonnegative multiple (≤ 1) of y; 0 ↦ 0. Equals y
        whenever y ∈ U and U is star-shaped with respect to the origin.

    """
    y = np.asarray(y, dtype=float)
    if y.ndim != 1:
        raise ValueError(f"y has shape {y.shape}, expected a vector; use radial_projection_batch")
    norm = float(np.linalg.norm(y))
    if norm == 0.0:
        return np.zeros_like(y)
    limit = input_set.radial_limit(y / norm)
    return y.copy() if norm <= limit else y * (limit / norm)


def radial_scaling(y: np.ndarray, input_set: StarShapedSet) -> float:
    """Return the scaling h = ‖S_U(y)‖/‖y‖ ∈ (0, 1] of eq. (19); h = 1 for y = 0."""
    y = np.asarray(y, dtype=float)
    norm = float(np.linalg.norm(y))
    if norm == 0.0:
        return 1.0
    return min(1.0, input_set.radial_limit(y / norm) / norm)


def radial_projection_batch(ys: np.ndarray, input_set: StarShapedSet) -> np.ndarray:
    """Apply :func:`radial_projection` row-wise to an (n, d) array (one row per agent)."""
    ys = np.asarray(ys, dtype=float)
    if ys.ndim != 2:
        raise ValueError(f"ys has shape {ys.shape}, expected (n, d)")
    return np.stack([radial_projection(row, input_set) for row in ys]) if len(ys) else ys.copy()


def paper_input_set() -> UnionOfBalls:
    """Return the simulation input set of §5 (reconstructed, see module docstring).

    Returns:
        U = {‖y − a‖ ≤ 1} ∪ {‖y + a‖ ≤ 1} ∪ {‖y‖ ≤ 1} in R⁵ with a = (1, 1, 0, 0, 0);
        ρ̲ = 1 (the paper's value), ρ̄ = 1 + √2.

    """
    a = np.array([1.0, 1.0, 0.0, 0.0, 0.0])
    return UnionOfBalls(centers=np.stack([a, -a, np.zeros(5)]), radii=np.ones(3))
