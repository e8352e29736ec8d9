"""Distributed formation error over the graph with leader pinning ([PT-ADRC], eq. (10)–(11)).

With S_j the UTABF image of x_{j,1} = η̄_j − δ_j (node 0: the virtual leader, η̄_0 = p_0,
δ_0 = 0) and Ṡ_j = Γ_j ẋ_{j,1} + ρ_j, eq. (10) and its derivative (11) are

    e_{i,1} = Σ_j a_ij (S_i − S_j) + a_i0 (S_i − S_0)
    ė_{i,1} = (d_i + a_i0) Π_i x_{i,2} + ζ_{i,2},   Π_i = Γ_i R₁(η_i)
    ζ_{i,2} = (d_i + a_i0) ξ_i − Σ_j a_ij Ṡ_j − a_i0 Ṡ_0,   ξ_i = Γ_i (R₂ − δ̇_i) + ρ_i

(d_i = Σ_j a_ij). Neighbour quantities come only from received messages.
:func:`formation_errors` is the batched form over all agents (array namespace ``xp``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FormationError:
    """e_{i,1} (3,), ζ_{i,2} (3,), Π_i (3, 3) and the total weight d_i + a_i0 of one agent."""

    e1: np.ndarray
    zeta: np.ndarray
    pi: np.ndarray
    weight: float


def formation_error(s_i: np.ndarray, xi_i: np.ndarray, pi_i: np.ndarray,
                    neighbor_s: np.ndarray, neighbor_s_dot: np.ndarray,
                    weights: np.ndarray) -> FormationError:
    """Eq. (10)–(11) for one agent.

    Args:
        s_i: (3,) own S_i.
        xi_i: (3,) own ξ_i = Γ_i (R₂ − δ̇_i) + ρ_i.
        pi_i: (3, 3) own Π_i = Γ_i R₁.
        neighbor_s: (k, 3) S_j of the in-neighbours (leader included when pinned).
        neighbor_s_dot: (k, 3) their Ṡ_j.
        weights: (k,) a_ij (a_i0 for the leader).

    Raises:
        ValueError: if the agent has no in-neighbour (d_i + a_i0 = 0).

    """
    w = np.asarray(weights, dtype=float)
    if not float(np.sum(w)) > 0.0:
        raise ValueError("formation error: the agent has no in-neighbour (d_i + a_i0 = 0)")
    e1, zeta, total = formation_errors(s_i, xi_i, np.asarray(neighbor_s),
                                       np.asarray(neighbor_s_dot), w)
    return FormationError(e1=e1, zeta=zeta, pi=pi_i, weight=float(total))


def formation_errors(s_i, xi_i, neighbor_s, neighbor_s_dot, weights, xp=np) -> tuple:
    """Eq. (10)–(11) for a batch of agents: ``(e_{i,1} (..., 3), ζ_{i,2} (..., 3), d_i + a_i0)``.

    Args:
        s_i: (..., 3) own S_i.
        xi_i: (..., 3) own ξ_i.
        neighbor_s: (..., k, 3) S_j of the in-neighbour slots.
        neighbor_s_dot: (..., k, 3) their Ṡ_j.
        weights: (..., k) a_ij (0 on unused slots).
        xp: Array namespace.

    """
    total = xp.sum(weights, axis=-1)
    row = weights[..., None, :]
    e1 = total[..., None] * s_i - xp.matmul(row, neighbor_s)[..., 0, :]
    zeta = total[..., None] * xi_i - xp.matmul(row, neighbor_s_dot)[..., 0, :]
    return e1, zeta, total
