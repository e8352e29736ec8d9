"""Virtual-point coordinate transformation of the underactuated 5-DOF AUV ([PT-ADRC], eq. (3)–(4)).

The virtual point sits ℓ ahead of the centre of mass on the body x axis:

    η̄ = p + ℓ R(θ, ψ) e₁ = [x + ℓ cθ cψ,  y + ℓ cθ sψ,  z − ℓ sθ]

**Frame mapping.** The paper writes eq. (3) in NED (z down, θ nose-up). The project frame is
z up with θ positive nose-*down* (``auv_marl.dynamics.auv5``: ż = −u sθ + w cθ), i.e.
(z, θ)_ours = (−z, −θ)_NED with x, y, ψ unchanged; the nose of the vehicle is then at
z − ℓ sin θ in *both* readings, so the formula above is the paper's, mapped exactly.

Differentiating with the kinematics of ``auv5`` (ψ̇ = r / cθ) gives eq. (4),
η̄̇ = R₁(η) ν̄ + R₂(η, ν), ν̄ = [u, q, r]:

    R₁ = [[cψ cθ, −ℓ sθ cψ, −ℓ sψ],
          [sψ cθ, −ℓ sθ sψ,  ℓ cψ],
          [−sθ,   −ℓ cθ,     0   ]]
    R₂ = [−v sψ + w sθ cψ,  v cψ + w sθ sψ,  w cθ]   (+ the water current, if any)

The columns of R₁ are orthogonal with norms 1, ℓ, ℓ, so det R₁ = ℓ² ≠ 0 for every attitude:
the transformed system is fully actuated in ν̄ (the underactuated v, w enter only through R₂).

Every function is batched over leading axes and takes an array namespace ``xp`` (numpy or
``jax.numpy``).
"""

from __future__ import annotations

import numpy as np


def virtual_point(pose: np.ndarray, ell: float, xp=np) -> np.ndarray:
    """(..., 3) η̄ of poses ``[x, y, z, θ, ψ]`` (..., ≥5) (eq. (3), z up, θ nose-down) [m]."""
    pose = xp.asarray(pose)
    x, y, z, theta, psi = (pose[..., k] for k in range(5))
    ct = xp.cos(theta)
    return xp.stack([x + ell * ct * xp.cos(psi), y + ell * ct * xp.sin(psi),
                     z - ell * xp.sin(theta)], axis=-1)


def r1_matrix(theta, psi, ell: float, xp=np) -> np.ndarray:
    """(..., 3, 3) R₁(η) of eq. (4), mapping ν̄ = [u, q, r] to η̄̇ (see the module docstring)."""
    ct, st, cp, sp = xp.cos(theta), xp.sin(theta), xp.cos(psi), xp.sin(psi)
    zero = xp.zeros_like(ct)
    return xp.stack([
        xp.stack([cp * ct, -ell * st * cp, -ell * sp], axis=-1),
        xp.stack([sp * ct, -ell * st * sp, ell * cp], axis=-1),
        xp.stack([-st, -ell * ct, zero], axis=-1),
    ], axis=-2)


def r2_vector(theta, psi, v, w, xp=np) -> np.ndarray:
    """(..., 3) R₂(η, ν) of eq. (4): the unactuated sway/heave contribution to η̄̇ [m/s]."""
    ct, st, cp, sp = xp.cos(theta), xp.sin(theta), xp.cos(psi), xp.sin(psi)
    return xp.stack([-v * sp + w * st * cp, v * cp + w * st * sp, w * ct], axis=-1)


def virtual_point_rate(pose: np.ndarray, pose_rates: np.ndarray, ell: float,
                       xp=np) -> np.ndarray:
    """(..., 3) η̄̇ from world poses and their world rates ``[ẋ, ẏ, ż, θ̇, ψ̇]`` (state messages).

    η̄̇ = ṗ + ℓ d/dt [cθ cψ, cθ sψ, −sθ]; this is what a neighbour's broadcast
    ``[x, y, z, θ, ψ, ẋ, ẏ, ż, θ̇, ψ̇]`` allows a receiver to compute (no body velocities needed).
    """
    pose, pose_rates = xp.asarray(pose), xp.asarray(pose_rates)
    theta, psi = pose[..., 3], pose[..., 4]
    dtheta, dpsi = pose_rates[..., 3], pose_rates[..., 4]
    ct, st, cp, sp = xp.cos(theta), xp.sin(theta), xp.cos(psi), xp.sin(psi)
    nose = xp.stack([
        -st * cp * dtheta - ct * sp * dpsi,
        -st * sp * dtheta + ct * cp * dpsi,
        -ct * dtheta,
    ], axis=-1)
    rates = pose_rates[..., :3]
    return (np.asarray(rates, dtype=float) if xp is np else rates) + ell * nose
