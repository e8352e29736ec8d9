"""Event triggers on the controller → actuator channels, with actuator-side zero-order hold.

One channel per control input (τ_x, τ_y, τ_ψ of a USV; τ_u, τ_q, τ_r of the AUV). The
controller computes τ̄(t) every step; the actuator applies the last *transmitted* value
τ_E(t) = τ̄(t_k), t ∈ [t_k, t_k+1). Vectorized over (agents × channels).

- METM, eq. (47) (``memory=True``): transmit when
  |τ̄(t) − τ_E(t)| ≥ ξ₁ (κ₁ |τ_E(t)| + κ₂ |τ_E(t − Λ)|) + ξ₂,
  κ₂ = ξ₃ exp(−ξ₄ |τ_E(t − Λ) − τ_E(t)|), κ₁ = 1 − κ₂ (memory of the command applied Λ ago).
- the memoryless relative-threshold rule METM reduces to with κ₂ = 0 (``memory=False``):
  |τ̄ − τ_E| ≥ ξ₁ |τ_E| + ξ₂ (same ξ₁, ξ₂).

Both transmit at the first step, count transmissions per channel and record the minimum
inter-event time actually observed (Theorem 4: > 0; with sampling it is ≥ one step dt).

:class:`EventTrigger` holds the constants; its ``update`` is pure (``TriggerState`` in and
out) and takes the array namespace ``xp``. :class:`RelativeTrigger` and
:class:`MemoryTrigger` are stateful numpy conveniences around it.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

NO_GAP = 2**62  # min_gap before a second event


class TriggerState(NamedTuple):
    """Actuator buffers and counters (a pytree under JAX); arrays are (n, m).

    Attributes:
        held: τ_E, the last transmitted command (what the actuator applies).
        count: transmissions so far.
        last_step: step of the last transmission (−1: none yet).
        min_gap: smallest observed gap between transmissions [steps] (``NO_GAP``: none).
        kappa1: κ₁ of the last threshold (1 for the memoryless rule).
        history: (L, n, m) τ_E of the last L = Λ/dt steps, oldest first (METM only; L = 1
            and unused otherwise).

    """

    held: Any
    count: Any
    last_step: Any
    min_gap: Any
    kappa1: Any
    history: Any


class EventTrigger:
    """METM (``memory=True``) or the memoryless relative rule; see the module docstring.

    Args:
        xi1: ξ₁ relative threshold (scalar or broadcastable to ``shape``).
        xi2: ξ₂ absolute threshold.
        shape: (n agents, m channels).
        dt: Step [s].
        memory: Use the Λ-delayed term (METM).
        xi3: ξ₃ ∈ [0, 1], memory weight scale (METM).
        xi4: ξ₄ > 0, memory weight decay (METM).
        memory_s: Λ [s], age of the remembered command (METM).

    """

    def __init__(self, xi1, xi2, shape: tuple[int, int], dt: float, memory: bool = False,
                 xi3=0.0, xi4=0.0, memory_s: float = 0.0) -> None:
        self.shape, self.dt, self.memory = shape, dt, memory
        self.xi1 = np.broadcast_to(np.asarray(xi1, float), shape).copy()
        self.xi2 = np.broadcast_to(np.asarray(xi2, float), shape).copy()
        self.xi3 = np.broadcast_to(np.asarray(xi3, float), shape).copy()
        self.xi4 = np.broadcast_to(np.asarray(xi4, float), shape).copy()
        self.lag = max(1, int(round(memory_s / dt))) if memory else 1

    def init(self) -> TriggerState:
        """Empty buffers and counters."""
        z = np.zeros(self.shape)
        return TriggerState(
            held=z, count=np.zeros(self.shape, np.int64),
            last_step=np.full(self.shape, -1, np.int64),
            min_gap=np.full(self.shape, NO_GAP, np.int64),
            kappa1=np.full(self.shape, 0.9 if self.memory else 1.0),
            history=np.zeros((self.lag,) + self.shape))

    def threshold(self, state: TriggerState, xp: Any = np) -> tuple[Any, Any]:
        """(threshold, κ₁): ξ₁ (κ₁ |τ_E(t)| + κ₂ |τ_E(t − Λ)|) + ξ₂, or ξ₁ |τ_E| + ξ₂."""
        if not self.memory:
            return self.xi1 * xp.abs(state.held) + self.xi2, xp.ones_like(state.held)
        old = state.history[0]  # τ_E(t − Λ); zero during the first Λ seconds
        kappa2 = self.xi3 * xp.exp(-self.xi4 * xp.abs(old - state.held))
        kappa1 = 1.0 - kappa2
        return self.xi1 * (kappa1 * xp.abs(state.held) + kappa2 * xp.abs(old)) + self.xi2, kappa1

    def memory_term(self, state: TriggerState, xp: Any = np) -> tuple[Any, Any]:
        """(κ₂, τ_E(t − Λ)) of the last threshold; (0, 0) for the memoryless rule."""
        if not self.memory:
            return xp.zeros_like(state.held), xp.zeros_like(state.held)
        return 1.0 - state.kappa1, state.history[0]

    def update(self, state: TriggerState, step: Any, command: Any,
               xp: Any = np) -> tuple[TriggerState, Any]:
        """Offer τ̄(t) (n, m); returns (new state, (n, m) bool mask of channels that fired)."""
        thr, kappa1 = self.threshold(state, xp)
        first = (step == 0) | xp.all(state.last_step < 0)
        fire = (xp.abs(command - state.held) >= thr) | first
        gap = step - state.last_step
        seen = fire & (state.last_step >= 0)
        held = xp.where(fire, command, state.held)
        history = state.history
        if self.memory:
            history = xp.concatenate([history[1:], held[None]], axis=0)
        new = TriggerState(
            held=held, count=state.count + fire,
            last_step=xp.where(fire, step, state.last_step),
            min_gap=xp.where(seen, xp.minimum(state.min_gap, gap), state.min_gap),
            kappa1=kappa1, history=history)
        return new, fire

    def min_inter_event_s(self, state: TriggerState) -> np.ndarray:
        """(n, m) smallest observed time between transmissions [s] (inf if < 2 events)."""
        gap = np.asarray(state.min_gap)
        return np.where(gap == NO_GAP, np.inf, gap * self.dt)


class RelativeTrigger:
    """Stateful numpy memoryless relative-threshold trigger (see :class:`EventTrigger`)."""

    def __init__(self, xi1, xi2, shape: tuple[int, int], dt: float) -> None:
        self.rule = EventTrigger(xi1, xi2, shape, dt)
        self.reset()

    def reset(self) -> None:
        """Empty actuator buffers and counters."""
        self.state = self.rule.init()

    def update(self, step: int, command: np.ndarray) -> np.ndarray:
        """Offer τ̄(t) (n, m); returns the (n, m) bool mask of channels that transmitted."""
        self.state, fire = self.rule.update(self.state, step, np.asarray(command, float))
        return fire

    @property
    def held(self) -> np.ndarray:
        """τ_E (n, m)."""
        return self.state.held

    @property
    def count(self) -> np.ndarray:
        """Transmissions per channel (n, m)."""
        return self.state.count

    def min_inter_event_s(self) -> np.ndarray:
        """(n, m) smallest observed time between transmissions [s] (inf if < 2 events)."""
        return self.rule.min_inter_event_s(self.state)


class MemoryTrigger(RelativeTrigger):
    """Stateful numpy METM (eq. 46–47; see :class:`EventTrigger`)."""

    def __init__(self, xi1, xi2, xi3, xi4, memory_s: float, shape: tuple[int, int],
                 dt: float) -> None:
        self.rule = EventTrigger(xi1, xi2, shape, dt, memory=True, xi3=xi3, xi4=xi4,
                                 memory_s=memory_s)
        self.reset()
