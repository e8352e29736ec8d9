"""Exact Euclidean signed distance of spheres, vertical cylinders and boxes, with gradients.

One kernel serves all three kinds.  Each primitive j is a box in a space whose axes are
*groups* of world axes: with d = p − c_j, component k of the "box coordinates" is the radial
distance ρ_k = ‖d restricted to group k‖, and

    q_k = ρ_k − h_jk,    sd = ‖max(q, 0)‖ + min(max_k q_k, 0).

===============  =======================  ======================================  ==========
kind             groups (k = 0, 1, 2)     h_j                                     centre c_j
===============  =======================  ======================================  ==========
sphere           {x, y, z}, –, –          (r, ∞, ∞)                               centre
vertical         {x, y}, {z}, –           (r, (z_max − z_min)/2, ∞)               (x, y,
cylinder                                                                          z_mid)
box              {x}, {y}, {z}            half extents                            centre
===============  =======================  ======================================  ==========

so sd is ‖p − c‖ − r for a sphere, ‖(max(a, 0), max(b, 0))‖ + min(max(a, b), 0) with
a = ρ_xy − r, b = |z − z_mid| − h for a cylinder, and ‖max(q, 0)‖ + min(max q, 0) with
q = |p − c| − h for a box.  An unused component has h = ∞ (q = −∞): it never counts.

``grad: (..., K, 3)`` is the unit outward normal at the closest surface point, so the closest
surface point is always ``p − sd · grad``.  With e_k the unit vector of d restricted to group
k (a singleton group gives sign(d_a) e_a):

* outside (‖max(q, 0)‖ > 0), grad = Σ_k max(q_k, 0) e_k / ‖max(q, 0)‖, the true gradient (the
  SDF of a convex primitive is C¹ outside);
* inside and on the surface, grad = e_k of the largest q_k, i.e. the nearest face; ties go to
  the lowest k (box: x, then y, then z; cylinder: the side before the caps).
* where ρ_k = 0 the direction e_k is a fixed choice: sphere centre +z, cylinder axis
  e_ρ = +x, box sign(0) = +1; there ρ_k is evaluated as e_k · d (= 0), so its autodiff
  derivative is that same e_k.

Array-API style only (``xp`` = numpy or jax.numpy): no in-place updates, no branching on
values; divisions and square roots are guarded with ``xp.where`` so that values and JAX
autodiff gradients stay finite everywhere (``jax.grad`` of ``sd`` equals ``grad`` where
``sd`` is differentiable).
"""

from __future__ import annotations

from typing import Any


def _sqrt_and_safe(square: Any, xp: Any) -> tuple[Any, Any]:
    """(sqrt(square), the same with 0 replaced by 1), never feeding 0 into sqrt (double-where).

    ``square`` is a sum of squares (≥ 0); the guard keeps JAX autodiff finite at 0.
    """
    positive = square > 0
    safe = xp.sqrt(xp.where(positive, square, 1.0))
    return xp.where(positive, safe, 0.0), safe


def grouped_box_sdf(
    points: Any, centers: Any, half_extents: Any, groups: Any, fallback: Any, xp: Any
) -> tuple[Any, Any]:
    """Signed distances ``(..., K)`` [m] and unit outward normals ``(..., K, 3)``.

    See the module docstring for the formula and the choices on the medial axis.

    Args:
        points: ``(..., 3)`` [m] query points.
        centers: ``(K, 3)`` [m], c_j.
        half_extents: ``(K, 3)`` [m], h_jk > 0; ``inf`` for an unused component.
        groups: ``(K, 3, 3)`` 0/1, ``groups[j, k, a] = 1`` if world axis a belongs to group
            k of primitive j (the groups of one primitive partition the three axes).
        fallback: ``(K, 3, 3)``, the unit direction e_k used where ρ_k = 0 (zero for an
            unused component).
        xp: Array namespace.

    """
    d = points[..., None, :] - centers  # (..., K, 3)
    radial_sq = xp.sum((d * d)[..., None, :] * groups, axis=-1)  # (..., K, 3): ρ_k²
    has_direction = radial_sq > 0
    safe_radial = xp.sqrt(xp.where(has_direction, radial_sq, 1.0))
    # Where ρ_k = 0 the value e_k · d is 0 too, and its autodiff gradient is the chosen e_k.
    radial = xp.where(has_direction, safe_radial, xp.sum(fallback * d[..., None, :], axis=-1))
    direction = xp.where(
        has_direction[..., None], d[..., None, :] * groups / safe_radial[..., None], fallback
    )  # (..., K, 3, 3): e_k
    q = radial - half_extents
    q_out = xp.maximum(q, 0.0)
    outside_sq = xp.sum(q_out * q_out, axis=-1)
    outside, safe_outside = _sqrt_and_safe(outside_sq, xp)
    sd = outside + xp.minimum(xp.max(q, axis=-1), 0.0)
    nearest_face = xp.argmax(q, axis=-1)[..., None] == xp.arange(3)  # first maximum: lowest k
    coefficient = xp.where(
        (outside_sq > 0)[..., None], q_out / safe_outside[..., None], nearest_face
    )
    grad = xp.sum(coefficient[..., None] * direction, axis=-2)
    return sd, grad
