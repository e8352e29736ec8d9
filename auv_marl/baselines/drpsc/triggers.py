"""Event triggers on the controller → actuator channels, with actuator-side zero-order hold.

One channel per control input (τ_x, τ_y, τ_ψ of a USV; τ_u, τ_q, τ_r of the AUV). The
controller computes τ̄(t) every step; the actuator applies the last *transmitted* value
τ_E(t) = τ̄(t_k), t ∈ [t_k, t_k+1). Vectorized over (agents × channels).

- :class:`MemoryTrigger` — METM, eq. (47): transmit when
  |τ̄(t) − τ_E(t)| ≥ ξ₁ (κ₁ |τ_E(t)| + κ₂ |τ_E(t − Λ)|) + ξ₂,
  κ₂ = ξ₃ exp(−ξ₄ |τ_E(t − Λ) − τ_E(t)|), κ₁ = 1 − κ₂ (memory of the command applied Λ ago).
- :class:`RelativeTrigger` — the memoryless relative-threshold rule METM reduces to with
  κ₂ = 0: |τ̄ − τ_E| ≥ ξ₁ |τ_E| + ξ₂ (same ξ₁, ξ₂).

Both transmit at the first step, count transmissions per channel and record the minimum
inter-event time actually observed (Theorem 4: > 0; with sampling it is ≥ one step dt).
"""

from __future__ import annotations

import numpy as np


class RelativeTrigger:
    """Memoryless relative-threshold trigger; see module docstring.

    Args:
        xi1: (n, m) or broadcastable relative threshold ξ₁.
        xi2: absolute threshold ξ₂.
        shape: (n agents, m channels).
        dt: Step [s].

    """

    memory = False

    def __init__(self, xi1, xi2, shape: tuple[int, int], dt: float) -> None:
        self.xi1 = np.broadcast_to(np.asarray(xi1, float), shape)
        self.xi2 = np.broadcast_to(np.asarray(xi2, float), shape)
        self.shape, self.dt = shape, dt
        self.reset()

    def reset(self) -> None:
        """Empty actuator buffers and counters."""
        self.held = np.zeros(self.shape)
        self.count = np.zeros(self.shape, dtype=np.int64)
        self.last_step = np.full(self.shape, -1, dtype=np.int64)
        self.min_gap = np.full(self.shape, np.iinfo(np.int64).max, dtype=np.int64)
        self.kappa1 = np.ones(self.shape)

    def threshold(self, step: int) -> np.ndarray:
        """ξ₁ |τ_E| + ξ₂."""
        return self.xi1 * np.abs(self.held) + self.xi2

    def update(self, step: int, command: np.ndarray) -> np.ndarray:
        """Offer τ̄(t) (n, m); returns the (n, m) bool mask of channels that transmitted."""
        fire = np.abs(command - self.held) >= self.threshold(step)
        if step == 0 or np.all(self.last_step < 0):
            fire = np.ones(self.shape, bool)
        gap = step - self.last_step
        seen = fire & (self.last_step >= 0)
        self.min_gap = np.where(seen, np.minimum(self.min_gap, gap), self.min_gap)
        self.held = np.where(fire, command, self.held)
        self.last_step = np.where(fire, step, self.last_step)
        self.count += fire
        self._after(step)
        return fire

    def _after(self, step: int) -> None:
        """Record τ_E history (memory variant only)."""

    def min_inter_event_s(self) -> np.ndarray:
        """(n, m) smallest observed time between transmissions [s] (inf if < 2 events)."""
        gap = self.min_gap.astype(float)
        gap[self.min_gap == np.iinfo(np.int64).max] = np.inf
        return gap * self.dt


class MemoryTrigger(RelativeTrigger):
    """METM (eq. 46–47); see module docstring.

    Args:
        xi1, xi2: as :class:`RelativeTrigger`.
        xi3: ξ₃ ∈ (0, 1], memory weight scale.
        xi4: ξ₄ > 0, memory weight decay.
        memory_s: Λ [s], age of the remembered command.
        shape, dt: as :class:`RelativeTrigger`.

    """

    memory = True

    def __init__(self, xi1, xi2, xi3, xi4, memory_s: float, shape: tuple[int, int],
                 dt: float) -> None:
        self.xi3 = np.broadcast_to(np.asarray(xi3, float), shape)
        self.xi4 = np.broadcast_to(np.asarray(xi4, float), shape)
        self.lag = max(1, int(round(memory_s / dt)))
        super().__init__(xi1, xi2, shape, dt)

    def reset(self) -> None:
        """Also empty the τ_E history ring buffer (Λ / dt entries)."""
        super().reset()
        self.history = np.zeros((self.lag,) + self.shape)
        self.kappa1 = np.full(self.shape, 0.9)

    def delayed(self, step: int) -> np.ndarray:
        """τ_E(t − Λ) (zero before the first Λ seconds)."""
        return self.history[step % self.lag]

    def threshold(self, step: int) -> np.ndarray:
        """ξ₁ (κ₁ |τ_E(t)| + κ₂ |τ_E(t − Λ)|) + ξ₂ with the adaptive κ of eq. (47)."""
        old = self.delayed(step)
        kappa2 = self.xi3 * np.exp(-self.xi4 * np.abs(old - self.held))
        self.kappa1 = 1.0 - kappa2
        return self.xi1 * (self.kappa1 * np.abs(self.held) + kappa2 * np.abs(old)) + self.xi2

    def _after(self, step: int) -> None:
        self.history[step % self.lag] = self.held
