"""Bounded time-varying disturbances and ocean currents (the reproduced works, docs/references.md).

* :class:`SinusoidalDisturbance`: deterministic sums of sinusoids per degree of freedom, the
  form every paper uses ([EMPC], §3, §4).  Products of sinusoids are rewritten as sums,
  e.g. 2 sin(0.8t) cos(0.2t) = sin(t) + sin(0.6t) (2 sin A cos B = sin(A+B) + sin(A−B)).
  Values are in the DOF order and units of the vehicle model they drive (body-frame
  generalized forces [N, N·m] for the dynamic models; world-frame velocity [m/s, rad/s] for
  the EMPC kinematic model); the presets say which.
* :class:`ConstantCurrent` and :class:`GaussMarkovCurrent`: world-frame current velocity
  [m/s] (z up) as an explicit state advanced by ``step(state, dt, normal_noise, xp)``.  The
  caller owns the random numbers (pass standard normals), so the step is pure and runs
  under numpy and JAX alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real
from typing import Any

import numpy as np

from auv_marl.world._validation import check_array, check_keys, check_scalar, spec_type

__all__ = [
    "ConstantCurrent",
    "GaussMarkovCurrent",
    "SinusoidalDisturbance",
    "drpsc_auv_disturbance",
    "drpsc_usv_disturbance",
    "empc_disturbance",
    "make_current",
    "make_disturbance",
    "pt_adrc_disturbance",
    "zero_disturbance",
]

_HALF_PI = math.pi / 2


@dataclass(frozen=True, eq=False)
class SinusoidalDisturbance:
    """value_j(t) = scale · Σ_k a_jk sin(ω_jk t + φ_jk) for each DOF j (cos = sin with φ + π/2).

    Attributes:
        amplitude: ``(d, K)`` a_jk (a ``(d,)`` vector means K = 1); units of the driven DOF.
        angular_rate: ``(d, K)`` ω_jk [rad/s] (same shape as ``amplitude``).
        phase: ``(d, K)`` φ_jk [rad]; ``None`` → zeros.
        scale: overall multiplier (e.g. 5 for DRPSC's "large disturbance" runs).

    """

    amplitude: Any
    angular_rate: Any
    phase: Any = None
    scale: Any = 1.0

    def __post_init__(self) -> None:
        for name in ("amplitude", "angular_rate", "phase"):
            value = getattr(self, name)
            if isinstance(value, (list, tuple, np.ndarray)) and np.ndim(value) == 1:
                object.__setattr__(self, name, np.asarray(value, dtype=float)[:, None])
        check_array(self, "amplitude", (None, None))
        shape = tuple(self.amplitude.shape)
        if self.phase is None and isinstance(self.amplitude, np.ndarray):
            object.__setattr__(self, "phase", np.zeros(shape))
        check_array(self, "angular_rate", shape)
        check_array(self, "phase", shape)
        check_scalar(self, "scale")

    @property
    def dof(self) -> int:
        """Number of degrees of freedom d."""
        return int(self.amplitude.shape[0])

    def value(self, t: Any, xp: Any = np) -> Any:
        """Disturbance at time(s) ``t`` [s] of shape ``B``: an array ``B + (d,)``."""
        t = xp.asarray(t) + 0.0
        angle = xp.asarray(self.angular_rate) * t[..., None, None] + xp.asarray(self.phase)
        return self.scale * xp.sum(xp.asarray(self.amplitude) * xp.sin(angle), axis=-1)

    def peak_bound(self) -> np.ndarray:
        """Per-DOF bound |scale| Σ_k |a_jk| ≥ sup_t |value_j(t)|, ``(d,)`` (numpy)."""
        return abs(float(self.scale)) * np.sum(np.abs(np.asarray(self.amplitude)), axis=-1)


def zero_disturbance(dof: int) -> SinusoidalDisturbance:
    """Return an identically zero disturbance with ``dof`` components."""
    if isinstance(dof, bool) or not isinstance(dof, int) or dof < 1:
        raise ValueError(f"zero_disturbance: dof = {dof!r}: expected an int >= 1")
    return SinusoidalDisturbance(np.zeros((dof, 1)), np.zeros((dof, 1)))


def pt_adrc_disturbance(scale: float = 1.0) -> SinusoidalDisturbance:
    """PT-ADRC Δ_i ([PT-ADRC]; Yao et al., §4), 5-DOF body-frame forces/moments [N, N·m].

    Δ = [0.5 sin(t/30), 0.15 sin(t/10), 0.15 cos(t/10), 0.5 cos(t/10), 0.5 sin(t/20)] in
    the model's DOF order (u, v, w, q, r).  Signs are as printed (all +; a lost leading minus
    cannot be excluded).  cos is written as sin(· + π/2).
    """
    return SinusoidalDisturbance(
        amplitude=(0.5, 0.15, 0.15, 0.5, 0.5),
        angular_rate=(1 / 30, 0.1, 0.1, 0.1, 1 / 20),
        phase=(0.0, 0.0, _HALF_PI, _HALF_PI, 0.0),
        scale=scale,
    )


def drpsc_usv_disturbance(scale: float = 1.0) -> SinusoidalDisturbance:
    """DRPSC USV disturbance f_s ([DRPSC]; Liu et al., §5), 3-DOF (X [N], Y [N], N [N·m]).

    f_s = [2 sin(0.1t), 1.5 sin(0.2t), sin(0.05t)].  The paper's 5× "large disturbance"
    case is ``scale=5``.
    """
    return SinusoidalDisturbance(
        amplitude=(2.0, 1.5, 1.0), angular_rate=(0.1, 0.2, 0.05), phase=None, scale=scale
    )


def drpsc_auv_disturbance(scale: float = 1.0, pitch_yaw: bool = False) -> SinusoidalDisturbance:
    """DRPSC AUV disturbance ([DRPSC]), 5-DOF (u, v, w [N]; q, r [N·m]).

    f_u = 2 sin(0.8t) cos(0.2t) = sin(t) + sin(0.6t) (product-to-sum), f_v = f_w =
    0.04 cos(0.1t) = 0.04 sin(0.1t + π/2), f_q = f_r = 0 ([DRPSC]'s reading).  §5.1 prints
    the first term as f_ƛ,A, and the paper's ƛ stands for u, q and r; ``pitch_yaw=True`` is
    that literal reading, f_q = f_r = f_u [N·m] (measured in docs/baselines/drpsc.md: it
    takes every controller's τ_q, τ_r far above the paper's Table 5).  ``scale=5`` is the
    paper's large-disturbance case.
    """
    if not isinstance(pitch_yaw, bool):
        raise ValueError(f"disturbance drpsc_auv: pitch_yaw = {pitch_yaw!r}: expected a bool")
    rot = (1.0, 1.0) if pitch_yaw else (0.0, 0.0)
    rot_rate = (1.0, 0.6) if pitch_yaw else (0.0, 0.0)
    return SinusoidalDisturbance(
        amplitude=((1.0, 1.0), (0.04, 0.0), (0.04, 0.0), rot, rot),
        angular_rate=((1.0, 0.6), (0.1, 0.0), (0.1, 0.0), rot_rate, rot_rate),
        phase=((0.0, 0.0), (_HALF_PI, 0.0), (_HALF_PI, 0.0), (0.0, 0.0), (0.0, 0.0)),
        scale=scale,
    )


def empc_disturbance(c0: float, scale: float = 1.0) -> SinusoidalDisturbance:
    """Return a bounded EMPC disturbance C(t) with ‖C(t)‖ ≤ c0 for all t ([EMPC], eq. 2).

    The paper only assumes ‖C(t)‖ ≤ C₀; this is our choice of a smooth signal that uses most
    of that budget.  C is added to η̇ = [ẋ, ẏ, ż, φ̇] (world frame, [m/s, m/s, m/s, rad/s]):

        C(t) = c0 · [0.6 sin(0.5t), 0.6 cos(0.5t), 0.7 sin(0.3t), 0.3 sin(0.9t)].

    Proof of the bound: ‖C(t)‖² = c0² (0.36 (sin² 0.5t + cos² 0.5t) + 0.49 sin² 0.3t +
    0.09 sin² 0.9t) ≤ c0² (0.36 + 0.49 + 0.09) = 0.94 c0² < c0², so ‖C(t)‖ ≤ √0.94 c0 < c0
    for every t (the sup √0.94 c0 ≈ 0.970 c0 is attained, e.g. at t = 5π/3, where
    sin 0.3t = 1 and sin 0.9t = −1).  With ``scale`` s the bound is |s| c0.

    Args:
        c0: C₀ ≥ 0, the bound on the Euclidean norm.
        scale: Extra multiplier.

    """
    if isinstance(c0, bool) or not isinstance(c0, Real) or not c0 >= 0:
        raise ValueError(f"empc_disturbance: c0 = {c0!r}: expected a number >= 0")
    return SinusoidalDisturbance(
        amplitude=(0.6 * c0, 0.6 * c0, 0.7 * c0, 0.3 * c0),
        angular_rate=(0.5, 0.5, 0.3, 0.9),
        phase=(0.0, _HALF_PI, 0.0, 0.0),
        scale=scale,
    )


# --------------------------------------------------------------------------- currents


@dataclass(frozen=True, eq=False)
class ConstantCurrent:
    """Uniform, steady ocean current.

    Attributes:
        velocity: ``(3,)`` [m/s], world frame (z up).

    """

    velocity: Any

    def __post_init__(self) -> None:
        check_array(self, "velocity", (3,))

    def initial(self, rng: Any = None, xp: Any = np) -> Any:
        """Return the current state at the episode start, ``(3,)`` [m/s] (``rng`` is unused)."""
        return xp.asarray(self.velocity) + 0.0

    def step(self, state: Any, dt: Any, normal_noise: Any, xp: Any = np) -> Any:
        """Next state: the constant velocity, broadcast to ``state``'s shape ``(..., 3)``."""
        return xp.asarray(self.velocity) + 0.0 * xp.asarray(state)


@dataclass(frozen=True, eq=False)
class GaussMarkovCurrent:
    """First-order Gauss–Markov current: v̇ = −(v − μ)/T + w, w white noise.

    Exact discretisation over ``dt`` (Ornstein–Uhlenbeck transition), with φ = e^{−dt/T}:

        v⁺ = μ + φ (v − μ) + σ √(1 − φ²) n,   n ~ N(0, I₃) supplied by the caller,

    whose stationary distribution is N(μ, σ² I) for any ``dt`` (stationary std = σ per
    axis; the white-noise intensity is 2σ²/T).  If ``max_speed`` is set, v⁺ is scaled back
    onto the ball ‖v⁺‖ ≤ max_speed (which slightly reduces the spread).

    Attributes:
        mean: ``(3,)`` μ [m/s], world frame (z up).
        time_constant: T [s] > 0, correlation time.
        sigma: σ [m/s] ≥ 0, stationary std per axis (scalar or ``(3,)``).
        max_speed: [m/s] > ‖μ‖, or ``None`` for no clipping.

    """

    mean: Any
    time_constant: Any
    sigma: Any
    max_speed: Any = None

    def __post_init__(self) -> None:
        check_array(self, "mean", (3,))
        check_scalar(self, "time_constant", positive=True)
        if isinstance(self.sigma, (list, tuple, np.ndarray)) and np.ndim(self.sigma) == 1:
            check_array(self, "sigma", (3,), nonnegative=True)
        else:
            check_scalar(self, "sigma", nonnegative=True)
        if self.max_speed is not None:
            check_scalar(self, "max_speed", positive=True)
            if isinstance(self.max_speed, float) and isinstance(self.mean, np.ndarray):
                if not self.max_speed > float(np.linalg.norm(self.mean)):
                    raise ValueError(
                        f"GaussMarkovCurrent.max_speed = {self.max_speed!r}: expected > "
                        f"‖mean‖ = {float(np.linalg.norm(self.mean))}"
                    )

    def _clip(self, v: Any, xp: Any) -> Any:
        if self.max_speed is None:
            return v
        speed = xp.sqrt(xp.sum(v * v, axis=-1, keepdims=True))
        factor = xp.where(speed > self.max_speed, self.max_speed / xp.where(speed > 0, speed, 1.0),
                          1.0)
        return v * factor

    def initial(self, rng: np.random.Generator, xp: Any = np) -> Any:
        """Draw from the stationary distribution: ``(3,)`` [m/s], using ``rng`` (numpy)."""
        noise = rng.standard_normal(3)
        return self._clip(xp.asarray(self.mean) + xp.asarray(self.sigma) * xp.asarray(noise), xp)

    def step(self, state: Any, dt: Any, normal_noise: Any, xp: Any = np) -> Any:
        """Advance the current by ``dt`` [s] exactly (see the class docstring).

        Args:
            state: ``(..., 3)`` [m/s] current velocity.
            dt: [s] ≥ 0, Python float or array broadcastable to ``state[..., 0]``.
            normal_noise: ``(..., 3)`` standard normal samples.
            xp: Array namespace.

        Returns:
            ``(..., 3)`` [m/s] the next current velocity.

        """
        phi = xp.exp(-(xp.asarray(dt) + 0.0) / self.time_constant)[..., None]
        mean = xp.asarray(self.mean)
        spread = xp.asarray(self.sigma) * xp.sqrt(1.0 - phi * phi)
        v = mean + phi * (xp.asarray(state) - mean) + spread * xp.asarray(normal_noise)
        return self._clip(v, xp)


# ------------------------------------------------------------------------------ config

_DISTURBANCE_PRESETS = {
    "pt_adrc": pt_adrc_disturbance,
    "drpsc_usv": drpsc_usv_disturbance,
    "drpsc_auv": drpsc_auv_disturbance,
}


def make_disturbance(spec: dict) -> SinusoidalDisturbance:
    """Build a disturbance from a config mapping with a ``type`` key.

    Types and keys:
        ``sinusoidal``: ``amplitude`` (d, K) or (d,), ``angular_rate`` (same shape), optional
        ``phase``, ``scale``.
        ``none``: ``dof`` (identically zero).
        presets ``pt_adrc``, ``drpsc_usv``, ``drpsc_auv`` (optional ``scale``; ``drpsc_auv``
        also ``pitch_yaw``) and ``empc``
        (``c0``, optional ``scale``).

    Raises:
        ValueError: Unknown type or key (named), missing key, or invalid value.

    """
    kind = spec_type(spec, "disturbance", ("sinusoidal", "none", "empc", *_DISTURBANCE_PRESETS))
    where = f"disturbance (type {kind!r})"
    spec = {k: v for k, v in spec.items() if k != "type"}
    if kind in _DISTURBANCE_PRESETS:
        check_keys(spec, where, ("scale", "pitch_yaw") if kind == "drpsc_auv" else ("scale",))
        return _DISTURBANCE_PRESETS[kind](**spec)
    if kind == "empc":
        check_keys(spec, where, ("c0", "scale"), ("c0",))
        return empc_disturbance(**spec)
    if kind == "none":
        check_keys(spec, where, ("dof",), ("dof",))
        return zero_disturbance(spec["dof"])
    check_keys(spec, where, ("amplitude", "angular_rate", "phase", "scale"),
               ("amplitude", "angular_rate"))
    return SinusoidalDisturbance(**spec)


def make_current(spec: dict) -> ConstantCurrent | GaussMarkovCurrent:
    """Build an ocean current from a config mapping with a ``type`` key.

    Types and keys ([m/s], [s], world frame, z up):
        ``none``: still water (a zero :class:`ConstantCurrent`).
        ``constant``: ``velocity`` (3,).
        ``gauss_markov``: ``mean`` (3,), ``time_constant``, ``sigma``, optional ``max_speed``.

    Raises:
        ValueError: Unknown type or key (named), missing key, or invalid value.

    """
    kind = spec_type(spec, "current", ("none", "constant", "gauss_markov"))
    where = f"current (type {kind!r})"
    spec = {k: v for k, v in spec.items() if k != "type"}
    if kind == "none":
        check_keys(spec, where, ())
        return ConstantCurrent((0.0, 0.0, 0.0))
    if kind == "constant":
        check_keys(spec, where, ("velocity",), ("velocity",))
        return ConstantCurrent(spec["velocity"])
    check_keys(spec, where, ("mean", "time_constant", "sigma", "max_speed"),
               ("mean", "time_constant", "sigma"))
    return GaussMarkovCurrent(**spec)
