"""Formation geometry: desired follower positions relative to the leader.

Every formation gives world-frame offsets δ_i(t) so that follower i's desired position is
``p_d,i = p_L + δ_i`` (z up; docs/architecture.md) and desired velocity ``ṗ_L + δ̇_i``:

* ``offsets(t, leader_heading, xp) -> B + (n, 3)`` [m]
* ``offset_rates(t, leader_heading, leader_yaw_rate, xp) -> B + (n, 3)`` [m/s]
* ``n_followers``
* ``time_invariant``: True when ``offsets`` does not depend on ``t`` (for every finite ``t``
  the values are exactly those at ``t = 0``), so callers may evaluate them once

``t`` [s], ``leader_heading`` ψ_L [rad] and ``leader_yaw_rate`` ψ̇_L [rad/s] are scalars or
arrays broadcastable to a batch shape ``B`` (``()`` for one instant); they may be JAX
tracers.  Follower order is the row order given.  The desired heading of a follower is the
leader's ([EMPC] eq. 3, φ_d = φ_L); that is the controller's concern, not this module's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real
from typing import Any, ClassVar, Protocol

import numpy as np

from auv_marl.world._validation import (
    check_array,
    check_choice,
    check_keys,
    check_scalar,
    per_follower,
    pop_angle,
    spec_type,
)
from auv_marl.world.references import ReferenceSample

__all__ = [
    "FixedOffsets",
    "Formation",
    "LengthAzimuthFormation",
    "RotatingOffsets",
    "drpsc_formation",
    "empc_triangle",
    "formation_targets",
    "lmi_formation",
    "make_formation",
    "pt_adrc_formation",
    "ring_formation",
]


class Formation(Protocol):
    """Interface shared by all formations (see the module docstring)."""

    time_invariant: ClassVar[bool]

    @property
    def n_followers(self) -> int:
        """Number of followers n."""
        ...

    def offsets(self, t: Any, leader_heading: Any, xp: Any = np) -> Any:
        """World-frame offsets δ_i, shape ``B + (n, 3)`` [m]."""
        ...

    def offset_rates(self, t: Any, leader_heading: Any, leader_yaw_rate: Any, xp: Any = np) -> Any:
        """Time derivatives δ̇_i, shape ``B + (n, 3)`` [m/s]."""
        ...


def _batch(xp: Any, *values: Any) -> Any:
    """Return a float zero array with the broadcast shape of ``values`` (batch shape B)."""
    zero = xp.asarray(0.0)
    for value in values:
        zero = zero + 0.0 * xp.asarray(value)
    return zero


def formation_targets(
    formation: Formation, leader: ReferenceSample, t: Any, xp: Any = np
) -> tuple[Any, Any]:
    """Desired follower positions and velocities from a leader sample.

    Args:
        formation: Any :class:`Formation`.
        leader: Leader reference (or estimate) at ``t``; position/velocity ``B + (3,)``.
        t: [s] time(s), broadcastable to ``B``.
        xp: Array namespace.

    Returns:
        ``(positions, velocities)``, each ``B + (n, 3)``: p_L + δ_i [m] and ṗ_L + δ̇_i [m/s].

    """
    delta = formation.offsets(t, leader.heading, xp)
    delta_dot = formation.offset_rates(t, leader.heading, leader.yaw_rate, xp)
    position = xp.asarray(leader.position)[..., None, :]
    velocity = xp.asarray(leader.velocity)[..., None, :]
    return position + delta, velocity + delta_dot


@dataclass(frozen=True, eq=False, init=False)
class FixedOffsets:
    """Constant offsets, in the world frame or rotating with the leader's heading.

    Constructed as ``FixedOffsets(offsets, frame="world")``; the rows are stored as
    ``offset_vectors`` because ``offsets`` is the evaluation method.

    For ``frame="leader"`` the rows are leader-frame vectors [forward, left, up] rotated by
    R_z(ψ_L): δ = [c d_x − s d_y, s d_x + c d_y, d_z], δ̇ = ψ̇_L [−s d_x − c d_y,
    c d_x − s d_y, 0] with c = cos ψ_L, s = sin ψ_L.

    Attributes:
        offset_vectors: ``(n, 3)`` [m], one row per follower (the ``offsets`` argument).
        frame: ``"world"`` or ``"leader"``.

    """

    offset_vectors: Any
    frame: str
    time_invariant: ClassVar[bool] = True

    def __init__(self, offsets: Any, frame: str = "world") -> None:
        object.__setattr__(self, "offset_vectors", offsets)
        object.__setattr__(self, "frame", frame)
        self.__post_init__()

    def __post_init__(self) -> None:
        check_array(self, "offset_vectors", (None, 3), label="offsets")
        check_choice(self, "frame", ("world", "leader"))

    @property
    def n_followers(self) -> int:
        """Number of followers n."""
        return int(self.offset_vectors.shape[0])

    def offsets(self, t: Any, leader_heading: Any, xp: Any = np) -> Any:
        """World-frame offsets, shape ``B + (n, 3)`` [m]."""
        d = xp.asarray(self.offset_vectors)
        zero = _batch(xp, t, leader_heading)[..., None]
        if self.frame == "world":
            return zero[..., None] + d
        psi = xp.asarray(leader_heading)[..., None] + zero
        c, s = xp.cos(psi), xp.sin(psi)
        dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
        return xp.stack([c * dx - s * dy, s * dx + c * dy, zero + dz], axis=-1)

    def offset_rates(self, t: Any, leader_heading: Any, leader_yaw_rate: Any, xp: Any = np) -> Any:
        """Offset rates, shape ``B + (n, 3)`` [m/s] (zero in the world frame)."""
        d = xp.asarray(self.offset_vectors)
        zero = _batch(xp, t, leader_heading, leader_yaw_rate)[..., None]
        if self.frame == "world":
            return zero[..., None] + 0.0 * d
        psi = xp.asarray(leader_heading)[..., None] + zero
        rate = xp.asarray(leader_yaw_rate)[..., None] + zero
        c, s = xp.cos(psi), xp.sin(psi)
        dx, dy = d[:, 0], d[:, 1]
        return xp.stack([rate * (-s * dx - c * dy), rate * (c * dx - s * dy), zero + 0.0 * dx],
                        axis=-1)


@dataclass(frozen=True, eq=False)
class LengthAzimuthFormation:
    """EMPC length–azimuth formation ([EMPC], eq. 3).

    δ_i = [−l_i cos(ψ_L + φ_iL), −l_i sin(ψ_L + φ_iL), dz_i];
    δ̇_i = ψ̇_L [l_i sin(ψ_L + φ_iL), −l_i cos(ψ_L + φ_iL), 0].
    The paper's garbled depth line (z_d = z_L − z_i) is read as "leader depth plus a constant
    depth offset" ([EMPC]), i.e. dz_i, z up.

    Attributes:
        lengths: ``(n,)`` [m] ≥ 0, distance l_iL behind the leader.
        azimuths: ``(n,)`` [rad], φ_iL (``azimuths_deg`` at the config edge).
        depth_offsets: ``(n,)`` [m], vertical offsets dz_i (z up); ``None`` → zeros.

    """

    lengths: Any
    azimuths: Any
    depth_offsets: Any = None
    time_invariant: ClassVar[bool] = True

    def __post_init__(self) -> None:
        check_array(self, "lengths", (None,), nonnegative=True)
        n = self.lengths.shape[0]
        if self.depth_offsets is None and isinstance(self.lengths, np.ndarray):
            object.__setattr__(self, "depth_offsets", np.zeros(n))
        check_array(self, "azimuths", (n,))
        check_array(self, "depth_offsets", (n,))

    @property
    def n_followers(self) -> int:
        """Number of followers n."""
        return int(self.lengths.shape[0])

    def offsets(self, t: Any, leader_heading: Any, xp: Any = np) -> Any:
        """World-frame offsets, shape ``B + (n, 3)`` [m]."""
        zero = _batch(xp, t, leader_heading)[..., None]
        angle = xp.asarray(leader_heading)[..., None] + xp.asarray(self.azimuths) + zero
        length = xp.asarray(self.lengths)
        dz = (0.0 if self.depth_offsets is None else xp.asarray(self.depth_offsets)) + zero
        return xp.stack([-length * xp.cos(angle), -length * xp.sin(angle), dz], axis=-1)

    def offset_rates(self, t: Any, leader_heading: Any, leader_yaw_rate: Any, xp: Any = np) -> Any:
        """Offset rates, shape ``B + (n, 3)`` [m/s]."""
        zero = _batch(xp, t, leader_heading, leader_yaw_rate)[..., None]
        angle = xp.asarray(leader_heading)[..., None] + xp.asarray(self.azimuths) + zero
        rate = xp.asarray(leader_yaw_rate)[..., None] + zero
        length = xp.asarray(self.lengths)
        return xp.stack(
            [rate * length * xp.sin(angle), -rate * length * xp.cos(angle), zero + 0.0 * angle],
            axis=-1,
        )


@dataclass(frozen=True, eq=False)
class RotatingOffsets:
    """PT-ADRC time-varying offsets ([PT-ADRC], Table 3), world frame.

    δ_i = [a_x,i cos(ωt + φ_i), a_y,i sin(ωt + φ_i), a_z,i];
    δ̇_i = [−a_x,i ω sin(ωt + φ_i), a_y,i ω cos(ωt + φ_i), 0].  The leader heading is ignored.

    Attributes:
        amplitudes: ``(n, 3)`` [m], rows (a_x, a_y, a_z); signs select the side.
        angular_rate: ω [rad/s].
        phase: ``(n,)`` [rad]; ``None`` → zeros.

    """

    amplitudes: Any
    angular_rate: Any
    phase: Any = None
    time_invariant: ClassVar[bool] = False

    def __post_init__(self) -> None:
        check_array(self, "amplitudes", (None, 3))
        check_scalar(self, "angular_rate")
        n = self.amplitudes.shape[0]
        if self.phase is None and isinstance(self.amplitudes, np.ndarray):
            object.__setattr__(self, "phase", np.zeros(n))
        check_array(self, "phase", (n,))

    @property
    def n_followers(self) -> int:
        """Number of followers n."""
        return int(self.amplitudes.shape[0])

    def _angle(self, xp: Any, zero: Any, t: Any) -> Any:
        phase = 0.0 if self.phase is None else xp.asarray(self.phase)
        return self.angular_rate * xp.asarray(t)[..., None] + phase + zero

    def offsets(self, t: Any, leader_heading: Any, xp: Any = np) -> Any:
        """World-frame offsets, shape ``B + (n, 3)`` [m]."""
        zero = _batch(xp, t, leader_heading)[..., None]
        angle = self._angle(xp, zero, t)
        a = xp.asarray(self.amplitudes)
        return xp.stack([a[:, 0] * xp.cos(angle), a[:, 1] * xp.sin(angle), zero + a[:, 2]],
                        axis=-1)

    def offset_rates(self, t: Any, leader_heading: Any, leader_yaw_rate: Any, xp: Any = np) -> Any:
        """Offset rates, shape ``B + (n, 3)`` [m/s]."""
        zero = _batch(xp, t, leader_heading, leader_yaw_rate)[..., None]
        angle = self._angle(xp, zero, t)
        a = xp.asarray(self.amplitudes)
        w = self.angular_rate
        return xp.stack(
            [-a[:, 0] * w * xp.sin(angle), a[:, 1] * w * xp.cos(angle), zero + 0.0 * a[:, 2]],
            axis=-1,
        )


# ------------------------------------------------------------------------- presets


def empc_triangle() -> LengthAzimuthFormation:
    """EMPC equilateral triangle ([EMPC], §5.1): l = 4 m, φ_iL = ∓π/6, same depth.

    The paper prints one azimuth, π/6; the ±π/6 pair puts both followers 4 m behind the
    leader and 2·4·sin(π/6) = 4 m apart.  Reconstruction: AUV1 gets −π/6 (behind-left of the
    direction of travel) and AUV2 +π/6 (behind-right), because both scenarios start AUV1 to
    the left of AUV2 relative to the leader's course (A: (−3, 4) vs (2, 3); B: y = 10 vs −7).
    """
    return LengthAzimuthFormation(
        lengths=(4.0, 4.0), azimuths=(-math.pi / 6, math.pi / 6), depth_offsets=(0.0, 0.0)
    )


def pt_adrc_formation() -> RotatingOffsets:
    """PT-ADRC offsets ([PT-ADRC], Table 3): δ_i = [±2 cos(t/10), ±2 sin(t/10), ±1].

    The table's signs were lost.  Reconstruction from the initial positions (Table 2)
    against the target at t = 0, (−20, 0, depth 2): AUV1 (−22.5, depth 0.5) and AUV2
    (−22.3, depth 3.2) sit at x-offset −2, AUV3 (−17.7, 0.3) and AUV4 (−17.8, 2.8) at +2;
    AUV1/AUV3 are 1 m shallower (z offset +1, z up) and AUV2/AUV4 1 m deeper (−1).  The
    y-amplitude takes the x-amplitude's sign so the offsets are radial with respect to the
    target's circle (phase t/10 equals the target's 0.1 t): radii 9 m and 5 m.
    """
    return RotatingOffsets(
        amplitudes=((-2.0, -2.0, 1.0), (-2.0, -2.0, -1.0), (2.0, 2.0, 1.0), (2.0, 2.0, -1.0)),
        angular_rate=0.1,
    )


def drpsc_formation() -> FixedOffsets:
    """DRPSC offsets ([DRPSC], §5): AUV at the leader, four USVs on a 2 m square, world frame.

    Order = the paper's node order: row 0 the AUV (β_A = 0), rows 1–4 USV1–USV4.  The
    printed β_s,k = [1, 1, 0] lost their signs; from the initial x of the USVs (6.2, 9.4,
    8.6, 6.5 against x_L(0) = 8) USV1 and USV4 sit at −1, USV2 and USV3 at +1; the y signs
    are chosen to make a square: USV1 (−1, 1), USV2 (1, 1), USV3 (1, −1), USV4 (−1, −1).  The
    z component of a USV offset is irrelevant (3-DOF surface vehicles).
    """
    return FixedOffsets(
        offsets=((0.0, 0.0, 0.0), (-1.0, 1.0, 0.0), (1.0, 1.0, 0.0), (1.0, -1.0, 0.0),
                 (-1.0, -1.0, 0.0)),
        frame="world",
    )


def lmi_formation() -> FixedOffsets:
    """LMI offsets Δd_1…Δd_5 ([LMI]), world frame (the consensus acts on world states).

    Printed magnitudes: (40, 40, 0), (20, 20, 0), (20, 20, 20), (40, 40, 0), (60, 60, 0) with
    every sign lost.  Reconstruction: a V trailing the leader, left arm Δd_2, Δd_1 at
    (−20, 20), (−40, 40) and right arm Δd_3, Δd_4, Δd_5 at (−20, −20), (−40, −40), (−60, −60),
    with Δd_3 raised 20 m (z up).  All offsets are distinct (Δd_1 and Δd_4 must differ).
    """
    return FixedOffsets(
        offsets=((-40.0, 40.0, 0.0), (-20.0, 20.0, 0.0), (-20.0, -20.0, 20.0),
                 (-40.0, -40.0, 0.0), (-60.0, -60.0, 0.0)),
        frame="world",
    )


def ring_formation(
    n_followers: int,
    radius: float,
    depth_offset: float = 0.0,
    frame: str = "leader",
    phase: float = 0.0,
) -> FixedOffsets:
    """``n_followers`` evenly spaced on a horizontal circle around the leader.

    Follower i (0-based) sits at angle phase + π + 2πi/n (so with the default phase the first
    follower is directly behind the leader in the leader frame), radius ``radius`` [m] and
    vertical offset ``depth_offset`` [m] (z up).
    """
    if isinstance(n_followers, bool) or not isinstance(n_followers, int) or n_followers < 1:
        raise ValueError(f"ring_formation: n_followers = {n_followers!r}: expected an int >= 1")
    if isinstance(radius, bool) or not isinstance(radius, Real) or not radius > 0:
        raise ValueError(f"ring_formation: radius = {radius!r}: expected a number > 0")
    angles = phase + math.pi + 2.0 * math.pi * np.arange(n_followers) / n_followers
    rows = np.stack([radius * np.cos(angles), radius * np.sin(angles),
                     np.full(n_followers, float(depth_offset))], axis=-1)
    return FixedOffsets(offsets=rows, frame=frame)


# ------------------------------------------------------------------------------ config

_PRESETS = {
    "empc": empc_triangle,
    "lmi": lmi_formation,
    "pt_adrc": pt_adrc_formation,
    "drpsc": drpsc_formation,
}


def make_formation(
    spec: dict, n_followers: int
) -> FixedOffsets | LengthAzimuthFormation | RotatingOffsets:
    """Build a formation from a config mapping and check it has ``n_followers`` rows.

    Types and keys (angles in rad, or degrees under ``<name>_deg``):
        ``fixed``: ``offsets`` (n, 3), optional ``frame`` ("world" | "leader").
        ``length_azimuth``: ``lengths`` (n,) or scalar, ``azimuths`` / ``azimuths_deg`` (n,),
        optional ``depth_offsets`` (n,) or scalar.
        ``rotating``: ``amplitudes`` (n, 3) or one row, ``angular_rate`` (/``_deg``),
        optional ``phase`` (/``_deg``) (n,) or scalar.
        ``ring``: ``radius``, optional ``depth_offset``, ``frame`` (default "leader"),
        ``phase`` (/``_deg``).
        presets ``empc``, ``lmi``, ``pt_adrc``, ``drpsc`` (no keys).

    Raises:
        ValueError: Unknown type or key (named), or a follower count other than
            ``n_followers`` ("expected … got …").

    """
    kinds = ("fixed", "length_azimuth", "rotating", "ring", *_PRESETS)
    kind = spec_type(spec, "formation", kinds)
    where = f"formation (type {kind!r})"
    spec = {k: v for k, v in spec.items() if k != "type"}
    n = n_followers
    if kind in _PRESETS:
        check_keys(spec, where, ())
        formation = _PRESETS[kind]()
    elif kind == "fixed":
        check_keys(spec, where, ("offsets", "frame"), ("offsets",))
        offsets = per_follower(spec["offsets"], n, "offsets", where, width=3)
        formation = FixedOffsets(offsets, spec.get("frame", "world"))
    elif kind == "length_azimuth":
        check_keys(spec, where, ("lengths", "azimuths", "azimuths_deg", "depth_offsets"),
                   ("lengths",))
        azimuths = pop_angle(spec, "azimuths", where)
        if azimuths is None:
            raise ValueError(f"{where}: missing required key 'azimuths' (or 'azimuths_deg')")
        formation = LengthAzimuthFormation(
            lengths=per_follower(spec["lengths"], n, "lengths", where),
            azimuths=per_follower(azimuths, n, "azimuths", where),
            depth_offsets=per_follower(spec.get("depth_offsets", 0.0), n, "depth_offsets", where),
        )
    elif kind == "rotating":
        check_keys(spec, where, ("amplitudes", "angular_rate", "angular_rate_deg", "phase",
                                 "phase_deg"), ("amplitudes",))
        rate = pop_angle(spec, "angular_rate", where)
        if rate is None:
            raise ValueError(f"{where}: missing required key 'angular_rate'")
        formation = RotatingOffsets(
            amplitudes=per_follower(spec["amplitudes"], n, "amplitudes", where, width=3),
            angular_rate=rate,
            phase=per_follower(pop_angle(spec, "phase", where, 0.0), n, "phase", where),
        )
    else:
        check_keys(spec, where, ("radius", "depth_offset", "frame", "phase", "phase_deg"),
                   ("radius",))
        phase = pop_angle(spec, "phase", where, 0.0)
        formation = ring_formation(n, spec["radius"], spec.get("depth_offset", 0.0),
                                   spec.get("frame", "leader"), phase)
    if formation.n_followers != n:
        raise ValueError(
            f"{where}: defines {formation.n_followers} followers, expected n_followers = {n}"
        )
    return formation
