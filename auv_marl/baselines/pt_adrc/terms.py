"""Scalar building blocks of the PT-ADRC laws ([PT-ADRC]; Yao et al., JMSE 2025, 13, 1607).

- ``sig(x, g) = |x|^g sign(x)`` (the paper's Notation), element-wise;
- :func:`pt_gain` — the predefined-time factor π / (h T_c √(β₁β₂)) of Lemma 2 with μ = h;
- :func:`piecewise_d` — the singularity-free D term of eq. (15);
- :func:`pt_term` — the bracket ``β₁ sig^{1−h}(x) + 3^{h/2} β₂ sig^{1+h}(x)`` of eqs. (14),
  (21) and (25) (with ``sig^{1−h}`` replaced by eq. (15) in the virtual law).

All are element-wise and take an array namespace ``xp`` (numpy or ``jax.numpy``).

Reconstruction of eq. (15): the conversion prints ς₁ = 3/2 ε₁^{−1/2}, ς₂ = −1/2 ε₁^{−3/2},
the coefficients for an exponent 1 − h = 1/2. For the paper's h = 1/11 we use the general
C¹ matching of ``ς₁ x + ς₂ sig²(x)`` to ``sig^{1−h}(x)`` at |x| = ε₁:
ς₁ = (1 + h) ε₁^{−h}, ς₂ = −h ε₁^{−(1+h)}, which reduce to the printed values at h = 1/2.
"""

from __future__ import annotations

import math

import numpy as np


def as_float(x, xp=np):
    """``x`` as a float array of ``xp`` (float64 under numpy; JAX keeps its default float)."""
    return np.asarray(x, dtype=float) if xp is np else xp.asarray(x)


def sig(x: np.ndarray, g: float, xp=np) -> np.ndarray:
    """Element-wise ``|x|^g sign(x)`` (0 at 0 for every g > 0)."""
    x = as_float(x, xp)
    return xp.copysign(xp.abs(x) ** g, x) * (x != 0.0)


def pt_gain(h: float, t_c: float, beta1: float, beta2: float) -> float:
    """Predefined-time factor π / (h T_c √(β₁β₂)) (Lemma 2 with μ = h, eq. (14)).

    Args:
        h: Exponent 0 < h < 1.
        t_c: Predefined-time parameter T_c > 0 [s]; the settling bound is T_p < 2 T_c.
        beta1: β₁ > 0.
        beta2: β₂ > 0.

    """
    if not 0.0 < h < 1.0:
        raise ValueError(f"h: expected 0 < h < 1, got {h}")
    for name, value in (("T_c", t_c), ("beta1", beta1), ("beta2", beta2)):
        if not value > 0.0:
            raise ValueError(f"{name}: expected > 0, got {value}")
    return math.pi / (h * t_c * math.sqrt(beta1 * beta2))


def piecewise_coefficients(h: float, eps: float) -> tuple[float, float]:
    """(ς₁, ς₂) of eq. (15), C¹ match at |x| = ε₁ (see the module docstring)."""
    if not eps > 0.0:
        raise ValueError(f"epsilon1: expected > 0, got {eps}")
    return (1.0 + h) * eps ** (-h), -h * eps ** (-(1.0 + h))


def piecewise_d(x: np.ndarray, h: float, eps: float, xp=np) -> np.ndarray:
    """Eq. (15): ``sig^{1−h}(x)`` for |x| ≥ ε₁, ``ς₁ x + ς₂ sig²(x)`` for |x| < ε₁.

    Continuous with a continuous first derivative, and differentiable at 0 (unlike
    ``sig^{1−h}``), so α̇ exists (Remark 3).
    """
    x = as_float(x, xp)
    s1, s2 = piecewise_coefficients(h, eps)
    inner = s1 * x + s2 * sig(x, 2.0, xp)
    return xp.where(xp.abs(x) >= eps, sig(x, 1.0 - h, xp), inner)


def pt_term(x: np.ndarray, h: float, beta1: float, beta2: float,
            eps: float | None = None, xp=np) -> np.ndarray:
    """``β₁ D(x) + 3^{h/2} β₂ sig^{1+h}(x)``; D = eq. (15) if ``eps`` is given, else sig^{1−h}.

    The factor 3^{h/2} comes from Lemma 1 with three components (it turns
    eᵀ sig^{1+h}(e) into a bound on V^{1+h/2}).
    """
    low = sig(x, 1.0 - h, xp) if eps is None else piecewise_d(x, h, eps, xp)
    return beta1 * low + 3.0 ** (h / 2.0) * beta2 * sig(x, 1.0 + h, xp)
