"""Virtual law (14) and command law (25) of PT-ADRC, and the two comparators ([PT-ADRC]).

One parametrization covers the three controllers of the paper's §4:

    α = Π⁻¹ [−k_v (β₁ D(e₁) + 3^{h/2} β₂ sig^{1+h}(e₁)) − κ₁ e₁ − ζ] / (d_i + a_i0)     (14)
    τ_c = M̄ [−k_c (β₁ sig^{1−h}(e₂) + 3^{h/2} β₂ sig^{1+h}(e₂)) − κ₃ e₂ − F̂ + φ₂
             − (d_i + a_i0) Πᵀ e₁ + κ_S ϖ]                                              (25)

with e₂ = ν̄ − α, D of eq. (15), F̂ from the FxESO, φ₂ ≈ α̇ from the FxTD, ϖ from the ADS.

- ``pt_adrc`` (proposed): k_v = k_c = π/(h T_c √(β₁β₂)), κ₁ = 2, κ₃ = 4 (Table 4);
- ``fixed_time`` ([53]): k_v = k_c = 1 (the same terms without the predefined-time factor);
- ``adrc`` ([49]): k_v = k_c = 0, κ₁ = 9, κ₃ = 14.

Signs reconstructed (the conversion lost the minus signs) from the Lyapunov steps (13), (26):
α cancels ζ and makes V̇₁ negative; τ_c cancels F̂ − α̇ and the cross term e₁ᵀ(d+a)Π e₂.
Both laws are batched over leading axes (array namespace ``xp``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auv_marl.baselines.pt_adrc.terms import pt_term


@dataclass(frozen=True)
class LawGains:
    """Gains of eqs. (14), (25) (Table 4 defaults: the proposed PT-ADRC with T_c = 6 s).

    Attributes:
        k_virtual: k_v, factor of the nonlinear terms of (14) (PT: π/(h T_c √(β₁β₂))).
        k_command: k_c, factor of the nonlinear terms of (25).
        h: Exponent, 0 < h < 1 (1/11).
        beta1: β₁ (1).
        beta2: β₂ (9).
        epsilon1: ε₁ of eq. (15) (0.02).
        kappa1: κ₁ (2; ADRC: 9).
        kappa3: κ₃ (4; ADRC: 14).
        kappa_s: κ_S, weight of ϖ in (25) (0.1).

    """

    k_virtual: float
    k_command: float
    h: float = 1.0 / 11.0
    beta1: float = 1.0
    beta2: float = 9.0
    epsilon1: float = 0.02
    kappa1: float = 2.0
    kappa3: float = 4.0
    kappa_s: float = 0.1


def virtual_law(gains: LawGains, e1: np.ndarray, zeta: np.ndarray, pi: np.ndarray,
                weight, xp=np) -> np.ndarray:
    """α (..., 3) = desired [u, q, r] of eq. (14) (batched over leading axes)."""
    g = gains
    nonlinear = g.k_virtual * pt_term(e1, g.h, g.beta1, g.beta2, g.epsilon1, xp)
    rhs = -nonlinear - g.kappa1 * e1 - zeta
    return xp.linalg.solve(pi, rhs[..., None])[..., 0] / xp.asarray(weight)[..., None]


def command_law(gains: LawGains, mass: np.ndarray, e1: np.ndarray, e2: np.ndarray,
                pi: np.ndarray, weight, f_hat: np.ndarray, alpha_dot: np.ndarray,
                varpi: np.ndarray, xp=np) -> np.ndarray:
    """τ_c (..., 3) = [τ_u, τ_q, τ_r] of eq. (25), before saturation [N, N·m, N·m]."""
    g = gains
    nonlinear = g.k_command * pt_term(e2, g.h, g.beta1, g.beta2, xp=xp)
    coupling = xp.matmul(xp.asarray(weight)[..., None, None] * xp.swapaxes(pi, -1, -2),
                         e1[..., None])[..., 0]
    accel = (-nonlinear - g.kappa3 * e2 - f_hat + alpha_dot - coupling + g.kappa_s * varpi)
    return (np.asarray(mass, dtype=float) if xp is np else xp.asarray(mass)) * accel
