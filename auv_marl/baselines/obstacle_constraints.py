"""Smooth obstacle-avoidance constraints for the EMPC OCP (SPEC §1 eq. 40–41, 7).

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
"""

from __future__ import annotations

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


def slots_for(field: Any) -> ObstacleSlots:
    """Slot counts covering every obstacle of an ``ObstacleField`` (the map is known, SPEC §1)."""
    return ObstacleSlots(spheres=len(field.sphere_radii), cylinders=len(field.cylinder_radii),
                         boxes=len(field.box_centers))


def obstacle_params(field: Any, slots: ObstacleSlots, position: np.ndarray,
                    horizon_h: float) -> np.ndarray:
    """Numeric parameter block for ``field``; slots whose obstacle is farther than h are off.

    Args:
        field: The scenario's ``ObstacleField``.
        slots: Slot counts (at least the field's).
        position: (3,) own position, for the eq. (7) range test on the exact signed distance.
        horizon_h: h [m].

    """
    sd_all = field.signed_distance(position[None, :])[0] if field.n_obstacles else np.zeros(0)
    sd_grouped = sd_all[np.argsort(field.column_order)] if field.n_obstacles else sd_all
    out, col = [], 0
    far = 1e4
    for k in range(slots.spheres):
        if k < len(field.sphere_radii):
            act = float(sd_grouped[col] <= horizon_h)
            out += [*field.sphere_centers[k], field.sphere_radii[k], act]
            col += 1
        else:
            out += [far, far, far, 1.0, 0.0]
    for k in range(slots.cylinders):
        if k < len(field.cylinder_radii):
            act = float(sd_grouped[col] <= horizon_h)
            z0, z1 = field.cylinder_z_min[k], field.cylinder_z_max[k]
            out += [*field.cylinder_centers_xy[k], 0.5 * (z0 + z1), 0.5 * (z1 - z0),
                    field.cylinder_radii[k], act]
            col += 1
        else:
            out += [far, far, far, 1.0, 1.0, 0.0]
    for k in range(slots.boxes):
        if k < len(field.box_centers):
            act = float(sd_grouped[col] <= horizon_h)
            out += [*field.box_centers[k], *field.box_half_extents[k], act]
            col += 1
        else:
            out += [far, far, far, 1.0, 1.0, 1.0, 0.0]
    return np.asarray(out, dtype=float)
