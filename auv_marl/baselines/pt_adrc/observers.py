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

**Pure, batched form.** :func:`td_update` and :func:`eso_predict` advance a batch of agents
(leading axes) in an array namespace ``xp``; the classes hold one agent's state over them.
The FxTD's sub-step count differs between agents: every agent runs its own sequence of
sub-steps (the arithmetic of one agent alone), masked once its step is done, in a loop that
ends when all are done — a Python loop under numpy, ``jax.lax.while_loop`` under JAX.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from auv_marl.baselines.pt_adrc.terms import as_float, sig
from auv_marl.functional import jax_namespace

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

    def update(self, alpha: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance by ``dt`` with α held; return (φ₁, φ₂) ≈ (α, α̇).

        Euler sub-steps of ``dt/substeps``, shortened where the error is large so that
        h·rate ≤ ``TD_STEP_RATE`` (module docstring; :func:`td_update`).

        Raises:
            FloatingPointError: if α or the TD state is not finite, or the step needs more
                than ``TD_MAX_SUBSTEPS`` sub-steps.

        """
        alpha = np.asarray(alpha, dtype=float)
        if not (np.all(np.isfinite(alpha)) and np.all(np.isfinite(self.phi1))
                and np.all(np.isfinite(self.phi2))):
            raise FloatingPointError(f"FxTD: non-finite input α = {alpha} or state")
        phi1, phi2, count = td_update(self.gains, self.phi1, self.phi2, alpha, dt,
                                      self.substeps)
        if count > TD_MAX_SUBSTEPS:
            raise FloatingPointError(f"FxTD: more than {TD_MAX_SUBSTEPS} sub-steps "
                                     f"(|φ₁ − α| = {np.max(np.abs(phi1 - alpha)):.3g})")
        self.phi1, self.phi2 = phi1, phi2
        return self.phi1.copy(), self.phi2.copy()


def td_rate(gains: TDGains, err, xp=np):
    """(...) local rate [1/s] of the q-terms at errors ``err`` (..., d) (module docstring)."""
    g = gains
    mag = xp.max(xp.abs(err), axis=-1)
    rate = (g.lam2 * g.q1 * mag ** (g.q1 - 1.0)
            + xp.sqrt(g.lam4 * g.q2 * mag ** (g.q2 - 1.0)))
    return xp.where(mag == 0.0, 0.0, rate)


def td_update(gains: TDGains, phi1, phi2, alpha, dt: float, substeps: int = 4, xp=np,
              active=None) -> tuple:
    """Advance FxTDs (eq. (20)) by ``dt`` with α held: ``(φ₁, φ₂, sub-steps per agent)``.

    Args:
        gains: FxTD gains.
        phi1: (..., d) φ₁.
        phi2: (..., d) φ₂.
        alpha: (..., d) the held input α.
        dt: Control step [s].
        substeps: Nominal sub-steps (length ``dt/substeps``, shortened where
            h·rate > ``TD_STEP_RATE``).
        xp: Array namespace.
        active: (...) bool, the agents to advance (default all); the others keep their state.

    Each agent's sub-steps stop when its step is done, or after ``TD_MAX_SUBSTEPS + 1``
    sub-steps (the count then exceeds ``TD_MAX_SUBSTEPS``: a diverging input).
    """
    g = gains
    phi1, phi2, alpha = as_float(phi1, xp), as_float(phi2, xp), as_float(alpha, xp)
    base = dt / substeps
    shape = phi1.shape[:-1]
    done_below = 1e-12 * dt
    left = xp.full(shape, dt) if xp is np else xp.full(shape, dt, dtype=phi1.dtype)
    count = xp.zeros(shape, dtype=int) if xp is np else xp.zeros(shape, dtype=xp.int32)
    if active is not None:
        left = xp.where(active, left, 0.0)

    def running(carry):
        left, count = carry[2], carry[3]
        return (left > done_below) & (count <= TD_MAX_SUBSTEPS)

    def body(carry):
        phi1, phi2, left, count = carry
        run = running(carry)
        err = phi1 - alpha
        rate = td_rate(g, err, xp)
        limit = TD_STEP_RATE / xp.where(rate > 0.0, rate, 1.0)
        h = xp.minimum(xp.minimum(base, left), xp.where(rate > 0.0, limit, base))
        d1 = -g.lam1 * sig(err, g.p1, xp) - g.lam2 * sig(err, g.q1, xp) + phi2
        d2 = -g.lam3 * sig(err, g.p2, xp) - g.lam4 * sig(err, g.q2, xp)
        step = run[..., None]
        return (xp.where(step, phi1 + h[..., None] * d1, phi1),
                xp.where(step, phi2 + h[..., None] * d2, phi2),
                xp.where(run, left - h, left), count + run)

    carry = (phi1, phi2, left, count)
    if xp is np:
        while np.any(running(carry)):
            carry = body(carry)
    else:
        jax, _ = jax_namespace()
        carry = jax.lax.while_loop(lambda c: xp.any(running(c)), body, carry)
    return carry[0], carry[1], carry[3]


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
        self.x_hat, self.f_hat = eso_predict(self.gains, self.inv_mass, self.x_hat, self.f_hat,
                                             x2, tau, dt, self.substeps)

    def correct(self, x2: np.ndarray) -> np.ndarray:
        """Record the new measurement; return F̂."""
        self._x_tilde = self.x_hat - x2
        return self.f_hat.copy()


def eso_predict(gains: ESOGains, inv_mass, x_hat, f_hat, x2, tau, dt: float,
                substeps: int = 1, xp=np) -> tuple:
    """FxESOs (eq. (24)) over one step, input held: the new ``(x̂₂, F̂)``, each (..., d).

    Args:
        gains: FxESO gains.
        inv_mass: (..., d) nominal M̄⁻¹ diagonal.
        x_hat: (..., d) x̂₂.
        f_hat: (..., d) F̂.
        x2: (..., d) the measurement x₂ = ν̄.
        tau: (..., d) applied input τ̄.
        dt: Control step [s].
        substeps: Forward-Euler sub-steps.
        xp: Array namespace.

    """
    g = gains
    h = dt / substeps
    for _ in range(substeps):
        xt = x_hat - x2
        dx = (f_hat + inv_mass * tau - g.k1 * sig(xt, g.s1, xp) - g.k2 * sig(xt, g.s2, xp))
        df = (-g.k3 * sig(xt, 2 * g.s1 - 1, xp) - g.k4 * sig(xt, 2 * g.s2 - 1, xp)
              - g.k0 * xp.sign(xt))
        x_hat = x_hat + h * dx
        f_hat = f_hat + h * df
    return x_hat, f_hat
