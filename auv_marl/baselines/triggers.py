"""Reusable event-trigger rules ([EMPC] eq. 27–29), for any base controller and trigger mode.

A base controller declares its *event* (broadcast my state, re-solve and broadcast my plan,
transmit my command); a trigger rule decides, once per step and per agent, whether the event
fires.  Every rule has the same small interface:

- ``reset()`` forgets the history (call at episode start; the first ``decide`` always fires,
  eq. 29: "at t_0 the system is obliged to be triggered");
- ``decide(step, deviation=0.0, reference=1.0, external=False) -> bool`` with ``step`` the env
  step index, ``deviation`` the quantity the rule watches (e.g. ‖η(s) − η*(s|t_k)‖ for EMPC,
  or ‖x − x_last_sent‖ for a state broadcast), ``reference`` the scale of the relative rule
  (e.g. ‖x‖), and ``external`` a request from outside (EMPC: a neighbour's newly received plan
  or the leader estimate moved the reference, see ``empc.py``);
- ``events`` counts the fired events.

Rules:

- :class:`PeriodicTrigger` — every ``period`` steps (time-triggered MPC is ``period = 1``).
- :class:`DeviationTrigger` — the EMPC rule (27)–(29): fire when ``deviation ≥ ρ(σ)`` with
  ``ρ(τ) = C₀ τ e^{aτ}`` (Lemma 2, eq. 12), but never sooner than ``σ`` after the last event
  (Remark 2: ``inf(t_{k+1} − t_k) = σ``, no Zeno behaviour) and at the latest ``T`` after it
  (eq. 29: ``t_{k+1} = min(t̃_{k+1}, t_k + T)``).  A condition met before ``σ`` has elapsed is
  remembered and fires as soon as ``σ`` has passed.  ``external`` requests obey the same
  minimum inter-event time.
- :class:`RelativeThresholdTrigger` — fire when ``deviation ≥ rel · reference + floor`` (the
  usual relative event-triggered transmission rule, e.g. Tabuada 2007), with optional minimum
  and maximum inter-event times.

:class:`~auv_marl.baselines.broadcast_triggers.TriggeredPolicy` plugs these rules into any
policy's state broadcast, as the scripted counterpart of a learned trigger.
"""

from __future__ import annotations

import math


class _Rule:
    """Shared bookkeeping: last event step, pending request, event count."""

    min_steps = 0
    max_steps: int | None = None

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget the history; the next ``decide`` fires (eq. 29, at t_0)."""
        self.last_event: int | None = None
        self.pending = False
        self.events = 0

    def _condition(self, deviation: float, reference: float) -> bool:
        return False

    def decide(self, step: int, deviation: float = 0.0, reference: float = 1.0,
               external: bool = False) -> bool:
        """Whether the event fires at ``step`` (see the module docstring)."""
        if self.last_event is None:
            return self._fire(step)
        elapsed = step - self.last_event
        if self.max_steps is not None and elapsed >= self.max_steps:
            return self._fire(step)
        if external or self._condition(float(deviation), float(reference)):
            self.pending = True
        if self.pending and elapsed >= self.min_steps:
            return self._fire(step)
        return False

    def _fire(self, step: int) -> bool:
        self.last_event = step
        self.pending = False
        self.events += 1
        return True


class PeriodicTrigger(_Rule):
    """Fire every ``period`` steps (``period = 1``: time-triggered, fires every step)."""

    def __init__(self, period: int = 1) -> None:
        if period < 1:
            raise ValueError(f"PeriodicTrigger.period: expected >= 1, got {period}")
        self.period = int(period)
        self.max_steps = self.period
        self.min_steps = self.period
        super().__init__()

    def decide(self, step: int, deviation: float = 0.0, reference: float = 1.0,
               external: bool = False) -> bool:
        """Fire at the first call and then every ``period`` steps; inputs are ignored."""
        del deviation, reference, external
        if self.last_event is None or step - self.last_event >= self.period:
            return self._fire(step)
        return False


def rho(tau: float, c0: float, a: float) -> float:
    """ρ(τ) = C₀ τ e^{aτ}, the deviation bound of Lemma 2 (eq. 12) [m]."""
    return c0 * tau * math.exp(a * tau)


class DeviationTrigger(_Rule):
    """EMPC prediction-deviation trigger, [EMPC] eq. (27)–(29).

    Args:
        c0: C₀, disturbance bound ‖C(t)‖ ≤ C₀ [m/s].
        a: Lipschitz constant L_f = a of the model (Lemma 1) [1/s].
        sigma: σ ∈ (0, T), minimum inter-event time [s].
        horizon: T, maximum inter-event time (prediction horizon) [s].
        dt: env step [s].
        threshold: override of ρ(σ) [m] (``None``: ρ(σ) = C₀ σ e^{aσ}).

    """

    def __init__(self, c0: float, a: float, sigma: float, horizon: float, dt: float,
                 threshold: float | None = None) -> None:
        if not 0.0 < sigma < horizon:
            raise ValueError(f"DeviationTrigger: need 0 < sigma < horizon, got {sigma}, {horizon}")
        self.threshold = rho(sigma, c0, a) if threshold is None else float(threshold)
        self.min_steps = max(1, round(sigma / dt))
        self.max_steps = max(self.min_steps, round(horizon / dt))
        super().__init__()

    def _condition(self, deviation: float, reference: float) -> bool:
        return deviation >= self.threshold  # eq. (27)


class RelativeThresholdTrigger(_Rule):
    """Fire when ``deviation ≥ rel · reference + floor`` (relative event trigger).

    Args:
        rel: relative threshold (≥ 0).
        floor: absolute threshold added to it (> 0 keeps it from firing on noise near 0).
        min_steps: minimum steps between events (≥ 1 when given).
        max_steps: maximum steps between events (``None``: unbounded).

    """

    def __init__(self, rel: float = 0.1, floor: float = 1e-3, min_steps: int = 1,
                 max_steps: int | None = None) -> None:
        if rel < 0 or floor < 0 or min_steps < 1:
            raise ValueError("RelativeThresholdTrigger: need rel >= 0, floor >= 0, min_steps >= 1")
        self.rel, self.floor = float(rel), float(floor)
        self.min_steps, self.max_steps = int(min_steps), max_steps
        super().__init__()

    def _condition(self, deviation: float, reference: float) -> bool:
        return deviation >= self.rel * abs(reference) + self.floor
