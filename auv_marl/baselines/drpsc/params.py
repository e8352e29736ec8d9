"""Parameters of DRPSC (Liu et al. 2025, §5.1) and the reconstructed/missing values.

Every value printed in §5.1 is here under the paper's symbol; values the paper does not
give are marked *(not in the paper)* with the choice made.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GroupGains:
    """Gains of one vehicle type (USV: k = s_k; AUV: k = A; per-LOS-error tuples are (ρ, θ, φ)).

    Attributes:
        k: k_s / k_A, linear surface gain (eq. 35).
        k1: k_1, linear reaching gain (eq. 45).
        kc: k_c, PTADS gain (eq. 38).
        iota1: ι_1, surface exponent (eq. 35).
        iota2: ι_2, reaching / PTADS exponent (eq. 38, 45).
        t_s: T_s [s] (eq. 35).
        t_c: T_c [s] (eq. 38, 45).
        sigma: σ, PTADS switching threshold (eq. 38).
        upsilon: Υ, H∞ attenuation (eq. 40–45).
        epsilon: ε (printed "s_k = 2", "A = 0.2"), H∞ performance weight K = ε s (eq. 43).
        l: l, METM smoothing width of tanh(sτ/l) (eq. 46).
        xi1: ξ₁ relative threshold (eq. 47).
        xi2: ξ₂ absolute threshold (eq. 47).
        xi3: ξ₃ memory weight (eq. 47).
        xi4: ξ₄ memory decay (eq. 47).
        theta1: Θ₁, weight of the memory offset Θ₁ξ₁κ₂τ_E(t − Λ) of eq. (46).
        theta2: Θ₂, weight of the constant offset Θ₂ξ₂ of eq. (46).
        chi_c0: χ_c(0), PTADS initial state (paper: 0.1).

    """

    k: float | tuple
    k1: float | tuple
    kc: float
    iota1: float
    iota2: float | tuple
    t_s: float
    t_c: float
    sigma: float
    upsilon: float
    epsilon: float
    l: float  # noqa: E741 (the paper's symbol)
    xi1: float
    xi2: float
    xi3: float
    xi4: float
    theta1: float
    theta2: float
    chi_c0: float = 0.1

    def arr(self, name: str) -> np.ndarray:
        """Return the named gain as a (3,) array (scalars broadcast over the three channels)."""
        return np.broadcast_to(np.asarray(getattr(self, name), float), (3,)).copy()


USV_GAINS = GroupGains(
    k=0.5, k1=0.001, kc=0.001, iota1=0.01, iota2=0.005, t_s=25.0, t_c=25.0, sigma=0.001,
    upsilon=0.1, epsilon=2.0, l=0.15, xi1=0.1, xi2=0.04, xi3=1.0, xi4=0.06,
    theta1=0.05, theta2=0.05,
)
"""§5.1 values for the USVs (Θ₂ is printed as a second "Θ₁,sk = 0.05")."""

AUV_GAINS = GroupGains(
    k=0.01, k1=(0.01, 0.1, 0.1), kc=0.01, iota1=0.01, iota2=(0.17, 0.1, 0.005), t_s=25.0,
    t_c=25.0, sigma=0.2, upsilon=0.1, epsilon=0.2, l=0.1, xi1=0.005, xi2=0.0002, xi3=0.2,
    xi4=0.05, theta1=0.01, theta2=0.1,
)
"""§5.1 values for the AUV."""

MEMORY_S = 1.0
"""Λ [s] of eq. (47) *(not in the paper; 1 s = 100 samples)*."""

CARROT_M = 1.0
"""Δ [m], LOS carrot distance of the AUV *(not in the paper; see vehicles.py)*."""

PTSO = {"iota_o1": 0.1, "iota_o2": 0.02, "t_ob": 5.0, "g1": 0.1, "g2": 0.05}
"""§5.1 distributed PTSO parameters (eq. 19)."""

# §5.1 initial observer states, follower order [AUV, USV1..USV4], columns
# [x̂, ŷ, ẑ, ψ̂, x̂̇, ŷ̇, ẑ̇, ψ̂̇]. z is up here (the leader is at z = −10 − 0.1 t), so the AUV's
# printed ẑ = 9.5 is −9.5 and its printed ż̂ = 0.2 (depth rate) is −0.2. The USVs' printed
# triples are [x̂, ŷ, ψ̂] and [x̂̇, ŷ̇, ψ̂̇]; their ẑ, ż̂ (unused by a surface vessel but relayed
# to the AUV) start at the AUV's values; the AUV's ψ̂, ψ̂̇ (not printed) start at 0.
PAPER_INITIAL_ESTIMATES = np.array([
    [7.03, 0.0, -9.5, 0.0, 1.0, 0.8, -0.2, 0.0],
    [8.3, 0.98, -9.5, 1.1, 1.0, 1.0, -0.2, 0.45],
    [9.0, 1.1, -9.5, 1.0, 0.82, 0.95, -0.2, 0.6],
    [7.0, 1.0, -9.5, 0.1, 0.9, 0.8, -0.2, 0.7],
    [7.0, 1.2, -9.5, 0.12, 0.7, 0.8, -0.2, 0.4],
])
