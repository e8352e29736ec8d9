import math

import numpy as np
import pytest

from auv_marl.world.obstacles import (
    Box,
    ObstacleField,
    Sphere,
    VerticalCylinder,
    empc_obstacles,
    make_obstacles,
)

SPHERE = Sphere((1.0, -2.0, 0.5), 2.0)
CYLINDER = VerticalCylinder((0.5, 1.0), -3.0, 1.0, 1.5)
BOX = Box((0.0, 1.0, -1.0), (1.0, 2.0, 0.5))
LO_HI = {"sphere": (-3.0, 3.0), "cylinder": (-4.5, 3.5), "box": (-4.0, 4.0)}


# ----------------------------------------------------------------- independent references


def sphere_surface(s, n=120):
    theta, phi = np.meshgrid(np.linspace(0, np.pi, n), np.linspace(0, 2 * np.pi, 2 * n))
    pts = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], -1)
    resolution = 0.5 * s.radius * math.hypot(np.pi / (n - 1), 2 * np.pi / (2 * n - 1))
    return s.center + s.radius * pts.reshape(-1, 3), resolution


def box_surface(b, step=0.05):
    lo, hi = b.center - b.half_extents, b.center + b.half_extents
    faces = []
    for axis in range(3):
        others = [a for a in range(3) if a != axis]
        u = np.linspace(lo[others[0]], hi[others[0]],
                        int(np.ceil((hi - lo)[others[0]] / step)) + 1)
        v = np.linspace(lo[others[1]], hi[others[1]],
                        int(np.ceil((hi - lo)[others[1]] / step)) + 1)
        uu, vv = np.meshgrid(u, v)
        for value in (lo[axis], hi[axis]):
            pts = np.zeros(uu.shape + (3,))
            pts[..., axis] = value
            pts[..., others[0]] = uu
            pts[..., others[1]] = vv
            faces.append(pts.reshape(-1, 3))
    return np.concatenate(faces), step / math.sqrt(2)


def cylinder_surface(c, n_angle=240, n_z=100, n_r=30):
    angles = np.linspace(0, 2 * np.pi, n_angle, endpoint=False)
    z = np.linspace(c.z_min, c.z_max, n_z)
    aa, zz = np.meshgrid(angles, z)
    side = np.stack([c.center_xy[0] + c.radius * np.cos(aa),
                     c.center_xy[1] + c.radius * np.sin(aa), zz], -1).reshape(-1, 3)
    rr, aa = np.meshgrid(np.linspace(0, c.radius, n_r), angles)
    caps = [np.stack([c.center_xy[0] + rr * np.cos(aa), c.center_xy[1] + rr * np.sin(aa),
                      np.full(rr.shape, zc)], -1).reshape(-1, 3) for zc in (c.z_min, c.z_max)]
    arc = c.radius * 2 * np.pi / n_angle
    resolution = 0.5 * max(math.hypot(arc, (c.z_max - c.z_min) / (n_z - 1)),
                           math.hypot(arc, c.radius / (n_r - 1)))
    return np.concatenate([side, *caps]), resolution


def exact_reference(obstacle, p):
    """Independent closed forms: clamp-based outside distance, face distance inside."""
    if isinstance(obstacle, Sphere):
        return np.linalg.norm(p - obstacle.center, axis=-1) - obstacle.radius
    if isinstance(obstacle, Box):
        lo, hi = obstacle.center - obstacle.half_extents, obstacle.center + obstacle.half_extents
        outside = np.linalg.norm(p - np.clip(p, lo, hi), axis=-1)
        inside = np.min(np.minimum(p - lo, hi - p), axis=-1)
        return np.where(outside > 0, outside, -inside)
    d = p[:, :2] - obstacle.center_xy
    rho = np.linalg.norm(d, axis=-1)
    radial = np.maximum(rho - obstacle.radius, 0.0)
    vertical = np.maximum(np.maximum(obstacle.z_min - p[:, 2], p[:, 2] - obstacle.z_max), 0.0)
    outside = np.hypot(radial, vertical)
    inside = np.minimum(obstacle.radius - rho,
                        np.minimum(p[:, 2] - obstacle.z_min, obstacle.z_max - p[:, 2]))
    return np.where(outside > 0, outside, -inside)


def is_inside(obstacle, p):
    return exact_reference(obstacle, p) < 0


def query_points(obstacle, rng, m=300):
    lo, hi = LO_HI[type(obstacle).__name__.lower().replace("vertical", "")]
    return rng.uniform(lo, hi, size=(m, 3)) + (
        obstacle.center if hasattr(obstacle, "center") else
        np.array([*obstacle.center_xy, 0.5 * (obstacle.z_min + obstacle.z_max)]))


SURFACES = {"sphere": (SPHERE, sphere_surface), "cylinder": (CYLINDER, cylinder_surface),
            "box": (BOX, box_surface)}


# ---------------------------------------------------------------------------------- SDF


@pytest.mark.parametrize("kind", sorted(SURFACES))
def test_sdf_matches_dense_surface_sampling(kind, rng):
    obstacle, sampler = SURFACES[kind]
    field = ObstacleField((obstacle,))
    p = query_points(obstacle, rng)
    sd = field.signed_distance(p)[:, 0]
    surface, resolution = sampler(obstacle)
    brute = np.concatenate([np.sqrt(np.min(((chunk[:, None, :] - surface) ** 2).sum(-1), axis=1))
                            for chunk in np.array_split(p, 20)])
    assert np.all(brute >= np.abs(sd) - 1e-9)
    assert np.all(brute - np.abs(sd) <= resolution + 1e-9)
    np.testing.assert_array_equal(sd < 0, is_inside(obstacle, p))
    assert np.any(sd < 0) and np.any(sd > 0)
    np.testing.assert_allclose(sd, exact_reference(obstacle, p), atol=1e-12)


def medial_margin(obstacle, p):
    """Distance-gap to the nearest non-differentiable set (inside only; outside is C¹)."""
    if isinstance(obstacle, Sphere):
        return np.linalg.norm(p - obstacle.center, axis=-1)
    if isinstance(obstacle, Box):
        gaps = np.sort(obstacle.half_extents - np.abs(p - obstacle.center), axis=-1)
        return gaps[:, 1] - gaps[:, 0]
    rho = np.linalg.norm(p[:, :2] - obstacle.center_xy, axis=-1)
    zc, h = 0.5 * (obstacle.z_min + obstacle.z_max), 0.5 * (obstacle.z_max - obstacle.z_min)
    a, b = rho - obstacle.radius, np.abs(p[:, 2] - zc) - h
    return np.minimum(np.abs(a - b), np.minimum(rho, np.abs(p[:, 2] - zc)))


@pytest.mark.parametrize("kind", sorted(SURFACES))
def test_gradient_is_unit_and_matches_finite_differences(kind, rng):
    obstacle = SURFACES[kind][0]
    field = ObstacleField((obstacle,))
    p = query_points(obstacle, rng, m=500)
    sd, grad = field.signed_distance_and_gradient(p)
    sd, grad = sd[:, 0], grad[:, 0]
    np.testing.assert_allclose(np.linalg.norm(grad, axis=-1), 1.0, atol=1e-12)
    smooth = np.where(sd > 0, np.abs(sd) > 1e-3, medial_margin(obstacle, p) > 1e-3)
    assert smooth.sum() > 400
    h = 1e-6
    fd = np.stack([(field.signed_distance(p + h * e) - field.signed_distance(p - h * e))[:, 0]
                   / (2 * h) for e in np.eye(3)], axis=-1)
    np.testing.assert_allclose(grad[smooth], fd[smooth], atol=1e-6)


@pytest.mark.parametrize("kind", sorted(SURFACES))
def test_closest_points_lie_on_the_surface(kind, rng):
    obstacle = SURFACES[kind][0]
    field = ObstacleField((obstacle,))
    p = query_points(obstacle, rng)
    closest = field.closest_points(p)[:, 0]
    np.testing.assert_allclose(field.signed_distance(closest)[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(p - closest, axis=-1),
                               np.abs(field.signed_distance(p)[:, 0]), atol=1e-12)


def test_analytic_cases_axes_edges_corners_inside():
    field = ObstacleField((Box((0.0, 0.0, 0.0), (1.0, 2.0, 3.0)),
                           VerticalCylinder((0.0, 0.0), -2.0, 2.0, 1.0),
                           Sphere((0.0, 0.0, 0.0), 2.0)))
    p = np.array([
        [2.0, 4.0, 5.0],  # box corner region: q = (1, 2, 2) -> 3
        [2.0, 4.0, 0.0],  # box edge region: q = (1, 2, -3) -> sqrt(5)
        [0.0, 0.0, 0.0],  # centre of all three
        [4.0, 0.0, 6.0],  # cylinder rim region: (3, 4) -> 5
        [0.0, 0.0, -5.0],  # on the cylinder axis, below the cap -> 3
        [0.0, 0.0, 1.5],  # inside, near the cylinder's top cap -> -0.5
    ])
    sd, grad = field.signed_distance_and_gradient(p)
    np.testing.assert_allclose(sd[:, 0], [3.0, math.sqrt(5), -1.0, math.sqrt(18), 2.0, -1.0])
    np.testing.assert_allclose(sd[:, 1], [math.hypot(math.hypot(2, 4) - 1, 3), math.hypot(2, 4)
                                          - 1, -1.0, 5.0, 3.0, -0.5])
    np.testing.assert_allclose(sd[:, 2], [math.sqrt(45) - 2, math.sqrt(20) - 2, -2.0,
                                          math.sqrt(52) - 2, 3.0, -0.5])
    np.testing.assert_allclose(grad[0, 0], np.array([1.0, 2.0, 2.0]) / 3)
    np.testing.assert_allclose(grad[3, 1], [0.6, 0.0, 0.8])
    np.testing.assert_allclose(grad[4, 1], [0.0, 0.0, -1.0])
    np.testing.assert_allclose(grad[5, 1], [0.0, 0.0, 1.0])
    # Deterministic choices on the medial axis: box → +x (first axis), cylinder → e_ρ = +x on
    # the axis, sphere centre → +z.
    np.testing.assert_allclose(grad[2], [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def test_column_order_is_the_given_order(rng):
    mixed = (BOX, SPHERE, CYLINDER, Sphere((5.0, 5.0, 5.0), 1.0), Box((-3.0, 0, 0), (1, 1, 1)))
    field = ObstacleField(mixed)
    p = rng.uniform(-6, 6, size=(50, 3))
    sd, grad = field.signed_distance_and_gradient(p)
    assert sd.shape == (50, 5) and grad.shape == (50, 5, 3)
    for j, obstacle in enumerate(mixed):
        single_sd, single_grad = ObstacleField((obstacle,)).signed_distance_and_gradient(p)
        np.testing.assert_array_equal(sd[:, j], single_sd[:, 0])
        np.testing.assert_array_equal(grad[:, j], single_grad[:, 0])
    np.testing.assert_allclose(field.clearance(p), sd.min(axis=1))


# ------------------------------------------------------------------------------ nearest


def test_nearest_orders_filters_and_pads():
    field = ObstacleField((Sphere((10.0, 0, 0), 1.0),     # sd 9
                           Sphere((0, 3.0, 0), 1.0),      # sd 2
                           Box((0, 0, -6.0), (1, 1, 1)),  # sd 5
                           Sphere((0, -3.0, 0), 1.0)))    # sd 2 (tie with index 1)
    rel, dist, mask = field.nearest(np.zeros((1, 3)), k=6, sensing_range=6.0)
    assert rel.shape == (1, 6, 3) and dist.shape == (1, 6) and mask.dtype == bool
    np.testing.assert_allclose(dist[0], [2.0, 2.0, 5.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(mask[0], [True, True, True, False, False, False])
    np.testing.assert_allclose(rel[0, :3], [[0, 2.0, 0], [0, -2.0, 0], [0, 0, -5.0]])
    np.testing.assert_array_equal(rel[0, 3:], 0.0)
    rel2, dist2, mask2 = field.nearest(np.zeros((1, 3)), k=2)
    np.testing.assert_allclose(dist2, [[2.0, 2.0]])
    np.testing.assert_allclose(rel2[0, 0], [0, 2.0, 0])  # tie broken by index
    assert mask2.all()
    _, dist_all, mask_all = field.nearest(np.zeros((1, 3)), k=4)
    np.testing.assert_allclose(dist_all, [[2.0, 2.0, 5.0, 9.0]])
    assert mask_all.all()


def test_nearest_inside_points_have_negative_distance_and_exit_vector():
    field = ObstacleField((Box((0.0, 0.0, 0.0), (2.0, 2.0, 2.0)),))
    rel, dist, mask = field.nearest(np.array([[1.5, 0.0, 0.0]]), k=1, sensing_range=1.0)
    np.testing.assert_allclose(dist, [[-0.5]])
    np.testing.assert_allclose(rel, [[[0.5, 0.0, 0.0]]])
    assert mask.all()


def test_nearest_empty_field_and_k_zero(rng):
    p = rng.normal(size=(7, 3))
    empty = ObstacleField(())
    assert empty.signed_distance(p).shape == (7, 0)
    assert empty.signed_distance_and_gradient(p)[1].shape == (7, 0, 3)
    rel, dist, mask = empty.nearest(p, k=3, sensing_range=10.0)
    assert rel.shape == (7, 3, 3) and not mask.any()
    np.testing.assert_array_equal(rel, 0.0)
    np.testing.assert_array_equal(dist, 0.0)
    assert np.all(np.isinf(empty.clearance(p)))
    rel0, dist0, mask0 = ObstacleField((SPHERE,)).nearest(p, k=0)
    assert rel0.shape == (7, 0, 3) and dist0.shape == (7, 0) and mask0.shape == (7, 0)
    with pytest.raises(ValueError, match="k"):
        empty.nearest(p, k=-1)


def test_numpy_jax_parity_and_jit(jnp64, rng):
    import jax

    field = ObstacleField((BOX, SPHERE, CYLINDER, *empc_obstacles().obstacles))
    p = rng.uniform(-5, 5, size=(64, 3))

    def evaluate(q, xp):
        return (*field.signed_distance_and_gradient(q, xp), *field.nearest(q, 4, 3.0, xp),
                *ObstacleField(()).nearest(q, 2, 1.0, xp), field.clearance(q, xp))

    expected = evaluate(p, np)
    jitted = jax.jit(lambda q: evaluate(q, jnp64))(jnp64.asarray(p))
    for a, b in zip(expected, jitted, strict=True):
        np.testing.assert_allclose(np.asarray(b), a, rtol=1e-12, atol=1e-12)
    assert not np.asarray(jitted[7]).any()


# ------------------------------------------------------------------------------- config


def test_empc_obstacles_reconstruction():
    field = empc_obstacles()
    assert field.n_obstacles == 5
    s1, s2, c1, c2, box = field.obstacles
    assert s1.radius == 3.0 and s2.radius == 2.5
    assert (c1.z_min, c1.z_max, c1.radius) == (-85.0, 0.0, 1.5)
    assert (c2.z_min, c2.z_max, c2.radius) == (-40.0, 45.0, 3.0)
    np.testing.assert_allclose(box.center, (37.0, 22.0, -17.5))
    np.testing.assert_allclose(box.half_extents, (6.25, 6.25, 22.5))
    assert len(make_obstacles([{"type": "empc_table2"}]).obstacles) == 5


def test_make_obstacles_variants():
    field = make_obstacles([
        {"type": "sphere", "center": [0, 0, 0], "radius": 1},
        {"type": "cylinder", "center_xy": [1, 2], "z_min": -1, "z_max": 3, "diameter": 2},
        {"type": "box", "center": [0, 0, 0], "size": [2, 4, 6]},
        {"type": "box", "base": [0, 0, 0], "half_extents": [1, 1, 1]},
        Sphere((3.0, 3.0, 3.0), 0.5),
    ])
    assert field.obstacles[1].radius == 1.0
    np.testing.assert_allclose(field.obstacles[2].half_extents, (1, 2, 3))
    np.testing.assert_allclose(field.obstacles[3].center, (0, 0, 1))
    assert isinstance(field.obstacles[4], Sphere)


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ([{"type": "sphere", "center": [0, 0, 0], "radius": 1, "colour": "red"}],
         r"obstacles\[0\].*colour"),
        ([{"type": "sphere", "center": [0, 0, 0]}], "radius"),
        ([{"type": "sphere", "center": [0, 0, 0], "radius": 1, "diameter": 2}], "diameter"),
        ([{"type": "cylinder", "base": [0, 0, 0], "height": 3, "z_min": 0, "radius": 1}],
         "z_min"),
        ([{"type": "cylinder", "center_xy": [0, 0], "z_min": 0, "radius": 1}], "z_max"),
        ([{"type": "cylinder", "center_xy": [0, 0], "z_min": 2, "z_max": 1, "radius": 1}],
         "z_max"),
        ([{"type": "box", "center": [0, 0, 0]}], "half_extents"),
        ([{"type": "box", "center": [0, 0, 0], "base": [0, 0, 0], "size": [1, 1, 1]}], "base"),
        ([{"type": "box", "center": [0, 0, 0], "half_extents": [1, -1, 1]}], "half_extents"),
        ([{"type": "torus"}], "torus"),
        ({"type": "sphere"}, "list"),
        ([{"type": "sphere", "center": [0, 0], "radius": 1}], "center"),
    ],
)
def test_make_obstacles_errors(spec, match):
    with pytest.raises(ValueError, match=match):
        make_obstacles(spec)


def test_field_rejects_non_primitives():
    with pytest.raises(ValueError, match=r"obstacles\[1\]"):
        ObstacleField((SPHERE, "rock"))


def test_autodiff_gradient_is_finite_and_matches_analytic(jnp64, rng):
    import jax

    for obstacle, _ in SURFACES.values():
        field = ObstacleField((obstacle,))
        p = query_points(obstacle, rng, m=200)
        centre = getattr(obstacle, "center", None)
        special = p[:3] * 0 + (centre if centre is not None else
                               [*obstacle.center_xy, obstacle.z_min - 1.0])  # centre / axis
        p = np.concatenate([p, special])
        jac = jax.jit(jax.vmap(jax.jacfwd(lambda q, f=field: f.signed_distance(q, jnp64)[0])))
        auto = np.asarray(jac(jnp64.asarray(p)))
        assert np.all(np.isfinite(auto))
        sd, grad = field.signed_distance_and_gradient(p)
        smooth = np.where(sd[:, 0] > 0, sd[:, 0] > 1e-6, medial_margin(obstacle, p) > 1e-6)
        np.testing.assert_allclose(auto[smooth], grad[smooth, 0], atol=1e-9)


# ------------------------------------------------------- one kernel for every primitive kind


def per_kind_closed_form(obstacle, p):
    """Each kind's own SDF formula and normal (the per-kind kernels the grouped one replaces)."""
    if isinstance(obstacle, Sphere):
        d = p - obstacle.center
        r = np.sqrt(np.sum(d * d, axis=-1))
        grad = np.where((r > 0)[:, None], d / np.where(r > 0, r, 1.0)[:, None], [0.0, 0.0, 1.0])
        return r - obstacle.radius, grad
    if isinstance(obstacle, Box):
        d = p - obstacle.center
        s = np.where(d >= 0, 1.0, -1.0)
        q = np.abs(d) - obstacle.half_extents
        q_out = np.maximum(q, 0.0)
        outside = np.sqrt(np.sum(q_out * q_out, axis=-1))
        sd = outside + np.minimum(q.max(axis=-1), 0.0)
        grad_out = s * q_out / np.where(outside > 0, outside, 1.0)[:, None]
        grad_in = np.where(np.eye(3, dtype=bool)[np.argmax(q, axis=-1)], s, 0.0)
        return sd, np.where((outside > 0)[:, None], grad_out, grad_in)
    dxy = p[:, :2] - obstacle.center_xy
    rho = np.sqrt(np.sum(dxy * dxy, axis=-1))
    safe = np.where(rho > 0, rho, 1.0)
    ex, ey = np.where(rho > 0, dxy[:, 0] / safe, 1.0), np.where(rho > 0, dxy[:, 1] / safe, 0.0)
    dz = p[:, 2] - 0.5 * (obstacle.z_min + obstacle.z_max)
    sz = np.where(dz >= 0, 1.0, -1.0)
    a, b = rho - obstacle.radius, np.abs(dz) - 0.5 * (obstacle.z_max - obstacle.z_min)
    a_out, b_out = np.maximum(a, 0.0), np.maximum(b, 0.0)
    outside = np.sqrt(a_out * a_out + b_out * b_out)
    sd = outside + np.minimum(np.maximum(a, b), 0.0)
    inv = 1.0 / np.where(outside > 0, outside, 1.0)
    grad_out = np.stack([a_out * ex * inv, a_out * ey * inv, b_out * sz * inv], axis=-1)
    side = a >= b
    grad_in = np.stack([np.where(side, ex, 0.0), np.where(side, ey, 0.0),
                        np.where(side, 0.0, sz)], axis=-1)
    return sd, np.where((outside > 0)[:, None], grad_out, grad_in)


def special_points(obstacle):
    """Centres, axes, mid-planes, faces, edges and corners: the medial-axis choices."""
    if isinstance(obstacle, Sphere):
        c, r = np.asarray(obstacle.center), obstacle.radius
        return np.stack([c, c + [r, 0, 0], c - [0, 0, r], c + [0.5 * r, 0, 0]])
    if isinstance(obstacle, Box):
        c, h = np.asarray(obstacle.center), np.asarray(obstacle.half_extents)
        signs = np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1])).reshape(3, -1).T
        return np.concatenate([c + signs * h, c + 0.5 * signs * h, c + 2 * signs * h])
    cxy, r = np.asarray(obstacle.center_xy), obstacle.radius
    zc, h = 0.5 * (obstacle.z_min + obstacle.z_max), 0.5 * (obstacle.z_max - obstacle.z_min)
    rows = [[cxy[0] + u * r, cxy[1], zc + w * h] for u in (0, 0.5, 1, 2) for w in (-2, -1, 0, 1, 2)]
    return np.asarray(rows + [[cxy[0], cxy[1] - r, zc], [cxy[0], cxy[1], zc + 0.5 * h]])


@pytest.mark.parametrize("kind", sorted(SURFACES))
def test_grouped_kernel_matches_each_kinds_closed_form(kind, rng):
    obstacle = SURFACES[kind][0]
    p = np.concatenate([query_points(obstacle, rng, m=2000), special_points(obstacle)])
    sd, grad = ObstacleField((obstacle,)).signed_distance_and_gradient(p)
    sd_ref, grad_ref = per_kind_closed_form(obstacle, p)
    np.testing.assert_array_equal(sd[:, 0], sd_ref)
    np.testing.assert_allclose(grad[:, 0], grad_ref, rtol=0, atol=1e-15)


def test_nearest_matches_a_brute_force_ranking(rng):
    field = ObstacleField((BOX, SPHERE, CYLINDER, *empc_obstacles().obstacles))
    p = rng.uniform(-5, 50, size=(40, 3))
    sd, grad = field.signed_distance_and_gradient(p)
    for k, sensing_range in ((3, 15.0), (8, 30.0), (12, math.inf), (0, 1.0)):
        rel, dist, mask = field.nearest(p, k, sensing_range)
        for i in range(len(p)):
            order = sorted((sd[i, j], j) for j in range(field.n_obstacles)
                           if sd[i, j] <= sensing_range)[:k]
            n = len(order)
            np.testing.assert_array_equal(mask[i], np.arange(k) < n)
            np.testing.assert_array_equal(dist[i, :n], [sd[i, j] for _, j in order])
            expected = np.reshape([-sd[i, j] * grad[i, j] for _, j in order], (n, 3))
            np.testing.assert_array_equal(rel[i, :n], expected)
            np.testing.assert_array_equal(dist[i, n:], 0.0)
            np.testing.assert_array_equal(rel[i, n:], 0.0)
