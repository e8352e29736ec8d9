"""Fixed-time tracking differentiator and fixed-time ESO (Yao et al., JMSE 2025, eqs. (20), (24)).

FxTD, eq. (20) (signs reconstructed as the standard fixed-time TD):

    φ̇₁ = −λ₁ sig^{p₁}(φ₁ − α) − λ₂ sig^{q₁}(φ₁ − α) + φ₂
    φ̇₂ = −λ₃ sig^{p₂}(φ₁ − α) − λ₄ sig^{q₂}(φ₁ − α),   p₂ = p₁/(2 − p₁), q₂ = 2q₁ − 1

φ₁ → α, φ₂ → α̇ (used in the command law instead of differentiating α, Remark 3).

FxESO, eq. (24), for x₂ = ν̄ with ẋ₂ = F + M̄⁻¹ τ̄ (F: lumped unknown dynamics, M̄ nominal):

    x̂̇₂ = F̂ + M̄⁻¹ τ̄ − K₁ sig^{ς₁}(x̃) − K₂ sig^{ς₂}(x̃),          x̃ = x̂₂ − x₂
    F̂̇  = −K₃ sig^{2ς₁−1}(x̃) − K₄ sig^{2ς₂−1}(x̃) − K₀ sign(x̃)

(the printed "F_i" in the first line is F̂_i; signs reconstructed). Both are discretized by
forward Euler with ``substeps`` sub-steps per control step, the input held (zero-order hold).

**FxTD step size.** The q-terms (q₁ = 5/3, q₂ = 7/3 > 1) that give the TD its fixed-time
convergence from *large* errors are stiff there: the local rate of the error dynamics is
about λ₂q₁|e|^{q₁−1} + (λ₄q₂|e|^{q₂−1})^{1/2}, which exceeds the stability limit 2/h of a
fixed Euler step once |φ₁ − α| reaches ~10² (Table 4 TD ×4, h = 2.5 ms), and the discrete TD
then diverges (overflow) where the continuous one converges. :meth:`FixedTimeTD.update`
therefore shortens the sub-step so that h·rate ≤ ``TD_STEP_RATE`` (it equals the fixed
``dt/substeps`` whenever the error is moderate, i.e. the scheme is unchanged there).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from auv_marl.baselines.pt_adrc.terms import sig

TD_STEP_RATE = 0.5  # largest h × local rate of an FxTD sub-step (see the module docstring)
TD_MAX_SUBSTEPS = 10_000  # per control step; only reached by a diverging input α


@dataclass(frozen=True)
class TDGains:
    """FxTD gains (Table 4): λ₁..λ₄ = 1, 4, 8, 24; p₁ = 5/7, q₁ = 5/3 (p₂ = 5/9, q₂ = 7/3)."""

    lam1: float = 1.0
    lam2: float = 4.0
    lam3: float = 8.0
    lam4: float = 24.0
    p1: float = 5.0 / 7.0
    q1: float = 5.0 / 3.0

    @property
    def p2(self) -> float:
        """p₂ = p₁ / (2 − p₁)."""
        return self.p1 / (2.0 - self.p1)

    @property
    def q2(self) -> float:
        """q₂ = 2 q₁ − 1."""
        return 2.0 * self.q1 - 1.0

    def time_scaled(self, factor: float) -> TDGains:
        """The same TD running ``factor`` times faster: λ₁, λ₂ × factor; λ₃, λ₄ × factor².

        With e = φ₁ − α and w = φ₂ − α̇ (α̈ neglected), e_c(t) = e(factor·t) and
        w_c(t) = factor·w(factor·t) solve the scaled TD exactly, so every convergence time of
        the TD is divided by ``factor`` (the paper's "adjust the TD parameters so that
        T_td < T_p", Remark 5, done by one number). Exponents are unchanged.
        """
        if not factor > 0:
            raise ValueError(f"factor: expected > 0, got {factor}")
        return replace(self, lam1=self.lam1 * factor, lam2=self.lam2 * factor,
                       lam3=self.lam3 * factor**2, lam4=self.lam4 * factor**2)


class FixedTimeTD:
    """FxTD of eq. (20) for a vector signal α (state φ₁, φ₂)."""

    def __init__(self, gains: TDGains, dim: int = 3, substeps: int = 4) -> None:
        self.gains, self.substeps = gains, substeps
        self.phi1 = np.zeros(dim)
        self.phi2 = np.zeros(dim)

    def reset(self, alpha: np.ndarray) -> None:
        """Start at φ₁ = α, φ₂ = 0 (no initial peaking)."""
        self.phi1 = np.array(alpha, dtype=float)
        self.phi2 = np.zeros_like(self.phi1)

    def _rate(self, err: np.ndarray) -> float:
        """Local rate [1/s] of the q-terms at error ``err`` (see the module docstring)."""
        g = self.gains
        mag = float(np.max(np.abs(err)))
        if mag == 0.0:
            return 0.0
        return (g.lam2 * g.q1 * mag ** (g.q1 - 1.0)
                + np.sqrt(g.lam4 * g.q2 * mag ** (g.q2 - 1.0)))

    def update(self, alpha: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance by ``dt`` with α held; return (φ₁, φ₂) ≈ (α, α̇).

        Euler sub-steps of ``dt/substeps``, shortened where the error is large so that
        h·rate ≤ ``TD_STEP_RATE`` (module docstring).

        Raises:
            FloatingPointError: if α or the TD state is not finite, or the step needs more
                than ``TD_MAX_SUBSTEPS`` sub-steps.

        """
        g = self.gains
        alpha = np.asarray(alpha, dtype=float)
        if not (np.all(np.isfinite(alpha)) and np.all(np.isfinite(self.phi1))
                and np.all(np.isfinite(self.phi2))):
            raise FloatingPointError(f"FxTD: non-finite input α = {alpha} or state")
        base = dt / self.substeps
        left, count = dt, 0
        while left > 1e-12 * dt:
            err = self.phi1 - alpha
            rate = self._rate(err)
            h = min(base, left, TD_STEP_RATE / rate if rate > 0.0 else base)
            d1 = -g.lam1 * sig(err, g.p1) - g.lam2 * sig(err, g.q1) + self.phi2
            d2 = -g.lam3 * sig(err, g.p2) - g.lam4 * sig(err, g.q2)
            self.phi1 = self.phi1 + h * d1
            self.phi2 = self.phi2 + h * d2
            left -= h
            count += 1
            if count > TD_MAX_SUBSTEPS:
                raise FloatingPointError(f"FxTD: more than {TD_MAX_SUBSTEPS} sub-steps "
                                         f"(|φ₁ − α| = {np.max(np.abs(err)):.3g})")
        return self.phi1.copy(), self.phi2.copy()


@dataclass(frozen=True)
class ESOGains:
    """FxESO gains (Table 4): K₁ = K₂ = 1, K₃ = K₄ = 10, K₀ = 0.8, ς₁ = 0.72, ς₂ = 1.39."""

    k0: float = 0.8
    k1: float = 1.0
    k2: float = 1.0
    k3: float = 10.0
    k4: float = 10.0
    s1: float = 0.72
    s2: float = 1.39


class FixedTimeESO:
    """FxESO of eq. (24): estimates x₂ = ν̄ and the lumped dynamics F (nominal M̄ only)."""

    def __init__(self, gains: ESOGains, inv_mass: np.ndarray, substeps: int = 1) -> None:
        self.gains, self.substeps = gains, substeps
        self.inv_mass = np.asarray(inv_mass, dtype=float)
        self.x_hat = np.zeros_like(self.inv_mass)
        self.f_hat = np.zeros_like(self.inv_mass)

    def reset(self, x2: np.ndarray) -> None:
        """x̂₂ = x₂, F̂ = 0."""
        self.x_hat = np.array(x2, dtype=float)
        self.f_hat = np.zeros_like(self.x_hat)

    @property
    def error(self) -> np.ndarray:
        """Last x̃ = x̂₂ − x₂ (after :meth:`correct`)."""
        return self._x_tilde

    def predict(self, x2: np.ndarray, tau: np.ndarray, dt: float) -> None:
        """Advance (x̂₂, F̂) over one step from the measurement x₂ and applied input τ̄."""
        g = self.gains
        h = dt / self.substeps
        for _ in range(self.substeps):
            xt = self.x_hat - x2
            dx = (self.f_hat + self.inv_mass * tau - g.k1 * sig(xt, g.s1) - g.k2 * sig(xt, g.s2))
            df = (-g.k3 * sig(xt, 2 * g.s1 - 1) - g.k4 * sig(xt, 2 * g.s2 - 1)
                  - g.k0 * np.sign(xt))
            self.x_hat = self.x_hat + h * dx
            self.f_hat = self.f_hat + h * df

    def correct(self, x2: np.ndarray) -> np.ndarray:
        """Record the new measurement; return F̂."""
        self._x_tilde = self.x_hat - x2
        return self.f_hat.copy()
