"""Exact Euclidean signed distance functions with analytic gradients.

Each kernel takes query points ``(..., 3)`` [m] and the stacked parameters of K primitives of
one kind, and returns ``(sd, grad)`` with ``sd: (..., K)`` [m] (negative inside) and
``grad: (..., K, 3)`` the unit outward normal at the closest surface point, so that the
closest surface point is always ``p − sd · grad``.  The SDFs are exact (not bounds), edges
and corners included.  Outside a convex primitive the SDF is C¹ and ``grad`` is its true
gradient; inside, ``grad`` is the normal of the nearest face, with ties (the medial axis)
broken in a fixed order documented per kernel.

Array-API style only (``xp`` = numpy or jax.numpy): no in-place updates, no branching on
values; divisions and square roots are guarded with ``xp.where`` so that values and JAX
autodiff gradients stay finite everywhere (``jax.grad`` of ``sd`` equals ``grad`` where
``sd`` is differentiable).
"""

from __future__ import annotations

from typing import Any


def _norm(v: Any, xp: Any) -> Any:
    """Euclidean norm over the last axis, with a finite autodiff gradient at 0 (JAX)."""
    return _sqrt0(xp.sum(v * v, axis=-1), xp)


def _sqrt0(square: Any, xp: Any) -> Any:
    """sqrt(square) that is exactly 0 at 0 and never feeds 0 into sqrt (double-where)."""
    positive = square > 0
    return xp.where(positive, xp.sqrt(xp.where(positive, square, 1.0)), 0.0)


def _safe(x: Any, xp: Any) -> Any:
    """``x`` with zeros replaced by ones (denominator guard)."""
    return xp.where(x > 0, x, 1.0)


def _sign(x: Any, xp: Any) -> Any:
    """+1 for x ≥ 0, −1 otherwise (so that sign(0) picks the + side deterministically)."""
    return xp.where(x >= 0, 1.0, -1.0)


def sphere_sdf(points: Any, centers: Any, radii: Any, xp: Any) -> tuple[Any, Any]:
    """Spheres: sd = ‖p − c‖ − r; grad = (p − c)/‖p − c‖ (+z at the centre).

    Args:
        points: ``(..., 3)`` [m].
        centers: ``(K, 3)`` [m].
        radii: ``(K,)`` [m].
        xp: Array namespace.

    """
    d = points[..., None, :] - centers  # (..., K, 3)
    r = _norm(d, xp)
    grad_out = d / _safe(r, xp)[..., None]
    up = xp.asarray([0.0, 0.0, 1.0]) + 0.0 * d
    grad = xp.where((r > 0)[..., None], grad_out, up)
    return r - radii, grad


def box_sdf(points: Any, centers: Any, half_extents: Any, xp: Any) -> tuple[Any, Any]:
    """Axis-aligned boxes: with q = |p − c| − h, sd = ‖max(q, 0)‖ + min(max_k q_k, 0).

    Outside, grad = sign(p − c) ⊙ max(q, 0)/‖max(q, 0)‖ (faces, edges and corners).  Inside
    (and on the surface), grad = sign(p_k − c_k) e_k for the axis k of the largest q_k, i.e.
    the nearest face; ties go to the lowest axis (x, then y, then z), sign(0) = +1.

    Args:
        points: ``(..., 3)`` [m].
        centers: ``(K, 3)`` [m].
        half_extents: ``(K, 3)`` [m], all > 0.
        xp: Array namespace.

    """
    d = points[..., None, :] - centers  # (..., K, 3)
    s = _sign(d, xp)
    q = xp.abs(d) - half_extents
    q_out = xp.maximum(q, 0.0)
    outside = _norm(q_out, xp)
    q_max = xp.max(q, axis=-1)
    sd = outside + xp.minimum(q_max, 0.0)
    grad_out = s * q_out / _safe(outside, xp)[..., None]
    qx, qy, qz = q[..., 0], q[..., 1], q[..., 2]
    pick_x = (qx >= qy) & (qx >= qz)
    pick_y = ~pick_x & (qy >= qz)
    pick_z = ~pick_x & ~pick_y
    one_hot = xp.stack([pick_x, pick_y, pick_z], axis=-1)
    grad_in = xp.where(one_hot, s, 0.0)
    grad = xp.where((outside > 0)[..., None], grad_out, grad_in)
    return sd, grad


def vertical_cylinder_sdf(
    points: Any, centers_xy: Any, z_min: Any, z_max: Any, radii: Any, xp: Any
) -> tuple[Any, Any]:
    """Finite vertical cylinders with flat caps (axis ∥ z).

    In the (radial, axial) half-plane: a = ρ − r with ρ = ‖p_xy − c_xy‖, b = |z − z_c| − h
    with z_c = (z_min + z_max)/2 and h = (z_max − z_min)/2;
    sd = ‖(max(a, 0), max(b, 0))‖ + min(max(a, b), 0).
    Outside, grad = (max(a, 0) e_ρ + max(b, 0) sign(z − z_c) e_z)/‖·‖ (side, cap, or rim).
    Inside (and on the surface), grad = e_ρ if a ≥ b (the side is nearest, ties included)
    else sign(z − z_c) e_z.  On the axis (ρ = 0) e_ρ = +x.

    Args:
        points: ``(..., 3)`` [m].
        centers_xy: ``(K, 2)`` [m], axis position.
        z_min: ``(K,)`` [m], bottom cap height (z up).
        z_max: ``(K,)`` [m], top cap height, > z_min.
        radii: ``(K,)`` [m].
        xp: Array namespace.

    """
    dxy = points[..., None, :2] - centers_xy  # (..., K, 2)
    rho = _norm(dxy, xp)
    ex = xp.where(rho > 0, dxy[..., 0] / _safe(rho, xp), 1.0)
    ey = xp.where(rho > 0, dxy[..., 1] / _safe(rho, xp), 0.0)
    z_c = 0.5 * (z_min + z_max)
    half = 0.5 * (z_max - z_min)
    dz = points[..., None, 2] - z_c
    sz = _sign(dz, xp)
    a = rho - radii
    b = xp.abs(dz) - half
    a_out, b_out = xp.maximum(a, 0.0), xp.maximum(b, 0.0)
    outside = _sqrt0(a_out * a_out + b_out * b_out, xp)
    sd = outside + xp.minimum(xp.maximum(a, b), 0.0)
    inv = 1.0 / _safe(outside, xp)
    grad_out = xp.stack([a_out * ex * inv, a_out * ey * inv, b_out * sz * inv], axis=-1)
    side = a >= b
    zero = 0.0 * a
    grad_in = xp.stack(
        [xp.where(side, ex, zero), xp.where(side, ey, zero), xp.where(side, zero, sz)], axis=-1
    )
    grad = xp.where((outside > 0)[..., None], grad_out, grad_in)
    return sd, grad
