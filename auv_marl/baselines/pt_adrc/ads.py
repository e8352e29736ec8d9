"""Predefined-time auxiliary dynamic system (ADS) for input saturation (Yao et al., eq. (21)–(22)).

With Δτ = τ − τ_c (applied minus commanded input, zero when unsaturated):

    ϖ̇ = −κ₂ ϖ − φ(ϖ) + Δτ − W(ϖ)
    φ(ϖ) = (e₂ᵀ M̄⁻¹ Δτ + ½ ‖Δτ‖²) ϖ / ‖ϖ‖²   if ‖ϖ‖ ≥ σ,   0 otherwise
    W(ϖ) = k_pt (β₁ sig^{1−h}(ϖ) + 3^{h/2} β₂ sig^{1+h}(ϖ))

(k_pt = π/(h T_c √(β₁β₂)); signs reconstructed so that ϖᵀφ cancels the cross term
e₂ᵀ M̄⁻¹ Δτ in V̇₂ of eq. (23) when ‖ϖ‖ ≥ σ). ϖ enters the command law (25) as +κ_S ϖ: when
the command saturates high, Δτ < 0 drives ϖ < 0 and pulls the command back (anti-windup).
**Discretization.** Δτ and e₂ are held over the control step (zero-order hold), split into
``substeps`` sub-steps. Per sub-step the non-switching part −κ₂ϖ + Δτ − W(ϖ) is advanced by
forward Euler and the switching term φ by its *exact* flow: with c = e₂ᵀM̄⁻¹Δτ + ½‖Δτ‖²
held, ϖ̇ = −φ(ϖ) = −c ϖ/‖ϖ‖² keeps the direction of ϖ and changes ‖ϖ‖² at the constant
rate −2c, and it stops at the sphere ‖ϖ‖ = σ where φ switches off (eq. (22)); so

    ‖ϖ‖² ← max(‖ϖ‖² − 2 c h, σ²)   (direction kept; only while ‖ϖ‖ ≥ σ).

φ is stiff: under heavy saturation c/‖ϖ‖ ≫ 1/h (‖Δτ‖ ~ 10⁴ gives a rate ~ 10⁶ at ‖ϖ‖ = σ),
and a forward-Euler step of it overshoots through the origin, flipping the sign of ϖ and
growing ‖ϖ‖ without bound — the opposite of the bounded ϖ that the analysis of eq. (23)
(case ‖ϖ‖ ≥ σ) and Remark 4 rely on. The exact flow keeps ϖ, and thus the κ_S ϖ term of
eq. (25), bounded (‖ϖ‖ ≈ σ while deeply saturated).

:func:`ads_update` is the pure, batched step (array namespace ``xp``);
:class:`AuxiliarySystem` holds one agent's ϖ over it.
"""

from __future__ import annotations

import numpy as np

from auv_marl.baselines.pt_adrc.terms import as_float, pt_term


class AuxiliarySystem:
    """ADS state ϖ (3,) of one agent.

    Args:
        kappa2: κ₂ > 0 (Table 4: 1).
        sigma: σ > 0, switching radius of φ (Table 4: 20).
        pt_gain: k_pt of W (0 gives the plain linear ADS, used by the ADRC comparator).
        h: Exponent of W.
        beta1: β₁ of W.
        beta2: β₂ of W.
        inv_mass: (3,) nominal M̄⁻¹ diagonal.
        substeps: Euler sub-steps per control step.

    """

    def __init__(self, kappa2: float, sigma: float, pt_gain: float, h: float, beta1: float,
                 beta2: float, inv_mass: np.ndarray, substeps: int = 2) -> None:
        self.kappa2, self.sigma, self.pt_gain = kappa2, sigma, pt_gain
        self.h, self.beta1, self.beta2 = h, beta1, beta2
        self.inv_mass = np.asarray(inv_mass, dtype=float)
        self.substeps = substeps
        self.state = np.zeros(3)

    def reset(self) -> None:
        """ϖ = 0."""
        self.state = np.zeros(3)

    def rate(self, varpi: np.ndarray, delta_tau: np.ndarray, e2: np.ndarray) -> np.ndarray:
        """ϖ̇ of eq. (21)."""
        norm2 = float(varpi @ varpi)
        if norm2 >= self.sigma**2:
            coupling = float(e2 @ (self.inv_mass * delta_tau)) + 0.5 * float(delta_tau @ delta_tau)
            phi = coupling * varpi / norm2
        else:
            phi = np.zeros(3)
        w = self.pt_gain * pt_term(varpi, self.h, self.beta1, self.beta2)
        return -self.kappa2 * varpi - phi + delta_tau - w

    def update(self, delta_tau: np.ndarray, e2: np.ndarray, dt: float) -> np.ndarray:
        """Advance ϖ by ``dt`` (split scheme of the module docstring); return the new ϖ."""
        self.state = ads_update(self.kappa2, self.sigma, self.pt_gain, self.h, self.beta1,
                                self.beta2, self.inv_mass, self.substeps, self.state,
                                delta_tau, e2, dt)
        return self.state.copy()


def _dot(a, b, xp):
    """(...) inner products over the last axis (one BLAS dot per pair under numpy)."""
    return xp.matmul(a[..., None, :], b[..., :, None])[..., 0, 0]


def ads_update(kappa2: float, sigma: float, pt_gain: float, h: float, beta1: float,
               beta2: float, inv_mass, substeps: int, varpi, delta_tau, e2, dt: float,
               xp=np):
    """ADS states ϖ (..., 3) advanced by ``dt`` (eq. (21)–(22)), batched over leading axes.

    The split scheme of the module docstring; parameters as :class:`AuxiliarySystem`'s, with
    ``varpi`` the state, Δτ = ``delta_tau``, e₂ = ``e2`` held over ``dt`` and ``xp`` the array
    namespace.
    """
    step = dt / substeps
    delta_tau, e2 = as_float(delta_tau, xp), as_float(e2, xp)
    coupling = _dot(e2, inv_mass * delta_tau, xp) + 0.5 * _dot(delta_tau, delta_tau, xp)
    sigma2 = sigma**2
    for _ in range(substeps):
        smooth = (-kappa2 * varpi + delta_tau
                  - pt_gain * pt_term(varpi, h, beta1, beta2, xp=xp))
        varpi = varpi + step * smooth
        norm2 = _dot(varpi, varpi, xp)
        outside = norm2 >= sigma2  # exact flow of −φ: ‖ϖ‖² moves at −2c, down to σ² at most
        target = xp.maximum(norm2 - 2.0 * coupling * step, sigma2)
        scale = xp.sqrt(target / xp.where(outside, norm2, 1.0))
        varpi = xp.where(outside[..., None], varpi * scale[..., None], varpi)
    return varpi
