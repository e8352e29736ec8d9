"""Smooth obstacle-avoidance constraints for the EMPC OCP ([EMPC] eq. 40–41, 7).

The paper writes C₃ = R_o − ‖p_i − p_o‖ ≤ 0 (eq. 41), i.e. a point obstacle.  For the extended
obstacles of Table 2 we keep the *safe distance* R_o from the obstacle's surface and write one
smooth (C², except at the obstacle's own centre) inequality per obstacle,

    c_o(p) = log G_o(p) ≥ 0,

where G_o < 1 exactly on an open superellipsoid that *contains* the obstacle inflated by R_o
(so c_o ≥ 0 implies clearance ≥ R_o — conservative, never optimistic):

- sphere, centre c, radius r:  G = ‖p − c‖² / (r + R_o)²  (exact: c ≥ 0 ⇔ clearance ≥ R_o);
- vertical cylinder, axis (c_x, c_y), caps z ∈ [z_c − h, z_c + h], radius r:
  G = (ρ²/s_r²)^q + ((z − z_c)/s_z)^{2q} with ρ² = (x − c_x)² + (y − c_y)²,
  s_r = 2^{1/(2q)} (r + R_o), s_z = 2^{1/(2q)} (h + R_o);
- axis-aligned box, centre c, half extents e: G = Σ_a ((p_a − c_a)/s_a)^{2q},
  s_a = 3^{1/(2q)} (e_a + R_o).

The factors m^{1/(2q)} (m = number of terms) make the superellipsoid pass through the corners
of the R_o-inflated cylinder/box (there every term equals 1/m), so the inflated solid lies
inside {G ≤ 1}.  With q = 4 the over-approximation is 9 % (cylinder) and 15 % (box) of the
inflated size near the corners and edges, and zero at the face centres.  The log keeps the
constraint well scaled far away, where G grows like distance^{2q}.

Each constraint is multiplied by an ``active`` flag (0/1 parameter): obstacles farther than
h from the vehicle are ignored (eq. 7), and an inactive slot is the trivially true 0 ≥ 0.

The rows hold at the sampling instants of the prediction only.  :func:`inter_sample_margin`
and :func:`one_step_deviation` give the tightening that keeps R_o *between* the samples and
against the disturbance over one sample (the EMPC policy builds its rows with
R_o + both, and re-solves when the next sample would break R_o + the first).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

Q_EXPONENT = 4
"""q: half the superellipsoid exponent (2q = 8)."""


@dataclass(frozen=True)
class ObstacleSlots:
    """How many obstacle slots of each kind the OCP has (a structural, build-time choice)."""

    spheres: int = 0
    cylinders: int = 0
    boxes: int = 0

    @property
    def param_size(self) -> int:
        """Length of the obstacle parameter block (geometry + active flag per slot)."""
        return 5 * self.spheres + 6 * self.cylinders + 7 * self.boxes

    @property
    def count(self) -> int:
        """Total number of slots."""
        return self.spheres + self.cylinders + self.boxes


def _pow_q(t: Any) -> Any:
    """t^q for q = 4 by two squarings (cheaper derivatives than a generic power)."""
    t2 = t * t
    return t2 * t2


def obstacle_values(p: Any, params: Any, slots: ObstacleSlots, safe: float) -> list:
    """``[(active, log G_o(p))]`` per slot, for a CasADi 3-vector ``p`` (module docstring).

    Args:
        p: (3 × 1) position.
        params: the slot parameter block (length ``slots.param_size``), layout: spheres
            ``[c(3), r, active]``, cylinders ``[c_xy(2), z_c, half_height, r, active]``,
            boxes ``[c(3), e(3), active]``.
        slots: The slot counts.
        safe: R_o [m].

    """
    out = []
    q = Q_EXPONENT  # _pow_q hard-codes q = 4
    i = 0
    for _ in range(slots.spheres):
        c, r, act = params[i:i + 3], params[i + 3], params[i + 4]
        d = p - c
        out.append((act, ca.log(ca.dot(d, d) / (r + safe) ** 2)))
        i += 5
    k2 = 2.0 ** (1.0 / (2 * q))
    for _ in range(slots.cylinders):
        cxy, zc, hh, r, act = params[i:i + 2], params[i + 2], params[i + 3], params[i + 4], \
            params[i + 5]
        d = p[:2] - cxy
        s_r, s_z = k2 * (r + safe), k2 * (hh + safe)
        out.append((act, ca.log(_pow_q(ca.dot(d, d) / s_r**2) + _pow_q(((p[2] - zc) / s_z) ** 2))))
        i += 6
    k3 = 3.0 ** (1.0 / (2 * q))
    for _ in range(slots.boxes):
        c, e, act = params[i:i + 3], params[i + 3:i + 6], params[i + 6]
        total = 0
        for a in range(3):
            total = total + _pow_q(((p[a] - c[a]) / (k3 * (e[a] + safe))) ** 2)
        out.append((act, ca.log(total)))
        i += 7
    return out


def inter_sample_margin(limits: np.ndarray, c0: float, dt: float, safe: float) -> float:
    """m_s ≥ 0 such that clearance ≥ R_o + m_s at two consecutive samples keeps ≥ R_o between.

    Kinematic AUV (Wang et al., eq. 1–2): over one sample T_p the inputs [u, v, w, r] are
    held, |u|, |v|, |w| ≤ a, |r| ≤ r̄, and the world-frame disturbance is held with
    ‖C‖ ≤ C₀ (zero-order hold of the plant, no water current).  Let p_k, p_{k+1} be the
    positions at the samples, D = the smaller of their clearances from one convex obstacle K
    (sphere, cylinder, box: each is convex; a field's clearance is the minimum over its
    obstacles, so one obstacle at a time suffices).

    1. Chord.  For every y ∈ K both ends are outside the ball B(y, D).  A segment of length ℓ
       whose ends lie outside B(y, D) stays at distance ≥ √(D² − ℓ²/4) from y (the nearest
       point of its line, at distance h from y, splits it into parts a + b = ℓ with
       √(h² + a²), √(h² + b²) ≥ D, so ℓ ≥ 2√(D² − h²)).  Hence every point of the chord has
       clearance ≥ √(D² − ℓ²/4), with ℓ ≤ v̄ T_p, v̄ = ‖(a, a, a)‖ + C₀ the speed bound.
    2. Arc.  The world velocity is R(ψ(t))[u, v] + [0, 0, w] + C: only its horizontal body
       part (norm ≤ a√2) varies, turning at |ψ̇| ≤ r̄ + C₀.  With the time-parametrised chord
       c(t) = p_k + (t/T_p)(p_{k+1} − p_k), p(t) − c(t) = ∫₀ᵗ (v − v̄) − (t/T_p)∫₀^{T_p} (v − v̄)
       for v̄ = v(T_p/2), and ‖v(τ) − v̄‖ ≤ a√2 (r̄ + C₀)|τ − T_p/2|, so
       ‖p(t) − c(t)‖ ≤ s = a√2 (r̄ + C₀) T_p²/2.
    3. Clearance is 1-Lipschitz: clearance(p(t)) ≥ √(D² − ℓ²/4) − s ≥ R_o whenever
       D ≥ √((R_o + s)² + (v̄ T_p/2)²).  So m_s = √((R_o + s)² + (v̄ T_p/2)²) − R_o.

    (Scenario B: a = 2, r̄ = 1, C₀ = 0.05, T_p = 0.1 s, R_o = 1 m: s = 0.015 m, v̄ T_p/2 =
    0.176 m, m_s = 0.030 m — against v̄ T_p/2 = 0.176 m for the 1-Lipschitz bound alone.)

    Args:
        limits: (4,) input bounds ``[a_u, a_v, a_w, r̄]``.
        c0: C₀, bound on ‖C(t)‖ [m/s, rad/s].
        dt: T_p [s].
        safe: R_o [m].

    """
    limits = np.asarray(limits, dtype=float)
    if limits.shape != (4,) or np.any(limits <= 0) or not (dt > 0 and c0 >= 0 and safe > 0):
        raise ValueError(f"inter_sample_margin: need limits (4,) > 0, dt > 0, c0 >= 0, "
                         f"safe > 0; got {limits}, {dt}, {c0}, {safe}")
    speed = float(np.linalg.norm(limits[:3])) + c0
    arc = float(np.linalg.norm(limits[:2])) * (limits[3] + c0) * dt**2 / 2.0
    return math.sqrt((safe + arc) ** 2 + (speed * dt / 2.0) ** 2) - safe


def one_step_deviation(limits: np.ndarray, c0: float, dt: float) -> float:
    """Bound on ‖p_{k+1} − p̂_{k+1}‖: the plant vs. its nominal one-step prediction.

    p̂_{k+1} is the nominal model (C = 0) from the measured η(t_k) under the input about to
    be applied.  The disturbance adds ≤ C₀ T_p directly, and its yaw part turns the
    horizontal body velocity (norm ≤ a√2) by ≤ C₀ τ after τ, adding ≤ a√2 C₀ T_p²/2:
    ε₁ = C₀ T_p (1 + a√2 T_p / 2) (Wang et al., eq. 1, with ‖C‖ ≤ C₀).
    """
    limits = np.asarray(limits, dtype=float)
    return c0 * dt * (1.0 + float(np.linalg.norm(limits[:2])) * dt / 2.0)


def slots_for(field: Any) -> ObstacleSlots:
    """Slot counts covering every obstacle of an ``ObstacleField`` (the map is known, [EMPC])."""
    return ObstacleSlots(spheres=len(field.sphere_radii), cylinders=len(field.cylinder_radii),
                         boxes=len(field.box_centers))


class ObstacleParams:
    """The OCP's numeric obstacle parameter block for one field, laid out once.

    Only the active flags change between solves (the map is known, Assumptions 1–2), so the
    geometry is written once and :meth:`__call__` sets the flags.

    Args:
        field: The scenario's ``ObstacleField``.
        slots: Slot counts (at least the field's); unused slots are far away and off.

    """

    def __init__(self, field: Any, slots: ObstacleSlots) -> None:
        # obstacle index of each kind-grouped column (the field orders its SDF columns by
        # obstacle, ``column_order`` maps obstacle → grouped column)
        by_column = np.argsort(field.column_order) if field.n_obstacles else np.zeros(0, int)
        out: list = []
        flag_at, flag_obstacle = [], []
        far, col = 1e4, 0
        kinds = (
            (slots.spheres, len(field.sphere_radii), [far, far, far, 1.0],
             lambda k: [*field.sphere_centers[k], field.sphere_radii[k]]),
            (slots.cylinders, len(field.cylinder_radii), [far, far, far, 1.0, 1.0],
             lambda k: [*field.cylinder_centers_xy[k],
                        0.5 * (field.cylinder_z_min[k] + field.cylinder_z_max[k]),
                        0.5 * (field.cylinder_z_max[k] - field.cylinder_z_min[k]),
                        field.cylinder_radii[k]]),
            (slots.boxes, len(field.box_centers), [far, far, far, 1.0, 1.0, 1.0],
             lambda k: [*field.box_centers[k], *field.box_half_extents[k]]),
        )
        for n_slots, n_real, unused, geometry in kinds:
            for k in range(n_slots):
                if k < n_real:
                    out += geometry(k)
                    flag_at.append(len(out))
                    flag_obstacle.append(int(by_column[col]))
                    col += 1
                    out.append(0.0)
                else:
                    out += [*unused, 0.0]
        self.base = np.asarray(out, dtype=float)
        self._flag_at = np.asarray(flag_at, dtype=int)
        self._flag_obstacle = np.asarray(flag_obstacle, dtype=int)

    def __call__(self, in_range: np.ndarray) -> np.ndarray:
        """Parameter block with obstacle o's slot active iff ``in_range[o]`` (field order)."""
        out = self.base.copy()
        out[self._flag_at] = np.asarray(in_range, dtype=float)[self._flag_obstacle]
        return out


def obstacle_params(field: Any, slots: ObstacleSlots, position: np.ndarray,
                    horizon_h: float) -> np.ndarray:
    """Numeric parameter block for ``field``; slots whose obstacle is farther than h are off.

    Args:
        field: The scenario's ``ObstacleField``.
        slots: Slot counts (at least the field's).
        position: (3,) own position, for the eq. (7) range test on the exact signed distance.
        horizon_h: h [m].

    """
    sd = field.signed_distance(position[None, :])[0] if field.n_obstacles else np.zeros(0)
    return ObstacleParams(field, slots)(sd <= horizon_h)


def bounding_boxes(field: Any) -> tuple[np.ndarray, np.ndarray]:
    """Each obstacle's axis-aligned bounding box: centres (K, 3), half extents (K, 3)."""
    cylinder_mid = 0.5 * (field.cylinder_z_min + field.cylinder_z_max)
    cylinder_half = 0.5 * (field.cylinder_z_max - field.cylinder_z_min)
    radii = field.cylinder_radii
    centres = np.concatenate([
        field.sphere_centers, np.column_stack([field.cylinder_centers_xy, cylinder_mid]),
        field.box_centers]).reshape(-1, 3)
    halves = np.concatenate([
        np.repeat(field.sphere_radii[:, None], 3, axis=1),
        np.column_stack([radii, radii, cylinder_half]), field.box_half_extents]).reshape(-1, 3)
    return centres, halves


def obstacle_conflicts(field: Any, own: np.ndarray, safe: float, radius: float,
                       boxes: tuple[np.ndarray, np.ndarray] | None = None) -> bool:
    """Whether the compatibility constraint and the obstacle constraints exclude each other.

    ``own`` (N+1, 3): the own assumed trajectory p̂_i; ``radius``: the compatibility radius of
    eq. (35), which binds at stages k ≥ 1.  The field's signed distances are exact, hence
    1-Lipschitz: every p with ‖p − p̂_i,k‖ ≤ radius has clearance ≤ sd_o(p̂_i,k) + radius.  If
    that is < R_o for some obstacle o and stage k, no such p has clearance ≥ R_o, so none
    satisfies c_o(p) ≥ 0 (which implies clearance ≥ R_o, module docstring): the OCP with the
    compatibility constraint is infeasible.  Every obstacle counts, in range h or not: the
    constraint of each is in the NLP.

    ``boxes`` (``bounding_boxes(field)``): skip the exact signed distances when every stage
    outside every bounding box is ≥ R_o − radius from it (the distance to a box bounds the
    distance to what it contains from below) and no stage is inside one; same answer.
    """
    if not field.n_obstacles:
        return False
    points = np.asarray(own, dtype=float)[1:]
    if boxes is not None:
        gap = np.abs(points[:, None, :] - boxes[0][None]) - boxes[1][None]
        inside = np.all(gap <= 0.0, axis=-1)
        to_box = np.sqrt(np.sum(np.maximum(gap, 0.0) ** 2, axis=-1))
        if not inside.any() and float(np.min(to_box)) + radius >= safe:
            return False
    sd = field.signed_distance(points)
    return bool(float(np.min(sd)) + radius < safe)


class RangeMonitor:
    """Which obstacles are within h of a moving point (eq. 7), without an SDF call per step.

    The field's signed distances are exact (``world/_sdf.py``), hence 1-Lipschitz in the
    point: after an exact evaluation at p₀ with distances d_o, no flag ``d_o ≤ h`` can change
    while ‖p − p₀‖ < min_o |d_o − h|, so the exact SDF is re-evaluated only once the point
    has moved that far.  ``evaluations`` counts the exact evaluations.

    Args:
        field: The scenario's ``ObstacleField``.
        horizon_h: h [m] (``math.inf``: every obstacle counts).

    """

    def __init__(self, field: Any, horizon_h: float) -> None:
        self.field, self.horizon_h = field, float(horizon_h)
        self._at: np.ndarray | None = None
        self._flags = np.zeros(field.n_obstacles, dtype=bool)
        self._radius = 0.0
        self.evaluations = 0

    def __call__(self, position: np.ndarray) -> np.ndarray:
        """(K,) bool, obstacle o (field order) has signed distance ≤ h from ``position``."""
        if not self.field.n_obstacles:
            return self._flags
        if self._at is not None and float(np.linalg.norm(position - self._at)) < self._radius:
            return self._flags
        sd = self.field.signed_distance(np.asarray(position, dtype=float)[None, :])[0]
        self.evaluations += 1
        self._at = np.array(position, dtype=float)
        self._flags = sd <= self.horizon_h
        self._radius = float(np.min(np.abs(sd - self.horizon_h)))
        return self._flags
