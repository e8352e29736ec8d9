"""Leader reference trajectories (virtual leaders of [EMPC]–[DRPSC]).

Frame: world, x east/forward, y north/left, **z up** (depth d = −z); heading ψ from +x towards
+y (docs/architecture.md).  Every reference is a frozen dataclass with one pure method,
``sample(t, xp) -> ReferenceSample``, where ``t`` [s] is a Python float, a numpy array or a
JAX array/tracer of any shape ``B`` (``()`` for a single time) and ``xp`` is ``numpy`` or
``jax.numpy``.  All outputs gain the leading shape ``B``.

Paper presets (``empc_reference``, ``lmi_spiral``, ``pt_adrc_spiral_dive``, ``drpsc_circle``)
reproduce the printed trajectories; their docstrings list every reconstruction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

import numpy as np

from auv_marl.world._validation import (
    check_array,
    check_choice,
    check_keys,
    check_scalar,
    pop_angle,
    spec_type,
)

__all__ = [
    "HelixReference",
    "LineReference",
    "Reference",
    "ReferenceSample",
    "circle_reference",
    "drpsc_circle",
    "empc_reference",
    "lmi_spiral",
    "make_reference",
    "pt_adrc_spiral_dive",
]


class ReferenceSample(NamedTuple):
    """Leader reference at time(s) ``t`` of shape ``B``.

    Attributes:
        position: ``B + (3,)`` [m], world frame.
        velocity: ``B + (3,)`` [m/s], time derivative of ``position``.
        acceleration: ``B + (3,)`` [m/s²], time derivative of ``velocity``.
        heading: ``B`` [rad], desired leader heading ψ (not wrapped for linear headings).
        yaw_rate: ``B`` [rad/s], time derivative of ``heading``.

    """

    position: Any
    velocity: Any
    acceleration: Any
    heading: Any
    yaw_rate: Any


class Reference(Protocol):
    """Anything with ``sample(t, xp) -> ReferenceSample``."""

    def sample(self, t: Any, xp: Any = np) -> ReferenceSample:
        """Evaluate the reference at time(s) ``t`` [s]."""
        ...


def _time(t: Any, xp: Any) -> Any:
    """``t`` as a floating array of the namespace (ints become floats)."""
    return xp.asarray(t) + 0.0


@dataclass(frozen=True, eq=False)
class LineReference:
    """Straight line at constant velocity: p(t) = start + velocity · t.

    Attributes:
        start: ``(3,)`` [m], position at t = 0.
        velocity: ``(3,)`` [m/s], constant velocity.
        heading: [rad] fixed heading; ``None`` → atan2(v_y, v_x) (0 for a vertical line).

    """

    start: Any
    velocity: Any
    heading: Any = None

    def __post_init__(self) -> None:
        check_array(self, "start", (3,))
        check_array(self, "velocity", (3,))
        if self.heading is not None:
            check_scalar(self, "heading")

    def sample(self, t: Any, xp: Any = np) -> ReferenceSample:
        """Evaluate at time(s) ``t`` [s]; see :class:`ReferenceSample` for shapes."""
        t = _time(t, xp)
        start = xp.asarray(self.start)
        velocity = xp.asarray(self.velocity)
        position = start + velocity * t[..., None]
        if self.heading is None:
            heading = xp.atan2(velocity[1], velocity[0])
        else:
            heading = xp.asarray(self.heading)
        zero = xp.zeros_like(t)
        return ReferenceSample(
            position=position,
            velocity=velocity + xp.zeros_like(position),
            acceleration=xp.zeros_like(position),
            heading=heading + zero,
            yaw_rate=zero,
        )


@dataclass(frozen=True, eq=False)
class HelixReference:
    """Elliptic helix: p(t) = center + [r_x cos(ωt + φ), r_y sin(ωt + φ), c · t].

    With ``climb_rate = 0`` it is a circle (or ellipse) at height ``center[2]``.

    Heading modes:
        ``"tangent"``: ψ = atan2(ẏ, ẋ) (the horizontal course), with the analytic yaw rate
        ψ̇ = (ẋÿ − ẏẍ)/(ẋ² + ẏ²) = r_x r_y ω / (r_x² sin² + r_y² cos²); requires ω ≠ 0 and
        ``heading0 = heading_rate = 0``.
        ``"linear"``: ψ = heading0 + heading_rate · t (e.g. DRPSC's printed 0.001 t, [DRPSC]).

    Attributes:
        center: ``(3,)`` [m], centre of the ellipse at t = 0.
        radius_x: [m] > 0, semi-axis along x.
        radius_y: [m] > 0, semi-axis along y.
        angular_rate: ω [rad/s]; > 0 turns counter-clockwise seen from above.
        climb_rate: c [m/s]; ż (z up, so c < 0 is a dive).
        phase: φ [rad], angle at t = 0.
        heading_mode: ``"tangent"`` or ``"linear"``.
        heading0: [rad], linear mode only.
        heading_rate: [rad/s], linear mode only.

    """

    center: Any
    radius_x: Any
    radius_y: Any
    angular_rate: Any
    climb_rate: Any = 0.0
    phase: Any = 0.0
    heading_mode: str = "tangent"
    heading0: Any = 0.0
    heading_rate: Any = 0.0

    def __post_init__(self) -> None:
        check_array(self, "center", (3,))
        check_scalar(self, "radius_x", positive=True)
        check_scalar(self, "radius_y", positive=True)
        check_scalar(self, "angular_rate")
        check_scalar(self, "climb_rate")
        check_scalar(self, "phase")
        check_scalar(self, "heading0")
        check_scalar(self, "heading_rate")
        check_choice(self, "heading_mode", ("tangent", "linear"))
        if self.heading_mode == "tangent":
            for name in ("heading0", "heading_rate"):
                value = getattr(self, name)
                if isinstance(value, float) and value != 0.0:
                    raise ValueError(
                        f"HelixReference.{name} = {value!r}: only used with "
                        "heading_mode='linear'; expected 0.0 for heading_mode='tangent'"
                    )
            if isinstance(self.angular_rate, float) and self.angular_rate == 0.0:
                raise ValueError(
                    "HelixReference.angular_rate = 0.0: the tangent heading is undefined for a "
                    "non-turning helix; expected a nonzero rate (or heading_mode='linear')"
                )

    def sample(self, t: Any, xp: Any = np) -> ReferenceSample:
        """Evaluate at time(s) ``t`` [s]; see :class:`ReferenceSample` for shapes."""
        t = _time(t, xp)
        rx, ry, w = self.radius_x, self.radius_y, self.angular_rate
        angle = w * t + self.phase
        c, s = xp.cos(angle), xp.sin(angle)
        zero = xp.zeros_like(t)
        center = xp.asarray(self.center)
        position = center + xp.stack([rx * c, ry * s, self.climb_rate * t], axis=-1)
        vx, vy = -rx * w * s, ry * w * c
        velocity = xp.stack([vx, vy, zero + self.climb_rate], axis=-1)
        acceleration = xp.stack([-rx * w * w * c, -ry * w * w * s, zero], axis=-1)
        if self.heading_mode == "tangent":
            heading = xp.atan2(vy, vx)
            denominator = rx * rx * s * s + ry * ry * c * c  # > 0 since r_x, r_y > 0
            yaw_rate = rx * ry * w / denominator
        else:
            heading = self.heading0 + self.heading_rate * t
            yaw_rate = zero + self.heading_rate
        return ReferenceSample(position, velocity, acceleration, heading, yaw_rate)


def circle_reference(
    center: Any,
    radius: float,
    angular_rate: float,
    phase: float = 0.0,
    heading_mode: str = "tangent",
    heading0: float = 0.0,
    heading_rate: float = 0.0,
) -> HelixReference:
    """Horizontal circle of ``radius`` [m] at height ``center[2]``: a helix with zero climb."""
    return HelixReference(
        center=center,
        radius_x=radius,
        radius_y=radius,
        angular_rate=angular_rate,
        climb_rate=0.0,
        phase=phase,
        heading_mode=heading_mode,
        heading0=heading0,
        heading_rate=heading_rate,
    )


# ------------------------------------------------------------------------- paper presets


def empc_reference() -> LineReference:
    """EMPC scenario A leader path ([EMPC]; Wang et al., §5.1): x = y = z = t, φ = π/4.

    Printed: x_d = y_d = z_d = t, φ_d = π/4, u_d = √2 m/s, v_d = 0, w_d = 1 m/s, r_d = 0,
    target (20, 20, 20) (reached at t = 20 s).  The paper's kinematics (eq. 1) has ż = w
    with no depth convention, so z_d = t is taken literally in our z-up frame (the leader
    rises).  φ_d = π/4 equals the course atan2(1, 1), so the explicit heading is consistent.
    """
    return LineReference(start=(0.0, 0.0, 0.0), velocity=(1.0, 1.0, 1.0), heading=math.pi / 4)


def lmi_spiral() -> HelixReference:
    """LMI leader spiral ([LMI]; Yue et al., §4): x = 50 cos(0.002πt), y = 60 sin(0.002πt).

    Vertical: z = 0.06 t, taken literally as z up (a rising spiral; the paper's
    max_j z_j = 43.07 is the largest initial error norm of Definition 2, not a depth).
    Reconstruction: the heading is not printed; we use the tangent (course) heading, which at
    t = 0 is π/2, matching the leader's printed initial ψ = π/2 (and p(0) = (50, 0, 0)
    matches the printed leader start).
    """
    return HelixReference(
        center=(0.0, 0.0, 0.0),
        radius_x=50.0,
        radius_y=60.0,
        angular_rate=0.002 * math.pi,
        climb_rate=0.06,
    )


def pt_adrc_spiral_dive() -> HelixReference:
    """PT-ADRC target ([PT-ADRC]; Yao et al., §4): x = 7 cos(0.1t) − 27, y = 7 sin(0.1t), dive.

    The conversion printed ``x0 = 7 cos 0.1t 27``, ``z0 = 0.1 t 2`` (operators lost).  The
    mission is a *spiral dive* ("maneuver in a spiral to dive down"), and the initial
    depths 0.5, 3.2, 0.3, 2.8 m straddle 2 m by the ±1 m offsets, so the target's depth is
    d(t) = 0.1 t + 2 (our reconstruction, depth positive down).  In our z-up frame:
    **z(t) = −0.1 t − 2**.  This also agrees with one plausible reading of the garbled
    output-constraint bounds, z ∈ [−17 − 2 sin(0.02t), 2 + 2 sin(0.02t)] (satisfied by the
    ±1 m offsets for the first ~140 s), whereas a rising target would leave that band
    within ~40 s.  Heading: tangent; at t = 0 it is π/2, matching the printed initial
    ψ = 0.5π of all four AUVs.
    """
    return HelixReference(
        center=(-27.0, 0.0, -2.0),
        radius_x=7.0,
        radius_y=7.0,
        angular_rate=0.1,
        climb_rate=-0.1,
    )


def drpsc_circle(z0: float = -10.0, climb_rate: float = -0.1) -> HelixReference:
    """DRPSC virtual leader ([DRPSC]; Liu et al., §5): [8 cos(0.02t), 8 sin(0.02t), z_L, 0.001 t].

    Printed ``z_L = 0.1 t 10`` with the operator (and the signs of z_A(0) = 10 and of the
    observer's ẑ_L(0) = 9.5) uncertain.  We keep the physically consistent reading: the AUV
    starts 10 m deep and the leader descends at 0.1 m/s, i.e. depth d_L = 10 + 0.1 t, so the
    AUV stays below the four surface USVs for the whole 350 s run.  In our z-up frame:
    **z_L(t) = −10 − 0.1 t** (defaults ``z0 = −10``, ``climb_rate = −0.1``).  The literal
    NED reading z_L = 0.1 t − 10 corresponds to ``z0 = 10, climb_rate = −0.1`` here;
    pass other values to study it.  Heading: ψ_L = 0.001 t exactly as printed (linear mode),
    although the circle's course is 0.02 t + π/2.

    Args:
        z0: [m] leader height at t = 0 (z up).
        climb_rate: [m/s] leader ż (negative = diving).

    """
    return HelixReference(
        center=(0.0, 0.0, z0),
        radius_x=8.0,
        radius_y=8.0,
        angular_rate=0.02,
        climb_rate=climb_rate,
        heading_mode="linear",
        heading0=0.0,
        heading_rate=0.001,
    )


# ------------------------------------------------------------------------------- config

_PRESETS = {
    "empc": (empc_reference, ()),
    "lmi_spiral": (lmi_spiral, ()),
    "pt_adrc_spiral_dive": (pt_adrc_spiral_dive, ()),
    "drpsc_circle": (drpsc_circle, ("z0", "climb_rate")),
}
_HEADING_KEYS = ("heading_mode", "heading0", "heading0_deg", "heading_rate", "heading_rate_deg")


def make_reference(spec: dict) -> LineReference | HelixReference:
    """Build a reference from a config mapping with a ``type`` key.

    Types and keys (angles in rad, or in degrees under ``<name>_deg``):
        ``line``: ``start`` (3,), ``velocity`` (3,), optional ``heading``.
        ``helix``: ``center``, ``radius`` or ``radius_x`` + ``radius_y``, ``angular_rate``,
        ``climb_rate``, optional ``phase``, ``heading_mode``, ``heading0``, ``heading_rate``.
        ``circle``: as ``helix`` without ``climb_rate``.
        presets ``empc``, ``lmi_spiral``, ``pt_adrc_spiral_dive`` (no keys) and
        ``drpsc_circle`` (optional ``z0``, ``climb_rate``).

    Raises:
        ValueError: Unknown type, unknown key (named), missing key, or invalid value.

    """
    kind = spec_type(spec, "reference", ("line", "helix", "circle", *_PRESETS))
    where = f"reference (type {kind!r})"
    spec = {k: v for k, v in spec.items() if k != "type"}
    if kind in _PRESETS:
        builder, keys = _PRESETS[kind]
        check_keys(spec, where, keys)
        return builder(**spec)
    if kind == "line":
        check_keys(spec, where, ("start", "velocity", "heading", "heading_deg"),
                   ("start", "velocity"))
        heading = pop_angle(spec, "heading", where)
        return LineReference(spec["start"], spec["velocity"], heading)
    geometry = ("center", "radius", "radius_x", "radius_y", "angular_rate", "angular_rate_deg",
                "phase", "phase_deg", *_HEADING_KEYS)
    allowed = geometry + (("climb_rate",) if kind == "helix" else ())
    check_keys(spec, where, allowed, ("center",))
    if "radius" in spec and ("radius_x" in spec or "radius_y" in spec):
        raise ValueError(f"{where}: give 'radius' or 'radius_x' + 'radius_y', not both")
    radius = spec.pop("radius", None)
    radius_x = spec.pop("radius_x", radius)
    radius_y = spec.pop("radius_y", radius)
    if radius_x is None or radius_y is None:
        raise ValueError(f"{where}: missing required key 'radius' (or 'radius_x' + 'radius_y')")
    angular_rate = pop_angle(spec, "angular_rate", where)
    if angular_rate is None:
        raise ValueError(f"{where}: missing required key 'angular_rate'")
    if kind == "helix" and "climb_rate" not in spec:
        raise ValueError(f"{where}: missing required key 'climb_rate'")
    return HelixReference(
        center=spec["center"],
        radius_x=radius_x,
        radius_y=radius_y,
        angular_rate=angular_rate,
        climb_rate=spec.get("climb_rate", 0.0),
        phase=pop_angle(spec, "phase", where, 0.0),
        heading_mode=spec.get("heading_mode", "tangent"),
        heading0=pop_angle(spec, "heading0", where, 0.0),
        heading_rate=pop_angle(spec, "heading_rate", where, 0.0),
    )
