"""A small dense dual active-set QP solver (Goldfarb–Idnani) for weighted projections.

The CLF–CBF safety filter (``cbf.py``, [LYAP-OPT]) solves, per agent and per step,

    min_x ½ (x − x₀)ᵀ W (x − x₀)   s.t.   A x ≥ b,   lower ≤ x ≤ upper,              (QP)

with W = diag(w) > 0, a handful of variables (3–5), a few general rows and box bounds. A
modelling layer rebuilt every step costs milliseconds, and even a numpy implementation pays
~1 µs per array call and needs dozens of them; so this solver converts the problem once to
plain Python floats and does all of its (tiny) linear algebra on lists. Box bounds are kept
as bounds (their normals are unit vectors: a slack or inner product is one subtraction),
not as dense rows.

With the change of variables y = W^{1/2} x the problem becomes a Euclidean projection of y₀
onto {y : Ā y ≥ b, W^{1/2} lower ≤ y ≤ W^{1/2} upper}, Ā = A W^{-1/2}. The minimiser is unique
(strict convexity). The solver tries, in order, these exact steps; each returns as soon as
it has the minimiser, so every path returns the same point up to the feasibility tolerance:

1. The unconstrained minimum: if y₀ satisfies every row and bound, it is the answer.
2. A guessed face (``warm_start``, e.g. the previous step's active rows; tried only when it
   holds at least two rows, since step 3 is as cheap for one): the minimiser with those
   constraints as equalities, from one small linear solve (``_face``); if its multipliers
   are ≥ 0 and it satisfies every constraint it is the KKT point, hence the minimiser.
3. The one-row relaxation: the projection onto the box and the single most violated row p
   (largest violation relative to ‖n_p‖) alone, in closed form (``_one_row``): for a row
   multiplier λ ≥ 0 the box-constrained minimiser is y(λ) = clip(y₀ + λ n_p), and λ is found
   by walking the breakpoints of the monotone piecewise-linear function n_pᵀy(λ). The
   minimiser of a relaxation that satisfies the dropped rows is the minimiser of (QP), and
   an empty relaxation means (QP) is infeasible. With at most one general row this step is
   the whole solve. (In the filter's scenario-B runs it is the answer for most of the solves
   that correct the nominal: the CLF row plus saturated speed bounds.)
4. The relaxation's face plus the most violated row q at its minimiser, checked as in step
   2 (the common two-row case: an obstacle row and the CLF row).
5. The dual method of Goldfarb & Idnani (Math. Prog. 27, 1983), started from the
   relaxation's minimiser, active constraints and multipliers (a valid dual start: that
   point minimises the objective subject to its active constraints, with multipliers ≥ 0):
   add the most violated constraint q and step along z, the projection of n_q onto the
   orthogonal complement of the active normals, by the full step (q becomes active) or by
   the partial step that drives an active multiplier to zero (that constraint is dropped).
   Active bounds are eliminated (they fix their coordinates) rather than factorised, so
   only the one or two active rows enter a linear solve (``_dual_active_set``).
   ``relax_first=False`` skips steps 3–4 and starts the dual method from y₀ with nothing
   active (the textbook start; kept as the reference that tests and the benchmark compare
   against).

Infeasibility is detected (an empty relaxation, or a violated constraint whose normal lies
in the span of the active normals with no droppable multiplier) and reported, never raised.

Constraint indices (``QPResult.active``): rows of ``a`` are 0…m−1, the lower bound of x_i is
m + i and the upper bound of x_i is m + n + i.
"""

from __future__ import annotations

import math
from operator import mul, sub
from typing import NamedTuple

import numpy as np

_EPS = 1e-12
_INF = math.inf
_NO_MULTIPLIERS = np.zeros(0)


class QPResult(NamedTuple):
    """Outcome of one :func:`solve_projection_qp` call.

    Attributes:
        x: (n,) the minimiser (the last iterate when infeasible).
        feasible: False when the constraints were found infeasible.
        active: indices of the constraints active at the solution (module docstring).
        multipliers: (len(active),) their Lagrange multipliers (≥ 0) in the problem in x:
            W (x − x₀) = Σ_active multiplier · normal, with normal a_j for a row, +e_i for a
            lower bound and −e_i for an upper bound.
        iterations: work done: faces checked, breakpoints visited by the one-row
            relaxation, and add/drop steps of the dual method (0 when the unconstrained
            minimum was feasible).

    """

    x: np.ndarray
    feasible: bool
    active: tuple[int, ...]
    multipliers: np.ndarray
    iterations: int


def solve_projection_qp(x0: np.ndarray, weights: np.ndarray, a: np.ndarray, b: np.ndarray,
                        lower: np.ndarray | None = None, upper: np.ndarray | None = None,
                        tol: float = 1e-9, max_iter: int = 100, relax_first: bool = True,
                        warm_start: tuple[int, ...] = ()) -> QPResult:
    """Solve (QP) ``min ½(x − x0)ᵀ diag(weights)(x − x0)`` s.t. ``a x ≥ b``, bounds, exactly.

    Args:
        x0: (n,) unconstrained minimiser (the nominal input).
        weights: (n,) positive diagonal of W.
        a: (m, n) constraint normals (m may be 0).
        b: (m,) constraint bounds.
        lower: (n,) lower bounds on x (−inf entries allowed), or None for none.
        upper: (n,) upper bounds on x (+inf entries allowed), or None for none.
        tol: Feasibility tolerance on the scaled slack ``(n_jᵀ y − b_j) / ‖n_j‖``.
        max_iter: Bound on the dual method's add/drop steps (reported as infeasible if
            reached).
        relax_first: Try the one-row relaxation and its face before the dual method
            (module docstring, steps 3–4); False starts the dual method from the
            unconstrained minimum (a single row is still solved in closed form). Both
            return the same minimiser.
        warm_start: Indices of constraints guessed active (module docstring, step 2),
            e.g. the active rows of the previous, similar problem. A wrong guess costs
            one face check; the result does not depend on it.

    Returns:
        A :class:`QPResult`.

    Raises:
        ValueError: A ``warm_start`` index names no constraint.

    """
    x = x0.tolist()
    n = len(x)
    if warm_start:
        _check_indices(warm_start, len(b), n)
    rows_x = a.tolist()
    rhs = b.tolist()
    lo = [-_INF] * n if lower is None else lower.tolist()
    hi = [_INF] * n if upper is None else upper.tolist()
    slack = _slacks(rows_x, rhs, x)  # = Ā y − b for any W
    rows_hold = not slack or min(slack) >= 0.0
    if rows_hold and min(map(sub, x, lo)) >= 0.0 and min(map(sub, hi, x)) >= 0.0:
        return QPResult(x0.astype(float), True, (), _NO_MULTIPLIERS, 0)

    w = weights.tolist()
    if w.count(1.0) == n:  # W = I: y = x, nothing to scale
        sqrt_w, rows, y = None, rows_x, x
    else:
        sqrt_w = [math.sqrt(wi) for wi in w]
        rows = [[rj / sj for rj, sj in zip(r, sqrt_w)] for r in rows_x]  # Ā = A W^{-1/2}
        y = [xi * si for xi, si in zip(x, sqrt_w)]
        lo = [li * si for li, si in zip(lo, sqrt_w)]
        hi = [ui * si for ui, si in zip(hi, sqrt_w)]
    m = len(rows)
    y0 = y
    if m == 0:
        y, feasible, active, u, steps = _one_row(y0, [], 0.0, lo, hi, 0, -1, tol)
        return _result(y, active, u, sqrt_w, feasible, steps, m, n)
    steps = 0
    if warm_start and sum(j < m for j in warm_start) >= 2:
        steps += 1
        hit = _face(y0, rows, rhs, lo, hi, list(warm_start), tol)
        if hit is not None:
            return _result(*hit, sqrt_w, True, steps, m, n)
    if m == 1 or relax_first:
        p = 0  # the most violated row by scaled slack, else the least slack
        if m > 1:
            p = _most_violated(rows, slack, 0.0)
            if p < 0:
                p = slack.index(min(slack))
        y, feasible, active, u, visited = _one_row(y0, rows[p], rhs[p], lo, hi, m, p, tol)
        steps += visited
        if not feasible or m == 1:
            return _result(y, active, u, sqrt_w, feasible, steps, m, n)
        slack = _slacks(rows, rhs, y)
        q = _most_violated(rows, slack, -tol)  # at the relaxation's minimiser
        if q < 0:
            return _result(y, active, u, sqrt_w, feasible, steps, m, n)
        steps += 1
        hit = _face(y0, rows, rhs, lo, hi, [*active, q], tol)
        if hit is not None:
            return _result(*hit, sqrt_w, True, steps, m, n)
    else:
        y, active, u = y0, [], []  # the textbook start: y₀, nothing active
    y, feasible, active, u, iterations = _dual_active_set(
        y, rows, rhs, slack, lo, hi, active, u, tol, max_iter)
    return _result(y, active, u, sqrt_w, feasible, steps + iterations, m, n)


def _check_indices(indices: tuple[int, ...], m: int, n: int) -> None:
    """Raise ValueError unless every index names a constraint (module docstring)."""
    for j in indices:
        if not 0 <= j < m + 2 * n:
            raise ValueError(f"warm_start: constraint index {j} out of range: {m} rows and "
                             f"{n} variables give indices 0…{m + 2 * n - 1}")


def _face(y0: list[float], rows: list[list[float]], rhs: list[float], lo: list[float],
          hi: list[float], face: list[int], tol: float
          ) -> tuple[list[float], list[int], list[float]] | None:
    """The minimiser of (QP) if it lies on the guessed ``face``, else None.

    Minimises ½‖y − y₀‖² with the constraints of ``face`` as equalities: a bound fixes its
    coordinate; with F the free coordinates and N the face's rows with their fixed
    coordinates zeroed, the row multipliers solve (N Nᵀ) λ = β − Ā ŷ (ŷ: y₀ with the fixed
    coordinates set), and y_F = y₀_F + (Āᵀλ)_F. A bound's multiplier is what stationarity
    y − y₀ = Āᵀλ ± μ_i e_i leaves at its coordinate. If every multiplier is ≥ 0 and y
    satisfies every row and bound (within ``tol``), y is the KKT point, hence the unique
    minimiser: returned as (y, face, multipliers).
    """
    n, m = len(y0), len(rows)
    if len(face) > n:
        return None  # more constraints than variables: not independent
    y = list(y0)
    sign = [0.0] * n  # +1: held at its lower bound, −1: at its upper bound, 0: free
    face_rows = []
    for j in face:
        if j < m:
            face_rows.append(j)
            continue
        i = (j - m) % n
        if sign[i]:
            return None  # both bounds of one coordinate, or a bound twice
        sign[i], y[i] = (1.0, lo[i]) if j < m + n else (-1.0, hi[i])
        if y[i] in (_INF, -_INF):
            return None  # an infinite bound is never active
    lam: list[float] = []
    g = [0.0] * n  # Āᵀλ
    if face_rows:
        active_rows = [rows[j] for j in face_rows]
        res = [-s for s in _slacks(active_rows, [rhs[j] for j in face_rows], y)]
        lam = _solve_gram([[0.0 if s else v for v, s in zip(r, sign)] for r in active_rows]
                          if any(sign) else active_rows, res)
        if lam is None or min(lam) < 0.0:
            return None
        g = [lam[0] * v for v in active_rows[0]]
        for lj, r in zip(lam[1:], active_rows[1:]):
            g = [gi + lj * ri for gi, ri in zip(g, r)]
    mult = dict(zip(face_rows, lam))
    for i, s in enumerate(sign):
        if s:
            mu = s * (y[i] - y0[i] - g[i])
            if mu < 0.0:
                return None
            mult[m + i if s > 0.0 else m + n + i] = mu
        else:
            y[i] += g[i]
            if y[i] - lo[i] < -tol or hi[i] - y[i] < -tol:
                return None
    for s, r in zip(_slacks(rows, rhs, y), rows):
        if s < 0.0 and s < -tol * (math.hypot(*r) + _EPS):
            return None
    return y, face, [mult[j] for j in face]


def _solve_spd(gram: list[list[float]], rhs: list[float]) -> list[float] | None:
    """Solve G λ = rhs for a small symmetric positive-(semi)definite G by Cholesky.

    Returns None if G is singular (dependent rows).
    """
    k = len(rhs)
    low = [[0.0] * k for _ in range(k)]
    for i in range(k):
        for j in range(i + 1):
            acc = gram[i][j]
            for t in range(j):
                acc -= low[i][t] * low[j][t]
            if i == j:
                if acc <= _EPS * (gram[i][i] + _EPS):
                    return None
                low[i][i] = math.sqrt(acc)
            else:
                low[i][j] = acc / low[j][j]
    z = list(rhs)
    for i in range(k):  # L z = rhs, then Lᵀ λ = z
        for t in range(i):
            z[i] -= low[i][t] * z[t]
        z[i] /= low[i][i]
    for i in range(k - 1, -1, -1):
        for t in range(i + 1, k):
            z[i] -= low[t][i] * z[t]
        z[i] /= low[i][i]
    return z


def _slacks(rows: list[list[float]], rhs: list[float], y: list[float]) -> list[float]:
    """``[n_jᵀ y − b_j for every row j]``."""
    if len(y) == 4:  # the filter's size, unrolled: twice as fast as sum(map(mul, …)) here
        y_0, y_1, y_2, y_3 = y
        return [r_0 * y_0 + r_1 * y_1 + r_2 * y_2 + r_3 * y_3 - bj
                for (r_0, r_1, r_2, r_3), bj in zip(rows, rhs)]
    return [sum(map(mul, r, y)) - bj for r, bj in zip(rows, rhs)]


def _dual_active_set(y: list[float], rows: list[list[float]], rhs: list[float],
                     slack: list[float], lo: list[float], hi: list[float], active: list[int],
                     u: list[float], tol: float, max_iter: int
                     ) -> tuple[list[float], bool, list[int], list[float], int]:
    """Goldfarb–Idnani on the scaled problem from a dual-feasible start (module docstring).

    ``y`` must minimise ½‖y − y₀‖² subject to the constraints ``active`` as equalities, with
    multipliers ``u`` ≥ 0 and linearly independent normals; ``slack`` is the rows' slack
    at ``y``. Active bounds are eliminated rather than factorised: they fix their
    coordinates, and with F the free coordinates and N_F the active rows restricted to F,
    adding a constraint with normal n steps along z = n_F − N_Fᵀr (z_i = 0 off F), where
    (N_F N_Fᵀ) r = N_F n_F gives the active rows' dual direction; an active bound's is
    s_i (n_i − Σ_j r_j n_{j,i}) (s_i = +1 lower, −1 upper), from n = z + Σ r_j n_j + Σ r_i s_i e_i.
    Returns (y, feasible, active, multipliers, add/drop steps).
    """
    n, m = len(y), len(rows)
    norms = [math.hypot(*r) + _EPS for r in rows]
    bounded = [i for i in range(n) if lo[i] > -_INF or hi[i] < _INF]
    act_rows: list[int] = []  # active rows, their multipliers
    u_rows: list[float] = []
    sign = [0.0] * n  # active bounds: +1 lower, −1 upper, 0 free; their multipliers
    u_bnd = [0.0] * n
    for j, uj in zip(active, u):
        if j < m:
            act_rows.append(j)
            u_rows.append(uj)
        else:
            i = (j - m) % n
            sign[i], u_bnd[i] = (1.0 if j < m + n else -1.0), uj
    iterations = 0
    while True:
        p, worst = -1, -tol  # most violated inactive constraint and its scaled slack
        for j, s in enumerate(slack):
            if s < 0.0 and j not in act_rows:
                s /= norms[j]
                if s < worst:
                    p, worst = j, s
        for i in bounded:
            if not sign[i]:
                if y[i] - lo[i] < worst:
                    p, worst = m + i, y[i] - lo[i]
                if hi[i] - y[i] < worst:
                    p, worst = m + n + i, hi[i] - y[i]
        if p < 0:
            return (y, True, *_gi_active(act_rows, u_rows, sign, u_bnd, m), iterations)
        if p < m:
            n_p, s_p, norm2_p, i_p = rows[p], slack[p], norms[p] * norms[p], -1
        else:  # a bound: n_p = ±e_i
            n_p, s_p, norm2_p, i_p = _normal(p, rows, n), worst, 1.0, (p - m) % n
        u_p = 0.0
        while True:
            iterations += 1
            if iterations > max_iter:
                return (y, False, *_gi_active(act_rows, u_rows, sign, u_bnd, m), iterations)
            fixed = any(sign)
            z = [0.0 if s else v for v, s in zip(n_p, sign)] if fixed else n_p
            r_rows: list[float] = []
            if act_rows:
                free_rows = ([[0.0 if s else v for v, s in zip(rows[j], sign)] for j in act_rows]
                             if fixed else [rows[j] for j in act_rows])
                r_rows = _solve_gram(free_rows, [sum(map(mul, fr, z)) for fr in free_rows])
                if r_rows is None:  # dependent active rows: only by rounding; report, never raise
                    return (y, False, *_gi_active(act_rows, u_rows, sign, u_bnd, m), iterations)
                for rj, fr in zip(r_rows, free_rows):
                    z = [zi - rj * fi for zi, fi in zip(z, fr)]
            zz = sum(map(mul, z, z))
            t1 = -s_p / zz if zz > _EPS * norm2_p else _INF
            t2, k = _INF, -1  # k ≥ 0: active row k; k < −1: the bound of coordinate −k − 2
            for kk, (uj, rj) in enumerate(zip(u_rows, r_rows)):
                if rj > _EPS and uj / rj < t2:
                    t2, k = uj / rj, kk
            r_bnd = [0.0] * n
            if fixed:
                for i, s in enumerate(sign):
                    if s:
                        ri = n_p[i]
                        for rj, j in zip(r_rows, act_rows):
                            ri -= rj * rows[j][i]
                        ri *= s
                        r_bnd[i] = ri
                        if ri > _EPS and u_bnd[i] / ri < t2:
                            t2, k = u_bnd[i] / ri, -i - 2
            t = t1 if t1 < t2 else t2
            if t == _INF:
                return (y, False, *_gi_active(act_rows, u_rows, sign, u_bnd, m), iterations)
            if t1 < _INF:
                y = [yi + t * zi for yi, zi in zip(y, z)]
                s_p += t * zz
            u_rows = [uj - t * rj for uj, rj in zip(u_rows, r_rows)]
            if fixed:
                u_bnd = [ui - t * ri for ui, ri in zip(u_bnd, r_bnd)]
            u_p += t
            if t1 <= t2:  # full step: p joins the active set
                if i_p < 0:
                    act_rows.append(p)
                    u_rows.append(u_p)
                else:
                    sign[i_p] = 1.0 if p < m + n else -1.0
                    u_bnd[i_p] = u_p
                    y[i_p] = lo[i_p] if p < m + n else hi[i_p]
                break
            if k >= 0:  # partial step: drop the constraint whose multiplier reached zero
                del act_rows[k], u_rows[k]
            else:
                sign[-k - 2] = u_bnd[-k - 2] = 0.0
        slack = _slacks(rows, rhs, y)


def _gi_active(act_rows: list[int], u_rows: list[float], sign: list[float],
               u_bnd: list[float], m: int) -> tuple[list[int], list[float]]:
    """Active constraint indices (rows, then bounds) and their multipliers."""
    n = len(sign)
    bounds = [i for i in range(n) if sign[i]]
    return (act_rows + [m + i if sign[i] > 0.0 else m + n + i for i in bounds],
            u_rows + [u_bnd[i] for i in bounds])


def _solve_gram(rows: list[list[float]], rhs: list[float]) -> list[float] | None:
    """Solve (N Nᵀ) r = rhs for a few rows N (closed form up to two); None if dependent."""
    if len(rows) == 1:
        g11 = sum(map(mul, rows[0], rows[0]))
        return [rhs[0] / g11] if g11 > _EPS else None
    if len(rows) == 2:
        f1, f2 = rows
        g11, g12, g22 = sum(map(mul, f1, f1)), sum(map(mul, f1, f2)), sum(map(mul, f2, f2))
        det = g11 * g22 - g12 * g12
        if det <= _EPS * g11 * g22:
            return None
        return [(g22 * rhs[0] - g12 * rhs[1]) / det, (g11 * rhs[1] - g12 * rhs[0]) / det]
    return _solve_spd([[sum(map(mul, r1, r2)) for r2 in rows] for r1 in rows], rhs)


def _normal(j: int, rows: list[list[float]], n: int) -> list[float]:
    """Dense normal of constraint ``j`` (a row, or ±e_i for a lower/upper bound)."""
    m = len(rows)
    if j < m:
        return rows[j]
    e = [0.0] * n
    e[(j - m) % n] = 1.0 if j < m + n else -1.0
    return e


def _most_violated(rows: list[list[float]], slack: list[float], worst: float) -> int:
    """Index of the row whose slack per unit normal is most negative and below ``worst``, or −1."""
    p = -1
    for j, s in enumerate(slack):
        if s < 0.0:
            s /= math.hypot(*rows[j]) + _EPS
            if s < worst:
                p, worst = j, s
    return p


def _one_row(y0: list[float], nrm: list[float], beta: float, lo: list[float],
             hi: list[float], m: int, row: int, tol: float
             ) -> tuple[list[float], bool, list[int], list[float], int]:
    """Exact projection onto {nᵀy ≥ β} ∩ [lo, hi] (at most one general row), in closed form.

    For a multiplier λ ≥ 0 of the row, the minimiser over the box is y(λ) = clip(y₀ + λn),
    and g(λ) = nᵀy(λ) is continuous, nondecreasing and piecewise linear with breakpoints
    where a coordinate enters or leaves its box. λ* is the smallest λ with g(λ) = β (0 if
    g(0) ≥ β), found by walking the ≤ 2n sorted breakpoints with the slope g' = Σ n_i² over
    the free coordinates; if g stays below β (slope 0 beyond the last one) the set is empty.
    An empty ``nrm`` means no row (the projection onto the box). Returns (y, feasible,
    active, multipliers, breakpoints visited); the row is reported as constraint ``row``,
    the bounds as m + i / m + n + i.
    """
    n = len(y0)
    lam, visited, feasible = 0.0, 0, True
    if nrm:
        # g(0) = nᵀ clip(y₀); g'(λ) = Σ n_i² over the coordinates free at λ, their number, and
        # the breakpoints where a coordinate enters (+) or leaves (−) the free set
        g, slope, n_free, events = 0.0, 0.0, 0, []
        for yi, ni, li, ui in zip(y0, nrm, lo, hi):
            if ni > 0.0:
                near, far = li, ui
            elif ni < 0.0:
                near, far = ui, li
            else:
                continue
            leave = (far - yi) / ni  # ±inf for an infinite bound
            if leave <= 0.0:  # at its far bound for every λ ≥ 0
                g += ni * far
                continue
            enter = (near - yi) / ni
            if enter > 0.0:
                g += ni * near
                events.append((enter, ni * ni, 1))
            else:
                g += ni * yi
                slope += ni * ni
                n_free += 1
            if leave < _INF:
                events.append((leave, -ni * ni, -1))
        if g < beta - tol * (math.hypot(*nrm) + _EPS):
            events.sort()
            lam_prev = 0.0
            for lam_k, jump, count in events:
                visited += 1
                g_k = g + slope * (lam_k - lam_prev)
                if g_k >= beta:
                    break
                g, lam_prev, n_free = g_k, lam_k, n_free + count
                slope = slope + jump if n_free else 0.0  # no rounding residue once none is free
            feasible = n_free > 0
            lam = lam_prev + (beta - g) / slope if feasible else lam_prev
    else:
        nrm = [0.0] * n
    y, active, mult = [], ([row] if lam > 0.0 else []), ([lam] if lam > 0.0 else [])
    for i, (yi, ni, li, ui) in enumerate(zip(y0, nrm, lo, hi)):
        free = yi + lam * ni
        if free < li:  # held at the lower bound: multiplier lo − (y₀ + λn)
            y.append(li)
            active.append(m + i)
            mult.append(li - free)
        elif free > ui:
            y.append(ui)
            active.append(m + n + i)
            mult.append(free - ui)
        else:
            y.append(free)
    return y, feasible, active, mult, visited


def _result(y: list[float], active: list[int], u: list[float], sqrt_w: list[float] | None,
            feasible: bool, iterations: int, m: int, n: int) -> QPResult:
    """Map the scaled solution back: x = W^{-1/2} y, multipliers of the problem in x.

    A row's multiplier is the same in both problems (Āy = Ax); the bound y_i ≥ √w_i lo_i is
    √w_i times the bound x_i ≥ lo_i, so its multiplier in x is √w_i times the scaled one.
    """
    if sqrt_w is None:
        return QPResult(np.array(y), feasible, tuple(active), np.array(u), iterations)
    x = [yi / si for yi, si in zip(y, sqrt_w)]
    u = [uj if j < m else uj * sqrt_w[(j - m) % n] for j, uj in zip(active, u)]
    return QPResult(np.array(x), feasible, tuple(active), np.array(u), iterations)
