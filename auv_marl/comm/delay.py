"""Link delay models: how many simulation steps a message spends in flight.

Every model is a frozen, validated, hashable dataclass with two methods:

* ``steps(t, dt, distances, uniform_noise, xp) -> int32 array`` — the delay in **steps** of a
  message sent at time ``t`` [s] on each link; pure and written against the array namespace
  ``xp`` (numpy or ``jax.numpy``), so it can be traced by ``jax.jit``. ``distances`` [m] and
  ``uniform_noise`` (samples of U[0, 1)) have the link shape (any shape, usually ``(n, n)``);
  the result has that shape too, is an integer ``>= 0`` and is clipped at ``2**30``. Models
  ignore the inputs they do not need.
* ``uses_distances`` (class attribute): whether ``steps`` reads ``distances`` beyond their
  shape; channels skip computing the link distances when it is False (and the range is
  unlimited). Models without it are assumed to read them.
* ``max_delay_steps(dt, max_range) -> int | None`` — an upper bound on ``steps`` over all
  times and all distances ``<= max_range`` [m], used to size the in-flight buffer; ``None``
  when no finite bound exists (e.g. an acoustic delay with unlimited range). ``dt`` may be
  ``None`` for models whose bound does not depend on it.

A delay of ``d`` steps means a message sent at step ``k`` is delivered at step ``k + d``
(``d = 0``: visible right after the sending step). See :mod:`auv_marl.comm.network`.

Floating-point care: the same delays come out under float64 (numpy) and float32 (JAX's
default), so that a policy trained on the batched JAX env is evaluated on the env it saw.
``floor``/``ceil`` of a step count are taken with a tolerance that covers float32 rounding of
the computed value (:func:`_steps_tolerance`: 32 float32 ulps of its magnitude, and at least
``1e-6`` steps), so that e.g. ``1 + cos(pi t / 2)`` at ``t = 3`` (``0.9999999999999998`` in
float64, ``0.99999994`` or ``1.0000001`` in float32) counts as 1 step on both backends; a
send time compared against ``start_time`` is given a slack of ``1e-3 dt`` (send times are
multiples of ``dt``, so this only absorbs rounding of ``step · dt``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

from auv_marl.comm._checks import check_float, check_int

_EPS = 1e-9
_F32_ULP = 2.0**-23  # float32 spacing at 1.0
MAX_DELAY_STEPS = 2**30
"""Largest delay (in steps) any model returns; larger values are clipped to this."""


def _steps_tolerance(magnitude: Any) -> Any:
    """Slack for floor/ceil of a step count whose terms have size ``magnitude`` [steps].

    32 float32 ulps of ``magnitude`` (a float32 ``cos``/product/quotient is within a few ulps
    of its float64 value) and at least ``1e-6`` steps; used by both backends, so float64 and
    float32 agree except within float32 rounding of a non-integer ``± tolerance``.
    """
    return 1e-6 + 32.0 * _F32_ULP * magnitude


def _to_steps(value: Any, shape: tuple[int, ...], xp: Any) -> Any:
    """Clip a float step count to ``[0, MAX_DELAY_STEPS]``, cast to int32, broadcast."""
    clipped = xp.clip(value, 0.0, float(MAX_DELAY_STEPS))
    return xp.broadcast_to(xp.asarray(clipped).astype(xp.int32), shape)


class DelayModel(Protocol):
    """Interface shared by every delay model (structural typing)."""

    def steps(self, t: Any, dt: Any, distances: Any, uniform_noise: Any, xp: Any) -> Any:
        """Delay in steps per link, shape ``distances.shape``, int32 ``>= 0``."""
        ...

    def max_delay_steps(self, dt: float | None, max_range: float) -> int | None:
        """Upper bound on :meth:`steps`, or ``None`` if unbounded."""
        ...


@dataclass(frozen=True)
class NoDelay:
    """Every message is delivered in the step it was sent (``d = 0``)."""

    uses_distances: ClassVar[bool] = False

    def steps(self, t: Any, dt: Any, distances: Any, uniform_noise: Any, xp: Any) -> Any:
        """Return zeros of shape ``distances.shape`` (int32)."""
        return xp.zeros(distances.shape, dtype=xp.int32)

    def max_delay_steps(self, dt: float | None, max_range: float) -> int:
        """Return 0."""
        return 0


@dataclass(frozen=True)
class FixedDelay:
    """Constant delay on every link.

    Attributes:
        n_steps: Delay [steps], integer ``>= 0`` (named ``n_steps`` because ``steps`` is the
            method).

    """

    uses_distances: ClassVar[bool] = False

    n_steps: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_steps", check_int("FixedDelay", "n_steps", self.n_steps))

    def steps(self, t: Any, dt: Any, distances: Any, uniform_noise: Any, xp: Any) -> Any:
        """Return ``n_steps`` on every link, shape ``distances.shape`` (int32)."""
        return xp.full(distances.shape, self.n_steps, dtype=xp.int32)

    def max_delay_steps(self, dt: float | None, max_range: float) -> int:
        """Return ``n_steps``."""
        return self.n_steps


@dataclass(frozen=True)
class TimeVaryingDelay:
    """Deterministic periodic delay, the same on every link ([LMI], LMI simulation).

    ``d(t) = max(0, floor(offset + amplitude * cos(angular_frequency * t + phase)))`` for
    ``t >= start_time`` and ``0`` before, where ``t`` [s] is the *send* time
    ``step_index * dt``. The LMI paper's delays (``T = 0.5`` s, zero for ``t < 4`` s) are::

        tau_p = TimeVaryingDelay(1.0, 1.0, math.pi / 2, start_time=4.0)  # 1 + cos(pi t / 2)
        tau_v = TimeVaryingDelay(1.0, 1.0, math.pi / 2, -math.pi / 2, 4.0)  # 1 + sin(pi t / 2)

    both bounded by ``m = 0``, ``M = 2`` steps.

    Attributes:
        offset: Mean delay [steps].
        amplitude: Oscillation amplitude [steps].
        angular_frequency: ``omega`` [rad/s].
        phase: Phase [rad]; ``-pi/2`` turns the cosine into a sine.
        start_time: Delays are zero before this time [s].

    """

    uses_distances: ClassVar[bool] = False

    offset: float
    amplitude: float
    angular_frequency: float
    phase: float = 0.0
    start_time: float = 0.0

    def __post_init__(self) -> None:
        for name in ("offset", "amplitude", "angular_frequency", "phase", "start_time"):
            value = check_float("TimeVaryingDelay", name, getattr(self, name))
            object.__setattr__(self, name, value)

    def steps(self, t: Any, dt: Any, distances: Any, uniform_noise: Any, xp: Any) -> Any:
        """Return ``d(t)`` broadcast to ``distances.shape`` (int32); ``t`` may be traced."""
        angle = self.angular_frequency * t + self.phase
        wave = self.offset + self.amplitude * xp.cos(angle)
        # cos of a float32 angle is off by up to |angle|·ulp: scale the slack with it.
        slack = _steps_tolerance(abs(self.offset) + abs(self.amplitude) * (1.0 + xp.abs(angle)))
        active = t + 1e-3 * dt >= self.start_time
        steps = xp.minimum(xp.floor(wave + slack), float(self.max_delay_steps(dt, math.inf)))
        return _to_steps(xp.where(active, steps, 0.0), distances.shape, xp)

    def max_delay_steps(self, dt: float | None, max_range: float) -> int:
        """Return ``max(0, floor(offset + |amplitude|))``."""
        return max(0, math.floor(self.offset + abs(self.amplitude) + _EPS))


@dataclass(frozen=True)
class RandomDelay:
    """Independent uniform integer delay per link and message, in ``[min_steps, max_steps]``.

    ``d = min_steps + floor(u * (max_steps - min_steps + 1))`` with ``u ~ U[0, 1)`` taken from
    ``uniform_noise`` (one sample per link), so every integer in the range is equally likely.

    Attributes:
        min_steps: Smallest delay [steps], integer ``>= 0``.
        max_steps: Largest delay [steps], integer ``>= min_steps``.

    """

    uses_distances: ClassVar[bool] = False

    min_steps: int
    max_steps: int

    def __post_init__(self) -> None:
        low = check_int("RandomDelay", "min_steps", self.min_steps)
        high = check_int("RandomDelay", "max_steps", self.max_steps, minimum=low)
        object.__setattr__(self, "min_steps", low)
        object.__setattr__(self, "max_steps", high)

    def steps(self, t: Any, dt: Any, distances: Any, uniform_noise: Any, xp: Any) -> Any:
        """Return the uniform integer delay per link, shape ``uniform_noise.shape`` (int32)."""
        span = self.max_steps - self.min_steps + 1
        value = self.min_steps + xp.floor(uniform_noise * span)
        return _to_steps(xp.minimum(value, float(self.max_steps)), distances.shape, xp)

    def max_delay_steps(self, dt: float | None, max_range: float) -> int:
        """Return ``max_steps``."""
        return self.max_steps


@dataclass(frozen=True)
class AcousticDelay:
    """Propagation delay of an acoustic modem: ``ceil((distance / c + processing_s) / dt)``.

    ``distance`` [m] is the sender-receiver distance at the send step (vehicles are assumed
    to move little during the flight time). A message that needs any fraction of a step
    arrives in the next step; with ``distance = 0`` and ``processing_s = 0`` it is immediate.

    Attributes:
        sound_speed: Speed of sound ``c`` [m/s] (1500 m/s is typical for sea water).
        processing_s: Fixed modem/processing latency added to the flight time [s].

    """

    uses_distances: ClassVar[bool] = True

    sound_speed: float = 1500.0
    processing_s: float = 0.0

    def __post_init__(self) -> None:
        speed = check_float("AcousticDelay", "sound_speed", self.sound_speed, minimum=1e-12)
        proc = check_float("AcousticDelay", "processing_s", self.processing_s, minimum=0.0)
        object.__setattr__(self, "sound_speed", speed)
        object.__setattr__(self, "processing_s", proc)

    def steps(self, t: Any, dt: Any, distances: Any, uniform_noise: Any, xp: Any) -> Any:
        """Return the propagation delay per link, shape ``distances.shape`` (int32)."""
        in_steps = (distances / self.sound_speed + self.processing_s) / dt
        return _to_steps(xp.ceil(in_steps - _steps_tolerance(in_steps)), distances.shape, xp)

    def max_delay_steps(self, dt: float | None, max_range: float) -> int | None:
        """Return the delay at ``max_range``, or ``None`` if ``dt`` is None or range infinite."""
        if dt is None or math.isinf(max_range):
            return None
        in_steps = (max_range / self.sound_speed + self.processing_s) / dt
        return max(0, math.ceil(in_steps - _steps_tolerance(in_steps)))
