"""A small dense dual active-set QP solver (Goldfarb–Idnani) for weighted projections.

The CLF–CBF safety filter (``cbf.py``, SPEC §5) solves, per agent and per step,

    min_x ½ (x − x₀)ᵀ W (x − x₀)   s.t.   A x ≥ b,                                   (QP)

with W = diag(w) > 0, a handful of variables (3–5) and at most ~20 rows. A modelling layer
rebuilt every step costs milliseconds; this solver costs tens of microseconds. With the
change of variables y = W^{1/2} x the problem becomes a Euclidean projection of y₀ onto
{y : Ā y ≥ b}, Ā = A W^{-1/2}, which the dual method of Goldfarb & Idnani (Math. Prog. 27,
1983) solves exactly in finitely many steps: start from the unconstrained minimum y₀, add the
most violated row, take the full or partial step along the projection of its normal onto the
null space of the active normals, and drop a row whose multiplier would turn negative.

The unconstrained minimum is checked first, so a filter whose nominal input is already safe
pays one matrix–vector product. Infeasibility is detected (a violated row whose normal lies in
the span of active rows with no droppable multiplier) and reported, never raised.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_EPS = 1e-12


@dataclass(frozen=True)
class QPResult:
    """Outcome of one :func:`solve_projection_qp` call.

    Attributes:
        x: (n,) the minimiser (the last iterate when infeasible).
        feasible: False when the constraints were found infeasible.
        active: indices of the rows active at the solution.
        multipliers: (len(active),) their Lagrange multipliers (≥ 0).
        iterations: number of add/drop steps taken.

    """

    x: np.ndarray
    feasible: bool
    active: tuple[int, ...]
    multipliers: np.ndarray
    iterations: int


def solve_projection_qp(x0: np.ndarray, weights: np.ndarray, a: np.ndarray, b: np.ndarray,
                        tol: float = 1e-9, max_iter: int = 100) -> QPResult:
    """Solve (QP) ``min ½(x − x0)ᵀ diag(weights)(x − x0)  s.t.  a x ≥ b`` exactly.

    Args:
        x0: (n,) unconstrained minimiser (the nominal input).
        weights: (n,) positive diagonal of W.
        a: (m, n) constraint normals.
        b: (m,) constraint bounds.
        tol: Feasibility tolerance on ``a x − b``.
        max_iter: Bound on add/drop steps (reported as infeasible if reached).

    Returns:
        A :class:`QPResult`.

    """
    scale = 1.0 / np.sqrt(weights)
    abar = a * scale  # rows of Ā = A W^{-1/2}
    y0 = x0 / scale
    gram = abar @ abar.T  # (m, m) ĀĀᵀ: every step below needs only inner products of rows
    slack = abar @ y0 - b  # Ā y − b, updated incrementally
    m = slack.shape[0]
    norms = np.sqrt(np.diag(gram)) + _EPS
    step = np.zeros(m)  # Σ t·(multiplier change): y = y0 + Āᵀ step
    active: list[int] = []
    u: list[float] = []
    iterations = 0
    while True:
        scaled = slack / norms
        if active:
            scaled[active] = np.inf
        p = int(np.argmin(scaled)) if m else 0
        if m == 0 or scaled[p] >= -tol:
            return _result(y0, abar, step, scale, True, active, u, iterations)
        u_p = 0.0
        while True:
            iterations += 1
            if iterations > max_iter:
                return _result(y0, abar, step, scale, False, active, u, iterations)
            if active:
                g_aa = gram[np.ix_(active, active)]
                r = np.linalg.solve(g_aa, gram[active, p]) if len(active) > 1 else (
                    gram[active, p] / g_aa[0])
                zz = gram[p, p] - float(gram[p, active] @ r)
                r_list = r.tolist()
            else:
                zz = gram[p, p]
                r_list = []
            t1 = -slack[p] / zz if zz > _EPS * gram[p, p] else np.inf
            t2, k = np.inf, -1
            for j, rj in enumerate(r_list):
                if rj > _EPS and u[j] / rj < t2:
                    t2, k = u[j] / rj, j
            t = min(t1, t2)
            if not np.isfinite(t):
                return _result(y0, abar, step, scale, False, active, u, iterations)
            if np.isfinite(t1):
                # y += t z with z = ā_p − Σ_j r_j ā_j  (ā_j: active rows)
                step[p] += t
                slack = slack + t * gram[:, p]
                if active:
                    step[active] -= t * r
                    slack = slack - t * (gram[:, active] @ r)
            u = [uj - t * rj for uj, rj in zip(u, r_list)]
            u_p += t
            if t1 <= t2:
                active.append(p)
                u.append(u_p)
                break
            del active[k]
            del u[k]


def _result(y0: np.ndarray, abar: np.ndarray, step: np.ndarray, scale: np.ndarray,
            feasible: bool, active: list[int], u: list[float], iterations: int) -> QPResult:
    y = y0 + abar.T @ step if active or step.any() else y0
    return QPResult(y * scale, feasible, tuple(active), np.asarray(u), iterations)
