"""Universal time-varying asymmetric barrier function (UTABF, [PT-ADRC], eq. (6)–(9)).

For a constrained output x with −x̲(t) < x < x̄(t) (per component κ), eq. (6) reads, as
reconstructed (the conversion lost the fraction bars and the factor placement):

    S = ½ (x̲ x + X̲²) / (x̲ + x)  +  ½ (x̄ x − X̄²) / (x̄ − x)

with constants X̲, X̄ > 0, x̲² > X̲², x̄² > X̄². S → −∞ as x → −x̲ and S → +∞ as x → x̄, so a
bounded S keeps x strictly inside. **Reconstruction:** the factor ½ is ours: without it the
printed Remark 1 limit (S → x as x̲, x̄ → ∞) would be 2x; with it, Remark 1 holds exactly
and eq. (7)'s Γ, ρ keep the printed numerators. Differentiating (eq. (7)):

    Ṡ = Γ ẋ + ρ,
    Γ = ½ (x̲² − X̲²) / (x̲ + x)²  +  ½ (x̄² − X̄²) / (x̄ − x)²          (> 0)
    ρ = ½ ẋ̲ (x² − X̲²) / (x̲ + x)²  +  ½ x̄̇ (X̄² − x²) / (x̄ − x)²

"Universal": only x̲ + x > 0 and x̄ − x > 0 are needed, so a bound may have either sign (the
paper's x-upper bound 2 sin(0.02t) − 15 is negative). Infinite bounds give S = x, Γ = 1,
ρ = 0 (Remark 1), used for unconstrained components.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SinusoidalBounds:
    """Time-varying output bounds −x̲(t) < x < x̄(t), built from a sin(ω t) ([PT-ADRC]).

    x̲(t) = lower_const − amplitude·sin(ω t) and x̄(t) = upper_const + amplitude·sin(ω t), per
    component, so the whole admissible tube moves by amplitude·sin(ω t). A component whose
    two constants are ``inf`` is unconstrained (Remark 1: the UTABF is the identity there).

    Attributes:
        lower_const: (3,) constant part of x̲ [m] (the lower bound is −x̲).
        upper_const: (3,) constant part of x̄ [m].
        amplitude: Amplitude of the moving part [m].
        omega: Its angular rate [rad/s].
        margin_lower: (3,) X̲ of eq. (6) [m].
        margin_upper: (3,) X̄ of eq. (6) [m].

    """

    lower_const: tuple = (45.0, 12.0, 17.0)
    upper_const: tuple = (-15.0, 10.0, 2.0)
    amplitude: float = 2.0
    omega: float = 0.02
    margin_lower: tuple = (0.5, 0.5, 0.5)
    margin_upper: tuple = (0.5, 0.5, 0.5)

    def at(self, t: float, xp=np) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(x̲, x̄, ẋ̲, x̄̇) at time ``t`` [s], each (3,) (``xp``: numpy or ``jax.numpy``)."""
        s, c = xp.sin(self.omega * t), xp.cos(self.omega * t)
        low = np.asarray(self.lower_const, float) - self.amplitude * s
        up = np.asarray(self.upper_const, float) + self.amplitude * s
        rate = self.amplitude * self.omega * c
        finite_low = np.isfinite(np.asarray(self.lower_const, float))
        finite_up = np.isfinite(np.asarray(self.upper_const, float))
        return low, up, xp.where(finite_low, -rate, 0.0), xp.where(finite_up, rate, 0.0)

    def interval(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) = (−x̲(t), x̄(t)), each (3,) [m]."""
        low, up, _, _ = self.at(t)
        return -low, up

    def violated(self, x: np.ndarray, t: float) -> np.ndarray:
        """(..., 3) bool: x outside the open interval (−x̲(t), x̄(t))."""
        lower, upper = self.interval(t)
        return (x <= lower) | (x >= upper)


UNBOUNDED = SinusoidalBounds(
    lower_const=(np.inf,) * 3, upper_const=(np.inf,) * 3, amplitude=0.0,
    margin_lower=(0.0,) * 3, margin_upper=(0.0,) * 3,
)
"""No output constraint: the UTABF is the identity (Remark 1)."""


def utabf_images(x, low, up, low_rate, up_rate, margin_low, margin_up, xp=np) -> tuple:
    """(S, Γ, ρ, inside) of eq. (6)–(7), element-wise over the last axis (3 components).

    The pure form of :func:`utabf` (same arguments, array namespace ``xp``): it does not
    check, and ``inside`` (..., 3) bool says where x is strictly inside the bounds (S is
    meaningless elsewhere).
    """
    x = np.asarray(x, dtype=float) if xp is np else xp.asarray(x)
    free = ~(xp.isfinite(low) & xp.isfinite(up))
    lo = xp.where(free, 1.0, low)
    hi = xp.where(free, 1.0, up)
    ml = xp.where(free, 0.0, margin_low)
    mu = xp.where(free, 0.0, margin_up)
    a = lo + x
    b = hi - x
    inside = free | ((a > 0) & (b > 0))
    a = xp.where(free, 1.0, a)
    b = xp.where(free, 1.0, b)
    s = 0.5 * (lo * x + ml**2) / a + 0.5 * (hi * x - mu**2) / b
    gamma = 0.5 * (lo**2 - ml**2) / a**2 + 0.5 * (hi**2 - mu**2) / b**2
    rho = 0.5 * low_rate * (x**2 - ml**2) / a**2 + 0.5 * up_rate * (mu**2 - x**2) / b**2
    return (xp.where(free, x, s), xp.where(free, 1.0, gamma), xp.where(free, 0.0, rho), inside)


def utabf(x: np.ndarray, low: np.ndarray, up: np.ndarray, low_rate: np.ndarray,
          up_rate: np.ndarray, margin_low: np.ndarray, margin_up: np.ndarray,
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S, Γ, ρ) of eq. (6)–(7), element-wise over the last axis (3 components), checked.

    Args:
        x: (..., 3) constrained output (x_{i,1} = η̄_i − δ_i) [m].
        low: (3,) x̲ (lower bound is −x̲); ``inf`` together with ``up = inf``: unconstrained.
        up: (3,) x̄.
        low_rate: (3,) dx̲/dt.
        up_rate: (3,) dx̄/dt.
        margin_low: (3,) X̲.
        margin_up: (3,) X̄.

    Raises:
        ValueError: if x is not strictly inside the bounds (S undefined), or a margin
            violates x̲² > X̲², x̄² > X̄².

    """
    check_margins(low, up, margin_low, margin_up)
    s, gamma, rho, inside = utabf_images(x, low, up, low_rate, up_rate, margin_low, margin_up)
    if not np.all(inside):
        raise ValueError(f"UTABF: output {x} outside the bounds (-{low}, {up})")
    return s, gamma, rho


def check_margins(low, up, margin_low, margin_up) -> None:
    """Raise ValueError unless x̲² > X̲² and x̄² > X̄² on every constrained component."""
    free = ~(np.isfinite(low) & np.isfinite(up))
    lo, hi = np.where(free, 1.0, low), np.where(free, 1.0, up)
    ml, mu = np.where(free, 0.0, margin_low), np.where(free, 0.0, margin_up)
    if np.any(~free & ((lo**2 <= ml**2) | (hi**2 <= mu**2))):
        raise ValueError(f"UTABF: need x̲² > X̲² and x̄² > X̄² (x̲={low}, x̄={up})")
