"""Static obstacles ([EMPC]: spheres, vertical cylinders, boxes) and batched distance queries.

World frame, z up, metres.  ``ObstacleField`` stores the obstacles grouped by kind as
stacked numpy arrays and answers, for query points ``(..., 3)`` (typically ``(m, 3)``):

* ``signed_distance`` → ``(..., K)``: exact Euclidean SDF, negative inside;
* ``signed_distance_and_gradient`` → ``(..., K)``, ``(..., K, 3)`` unit outward normals;
* ``nearest(points, k, sensing_range)`` → the k closest obstacles within range ([EMPC]
  eq. 7: only obstacles closer than h count), zero-padded with a mask.

Obstacle columns follow the order given.  Kernels and tie-breaking rules: ``_sdf.py``.
Obstacle geometry is static scenario data: it must be concrete (numbers / numpy arrays) when
the field is built; the query points may be JAX arrays or tracers.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auv_marl.world._sdf import grouped_box_sdf
from auv_marl.world._validation import check_array, check_keys, check_scalar, pop_radius, spec_type

__all__ = [
    "Box",
    "ObstacleField",
    "Sphere",
    "VerticalCylinder",
    "empc_obstacles",
    "make_obstacles",
    "select_nearest",
]


@dataclass(frozen=True, eq=False)
class Sphere:
    """Solid sphere.

    Attributes:
        center: ``(3,)`` [m].
        radius: [m] > 0.

    """

    center: Any
    radius: Any

    def __post_init__(self) -> None:
        check_array(self, "center", (3,))
        check_scalar(self, "radius", positive=True)


@dataclass(frozen=True, eq=False)
class VerticalCylinder:
    """Finite solid cylinder with vertical axis and flat caps.

    Attributes:
        center_xy: ``(2,)`` [m], horizontal position of the axis.
        z_min: [m], bottom cap height (z up).
        z_max: [m], top cap height, > ``z_min``.
        radius: [m] > 0.

    """

    center_xy: Any
    z_min: Any
    z_max: Any
    radius: Any

    def __post_init__(self) -> None:
        check_array(self, "center_xy", (2,))
        check_scalar(self, "z_min")
        check_scalar(self, "z_max")
        check_scalar(self, "radius", positive=True)
        if isinstance(self.z_min, float) and isinstance(self.z_max, float):
            if not self.z_max > self.z_min:
                raise ValueError(
                    f"VerticalCylinder.z_max = {self.z_max!r}: expected > z_min = {self.z_min!r}"
                )


@dataclass(frozen=True, eq=False)
class Box:
    """Solid axis-aligned box.

    Attributes:
        center: ``(3,)`` [m].
        half_extents: ``(3,)`` [m], all > 0 (half side lengths along x, y, z).

    """

    center: Any
    half_extents: Any

    def __post_init__(self) -> None:
        check_array(self, "center", (3,))
        check_array(self, "half_extents", (3,), positive=True)


_KINDS = (Sphere, VerticalCylinder, Box)


_SPHERE_GROUPS = ((1.0, 1.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
_CYLINDER_GROUPS = ((1.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, 0.0))
_BOX_GROUPS = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _grouped_boxes(obstacles: tuple) -> dict[str, np.ndarray]:
    """Per-obstacle grouped-box parameters (``_sdf.grouped_box_sdf``), in the given order."""
    centers, half, groups, fallback = [], [], [], []
    for o in obstacles:
        if isinstance(o, Sphere):
            centers.append(np.asarray(o.center, dtype=float))
            half.append((float(o.radius), math.inf, math.inf))
            groups.append(_SPHERE_GROUPS)
            fallback.append(((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
        elif isinstance(o, VerticalCylinder):
            z_min, z_max = float(o.z_min), float(o.z_max)
            centers.append(np.array([*np.asarray(o.center_xy, dtype=float), 0.5 * (z_min + z_max)]))
            half.append((float(o.radius), 0.5 * (z_max - z_min), math.inf))
            groups.append(_CYLINDER_GROUPS)
            fallback.append(((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, 0.0)))
        else:
            centers.append(np.asarray(o.center, dtype=float))
            half.append(np.asarray(o.half_extents, dtype=float))
            groups.append(_BOX_GROUPS)
            fallback.append(_BOX_GROUPS)
    return {
        "sdf_centers": np.asarray(centers, dtype=float).reshape(-1, 3),
        "sdf_half_extents": np.asarray(half, dtype=float).reshape(-1, 3),
        "sdf_groups": np.asarray(groups, dtype=float).reshape(-1, 3, 3),
        "sdf_fallback": np.asarray(fallback, dtype=float).reshape(-1, 3, 3),
    }


def _stack(rows: list, width: int | None) -> np.ndarray:
    shape = (0,) if width is None else (0, width)
    return np.asarray(rows, dtype=float).reshape(-1, *shape[1:]) if rows else np.zeros(shape)


@dataclass(frozen=True, eq=False)
class ObstacleField:
    """A tuple of obstacles with batched, exact distance queries.

    Attributes:
        obstacles: The primitives, in output-column order (a list is converted to a tuple).
        sphere_centers, sphere_radii: ``(Ks, 3)``, ``(Ks,)`` stacked sphere parameters.
        cylinder_centers_xy, cylinder_z_min, cylinder_z_max, cylinder_radii: ``(Kc, 2)``,
            ``(Kc,)`` ×3 stacked cylinder parameters.
        box_centers, box_half_extents: ``(Kb, 3)`` ×2 stacked box parameters.
        column_order: ``(K,)`` int, column of obstacle i in the kind-grouped concatenation
            [spheres, cylinders, boxes].
        sdf_centers, sdf_half_extents, sdf_groups, sdf_fallback: ``(K, 3)``, ``(K, 3)``,
            ``(K, 3, 3)``, ``(K, 3, 3)``: every obstacle, in the given order, as the grouped
            box of ``_sdf.grouped_box_sdf`` (what the distance queries evaluate).

    """

    obstacles: tuple = ()
    sphere_centers: np.ndarray = field(init=False, repr=False)
    sphere_radii: np.ndarray = field(init=False, repr=False)
    cylinder_centers_xy: np.ndarray = field(init=False, repr=False)
    cylinder_z_min: np.ndarray = field(init=False, repr=False)
    cylinder_z_max: np.ndarray = field(init=False, repr=False)
    cylinder_radii: np.ndarray = field(init=False, repr=False)
    box_centers: np.ndarray = field(init=False, repr=False)
    box_half_extents: np.ndarray = field(init=False, repr=False)
    column_order: np.ndarray = field(init=False, repr=False)
    sdf_centers: np.ndarray = field(init=False, repr=False)
    sdf_half_extents: np.ndarray = field(init=False, repr=False)
    sdf_groups: np.ndarray = field(init=False, repr=False)
    sdf_fallback: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        obstacles = tuple(self.obstacles)
        groups: dict[type, list[int]] = {kind: [] for kind in _KINDS}
        for i, obstacle in enumerate(obstacles):
            if type(obstacle) not in groups:
                raise ValueError(
                    f"ObstacleField.obstacles[{i}] = {obstacle!r}: expected a Sphere, "
                    "VerticalCylinder or Box"
                )
            groups[type(obstacle)].append(i)
        spheres = [obstacles[i] for i in groups[Sphere]]
        cylinders = [obstacles[i] for i in groups[VerticalCylinder]]
        boxes = [obstacles[i] for i in groups[Box]]
        grouped = groups[Sphere] + groups[VerticalCylinder] + groups[Box]
        order = np.empty(len(obstacles), dtype=int)
        order[np.asarray(grouped, dtype=int)] = np.arange(len(obstacles))
        values = {
            "obstacles": obstacles,
            "sphere_centers": _stack([o.center for o in spheres], 3),
            "sphere_radii": _stack([o.radius for o in spheres], None),
            "cylinder_centers_xy": _stack([o.center_xy for o in cylinders], 2),
            "cylinder_z_min": _stack([o.z_min for o in cylinders], None),
            "cylinder_z_max": _stack([o.z_max for o in cylinders], None),
            "cylinder_radii": _stack([o.radius for o in cylinders], None),
            "box_centers": _stack([o.center for o in boxes], 3),
            "box_half_extents": _stack([o.half_extents for o in boxes], 3),
            "column_order": order,
            **_grouped_boxes(obstacles),
        }
        for name, value in values.items():
            if isinstance(value, np.ndarray):
                value.flags.writeable = False
            object.__setattr__(self, name, value)

    @property
    def n_obstacles(self) -> int:
        """Number of obstacles K."""
        return len(self.obstacles)

    def signed_distance_and_gradient(self, points: Any, xp: Any = np) -> tuple[Any, Any]:
        """Exact signed distances and unit outward normals.

        Args:
            points: ``(..., 3)`` [m] query points (typically ``(m, 3)``).
            xp: Array namespace.

        Returns:
            ``sd``: ``(..., K)`` [m], negative inside; ``grad``: ``(..., K, 3)``, unit norm, the
            gradient of ``sd`` wherever it is differentiable (see ``_sdf.py`` for the choice on
            the medial axis).  The closest surface point is ``p − sd · grad``.

        """
        points = xp.asarray(points) + 0.0
        return grouped_box_sdf(
            points,
            xp.asarray(self.sdf_centers),
            xp.asarray(self.sdf_half_extents),
            xp.asarray(self.sdf_groups),
            xp.asarray(self.sdf_fallback),
            xp,
        )

    def signed_distance(self, points: Any, xp: Any = np) -> Any:
        """Exact signed distances ``(..., K)`` [m] from ``points`` ``(..., 3)``; negative inside."""
        return self.signed_distance_and_gradient(points, xp)[0]

    def closest_points(self, points: Any, xp: Any = np) -> Any:
        """Closest surface point of every obstacle, ``(..., K, 3)`` [m]."""
        sd, grad = self.signed_distance_and_gradient(points, xp)
        return xp.asarray(points)[..., None, :] - sd[..., None] * grad

    def clearance(self, points: Any, xp: Any = np) -> Any:
        """Smallest signed distance over all obstacles, ``(...,)`` [m]; +inf if K = 0."""
        sd = self.signed_distance(points, xp)
        padded = xp.concatenate([sd, 0.0 * xp.asarray(points)[..., :1] + math.inf], axis=-1)
        return xp.min(padded, axis=-1)

    def nearest(
        self, points: Any, k: int, sensing_range: float = math.inf, xp: Any = np
    ) -> tuple[Any, Any, Any]:
        """Return the ``k`` nearest obstacles within ``sensing_range`` of each point ([EMPC], 7).

        Obstacles are ranked by signed distance (ascending; ties by obstacle index, stable
        sort); those with ``sd > sensing_range`` are dropped.  Unused slots (fewer than k in
        range, or k > K, or K = 0) are zero with ``mask = False``.

        Args:
            points: ``(..., 3)`` [m] query points (typically ``(m, 3)``).
            k: Number of slots, a Python int ≥ 0.
            sensing_range: [m] h; ``math.inf`` (or ``None``) keeps all obstacles.
            xp: Array namespace.

        Returns:
            ``rel_vectors``: ``(..., k, 3)`` [m], from the point to the closest surface point
            (``−sd · grad``; inside an obstacle it points to the nearest exit);
            ``distances``: ``(..., k)`` [m], signed distances (negative = penetration);
            ``mask``: ``(..., k)`` bool, True for real entries.

        """
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise ValueError(f"ObstacleField.nearest: k = {k!r}: expected an int >= 0")
        sd, grad = self.signed_distance_and_gradient(points, xp)
        return select_nearest(sd, grad, k, sensing_range, xp)


def select_nearest(
    sd: Any, grad: Any, k: int, sensing_range: float = math.inf, xp: Any = np
) -> tuple[Any, Any, Any]:
    """:meth:`ObstacleField.nearest` from precomputed ``signed_distance_and_gradient``.

    Args:
        sd: ``(..., K)`` [m] signed distances of the query points to every obstacle.
        grad: ``(..., K, 3)`` the matching unit outward normals.
        k: Number of slots, a Python int ≥ 0.
        sensing_range: [m] h; ``math.inf`` (or ``None``) keeps all obstacles.
        xp: Array namespace.

    Returns:
        ``(rel_vectors (..., k, 3), distances (..., k), mask (..., k))`` as
        :meth:`ObstacleField.nearest`.

    """
    if isinstance(k, bool) or not isinstance(k, int) or k < 0:
        raise ValueError(f"ObstacleField.nearest: k = {k!r}: expected an int >= 0")
    if sensing_range is None:
        sensing_range = math.inf
    key = xp.where(sd <= sensing_range, sd, math.inf)
    # Per obstacle [ranking key, vector to the closest point], gathered in one call.
    ranked = xp.concatenate([key[..., None], -sd[..., None] * grad], axis=-1)  # (..., K, 4)
    missing = k - sd.shape[-1]
    if missing > 0:
        batch = tuple(sd.shape[:-1])
        pad = xp.concatenate(
            [xp.full(batch + (missing, 1), math.inf), xp.zeros(batch + (missing, 3))], axis=-1
        )
        ranked = xp.concatenate([ranked, xp.asarray(pad, dtype=ranked.dtype)], axis=-2)
    if xp is np and ranked.ndim == 3:  # (m, K, 4): the same gather by integer indexing
        index = ranked[..., 0].argsort(axis=-1, kind="stable")[:, :k]
        ranked = ranked[_row_index(ranked.shape[0]), index]  # (m, k, 4)
    else:
        index = xp.argsort(ranked[..., 0], axis=-1, stable=True)[..., :k]
        ranked = xp.take_along_axis(ranked, index[..., None], axis=-2)  # (..., k, 4)
    mask = ranked[..., 0] < math.inf
    distances = xp.where(mask, ranked[..., 0], 0.0)
    rel_vectors = xp.where(mask[..., None], ranked[..., 1:], 0.0)
    return rel_vectors, distances, mask


@functools.lru_cache(maxsize=64)
def _row_index(m: int) -> np.ndarray:
    """(m, 1) row numbers 0..m−1 (read-only), pairing each row with its own sorted columns."""
    rows = np.arange(m)[:, None]
    rows.flags.writeable = False
    return rows


# ------------------------------------------------------------------------------ config


def empc_obstacles() -> ObstacleField:
    """Return the five obstacles of EMPC scenario B ([EMPC]; Wang et al., Table 2).

    Printed rows: spheres (10, 10, 19) D 6 and (20, 23, 25) D 5; cylinders (40, 46, −85)
    D 3 h 85 and (40, 60, −40) D 6 h 85; box (37, 22, −40) L = W = 12.5, h = 45.
    Reconstruction: sphere positions are centres and D a diameter; for the cylinders and the
    box the position is the centre of the *bottom face* (MATLAB's ``cylinder`` convention),
    so cylinder 1 spans z ∈ [−85, 0], cylinder 2 z ∈ [−40, 45] and the box
    x ∈ [30.75, 43.25], y ∈ [15.75, 28.25], z ∈ [−40, 5].  This single rule keeps all five
    obstacles in the depth band the formation actually travels through (start heights 5, −7,
    −2 m), as the paper's "five obstacles ... successfully avoided" requires; reading the box
    position as its centre would sink it to z ∈ [−62.5, −17.5], out of the way.
    """
    return make_obstacles([
        {"type": "sphere", "center": (10.0, 10.0, 19.0), "diameter": 6.0},
        {"type": "sphere", "center": (20.0, 23.0, 25.0), "diameter": 5.0},
        {"type": "cylinder", "base": (40.0, 46.0, -85.0), "diameter": 3.0, "height": 85.0},
        {"type": "cylinder", "base": (40.0, 60.0, -40.0), "diameter": 6.0, "height": 85.0},
        {"type": "box", "base": (37.0, 22.0, -40.0), "size": (12.5, 12.5, 45.0)},
    ])


def _obstacle(spec: Any, where: str) -> Any:
    if isinstance(spec, _KINDS):
        return spec
    kind = spec_type(spec, where, ("sphere", "cylinder", "box"))
    where = f"{where} (type {kind!r})"
    spec = {k: v for k, v in spec.items() if k != "type"}
    if kind == "sphere":
        check_keys(spec, where, ("center", "radius", "diameter"), ("center",))
        return Sphere(spec["center"], pop_radius(spec, where))
    if kind == "cylinder":
        check_keys(spec, where, ("center_xy", "z_min", "z_max", "base", "height", "radius",
                                 "diameter"))
        radius = pop_radius(spec, where)
        if "base" in spec or "height" in spec:
            _exclusive(spec, where, ("base", "height"), ("center_xy", "z_min", "z_max"))
            base = np.asarray(spec["base"], dtype=float)
            if base.shape != (3,):
                raise ValueError(f"{where}: base = {spec['base']!r}: expected (x, y, z_bottom)")
            height = float(spec["height"])
            if not height > 0:
                raise ValueError(f"{where}: height = {spec['height']!r}: expected > 0")
            return VerticalCylinder(base[:2], base[2], base[2] + height, radius)
        check_keys(spec, where, ("center_xy", "z_min", "z_max"), ("center_xy", "z_min", "z_max"))
        return VerticalCylinder(spec["center_xy"], spec["z_min"], spec["z_max"], radius)
    check_keys(spec, where, ("center", "base", "half_extents", "size"))
    if ("half_extents" in spec) == ("size" in spec):
        raise ValueError(f"{where}: give exactly one of 'half_extents' or 'size'")
    half = (np.asarray(spec["size"], dtype=float) / 2.0 if "size" in spec
            else spec["half_extents"])
    if ("center" in spec) == ("base" in spec):
        raise ValueError(f"{where}: give exactly one of 'center' or 'base'")
    if "base" in spec:
        base = np.asarray(spec["base"], dtype=float)
        half = np.asarray(half, dtype=float)
        if base.shape != (3,) or half.shape != (3,):
            raise ValueError(f"{where}: base and size must each have 3 entries")
        return Box(base + np.array([0.0, 0.0, half[2]]), half)
    return Box(spec["center"], half)


def _exclusive(spec: dict, where: str, these: tuple, those: tuple) -> None:
    for key in these:
        if key not in spec:
            raise ValueError(f"{where}: missing required key {key!r}")
    for key in those:
        if key in spec:
            raise ValueError(f"{where}: key {key!r} cannot be combined with {these}")


def make_obstacles(specs: Any) -> ObstacleField:
    """Build an :class:`ObstacleField` from a list of config mappings (or primitives).

    Entry types and keys (metres, z up):
        ``sphere``: ``center`` (3,), ``radius`` or ``diameter``.
        ``cylinder``: ``radius`` or ``diameter``, and either ``center_xy`` (2,) + ``z_min`` +
        ``z_max``, or ``base`` (3,) = centre of the bottom cap + ``height`` (EMPC Table 2:
        "(40, 46, −85) D 3 h 85" is ``base=(40, 46, -85), diameter=3, height=85``).
        ``box``: ``half_extents`` (3,) or ``size`` (3,) (full side lengths L, W, h), and
        either ``center`` (3,) or ``base`` (3,) = centre of the bottom face.
        A single ``{"type": "empc_table2"}`` entry expands to :func:`empc_obstacles`.

    Raises:
        ValueError: Naming the entry index and the unknown/missing key or bad value.

    """
    if isinstance(specs, ObstacleField):
        return specs
    if isinstance(specs, dict) or not isinstance(specs, (list, tuple)):
        raise ValueError(f"obstacles: expected a list of mappings, got {specs!r}")
    obstacles: list = []
    for i, spec in enumerate(specs):
        if isinstance(spec, dict) and spec.get("type") == "empc_table2":
            check_keys(spec, f"obstacles[{i}] (type 'empc_table2')", ())
            obstacles.extend(empc_obstacles().obstacles)
        else:
            obstacles.append(_obstacle(spec, f"obstacles[{i}]"))
    return ObstacleField(tuple(obstacles))
