"""Lyapunov–Krasovskii LMI certificate for delayed discrete-time leader–follower consensus.

Theorem 1 of Yue et al., *J. Mar. Sci. Eng.* 2023, 11, 1362 ([LMI]), reconstructed. The
derivation and every reconstruction are in ``docs/baselines/lmi_certificate.md``; in short:

* **Kronecker reduction.** With K_p = k_p I₅, K_v = k_v I₅, eq. (24) is I₅ ⊗ (one axis)
  after permuting coordinates by axis, so each 10n-dimensional LMI is I₅ ⊗ (axis LMI) and
  the axis LMI is its compression: equivalent feasibility, 1/125 of the solver cost. Per axis,
  δ = [x; v] ∈ R^{2n}, δ(k+1) = Aδ(k) + B_x(h) x(k−τ_p(k)) + B_v(h) v(k−τ_v(k)) with
  A = [[I, T I], [0, I]], B_x = −[T²/2; T] ⊗ k_p H L_P, B_v = −[T²/2; T] ⊗ k_v H L_V,
  L_P = L_p + L_p0, L_V = L_v + L_v0, H = diag(h_i) the S_U scaling of eq. (20), and
  τ_p, τ_v ∈ [m, M]. The leader's own input is taken as zero, as in eq. (24).
* **Functional**: the paper's V₁…V₄ with α = 2α₁, β = e^{−α} (V(k+1) ≤ βV(k)); R₂ split per
  channel (R_p ⊕ R_v); the τ_p terms (P₂, R_p) act on positions and the τ_v terms (P₃, R_v)
  on velocities only, the parts of the delayed states that enter the dynamics.
* **Bounding step (replaces the paper's Ω₂).** With free weighting only at δ(k−m), δ(k−M),
  δ(k−τ) is unconstrained and the LMI is delay-independent: infeasible for any double
  integrator loop (checked: even α₁ = 0 fails for the paper's gains). We use Jensen's
  inequality plus the reciprocally convex lemma (slack Q_p, Q_v; ``method="rcc"``) or Jensen
  alone (``method="jensen"``, smaller, more conservative). Ω(h) is convex in h, so the LMI is
  imposed at every vertex h ∈ {h_lower, 1}ⁿ. The m-range terms P₁, R₁, Q₁ are dropped.
* **α₂** (Definition 2, eq. 32): ‖ζ(k)‖ ≤ α₂ e^{−α₁k} z with α₂ = √(λ̄₂/λ̄₁), λ̄₁ = λ_min(P),
  λ̄₂ = Σ_X w_X λ_max(X) ≥ V(0)/z² (:func:`_weights`). The SDP minimises λ̄₂ subject to P ⪰ I.
* **Theorem 2** (gain synthesis) is in ``lmi_synthesis.py``: Schur complement + the paper's
  tangent bound on P⁻¹, (MR)⁻¹ at a matrix point, iterated; results certified here.
* **Solver: Clarabel** (interior point, 1e-8 tolerances, deterministic, 0.7 s CPU for the
  paper). SCS (first order) reports "optimal" on the paper's problem but its point violates
  Ω ≺ 0 by 1.4e-4 relative, so verification rejects it: these slow loops have ~1e-6 margins.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import time
import warnings
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import scipy.linalg as sla

__all__ = [
    "Certificate", "ConsensusLMIProblem", "GainSearch", "Verification", "certified_radius",
    "certify", "certify_cached", "certify_growth_reading", "lift_to_paper_coordinates",
    "max_certified_rate", "paper_problem", "rate_upper_bound", "search_gains", "verify_solution",
]

FORMULATION_VERSION = "lk-jensen-rcc/1"
_SPACE = {"P": "s", "P4": "s", "P2": "x", "R_p": "x", "Q_p": "x", "P3": "v", "R_v": "v",
          "Q_v": "v"}


def _matrix(name: str, value, n: int | None) -> np.ndarray:
    a = np.array(value, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
        raise ValueError(f"{name}: expected a square matrix, got shape {a.shape}")
    if n is not None and a.shape != (n, n):
        raise ValueError(f"{name}: shape {a.shape}, expected ({n}, {n}) like L_p")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: entries must be finite")
    a.setflags(write=False)
    return a


def _check_graph(lap: str, pin: str, L: np.ndarray, L0: np.ndarray) -> None:
    off = L - np.diag(np.diag(L))
    if np.any(off > 0) or np.any(np.abs(L.sum(axis=1)) > 1e-9 * (1 + np.abs(L).max())):
        raise ValueError(f"{lap}: not a Laplacian (off-diagonals must be <= 0, rows sum to 0)")
    if np.any(L0 - np.diag(np.diag(L0)) != 0) or np.any(np.diag(L0) < 0):
        raise ValueError(f"{pin}: must be diagonal with nonnegative leader weights")
    reached = np.diag(L0) > 0
    for _ in range(len(L)):
        reached = reached | np.any((off < 0) & reached[None, :], axis=1)
    if not reached.all():
        raise ValueError(f"{lap}/{pin}: followers {list(np.flatnonzero(~reached) + 1)} are not"
                         " reachable from the leader (Assumption 2: leader-rooted spanning tree)")


@dataclass(frozen=True, eq=False)
class ConsensusLMIProblem:
    """Data of Theorem 1: topologies, period, delay range, gains and decay rate.

    Args:
        L_p, L_v: (n, n) follower Laplacians of G_p, G_v (l_ij = −a_ij, l_ii = Σ_j a_ij).
        L_p0, L_v0: (n, n) diagonal leader-pinning weights a_p0i, b_v0i.
        T: control period [s].  m, M: delay bounds in steps, 0 ≤ m ≤ τ_p, τ_v ≤ M.
        k_p, k_v: scalar gains (K_p = k_p I₅, K_v = k_v I₅).  alpha1: decay rate per step.
        rho_lower: ρ̲, radius of a ball around 0 inside every U_i (Assumption 1).
        h_lower: certify every scaling h_i(k) ∈ [h_lower, 1] of eq. (20) (1: S_U inactive).

    Raises:
        ValueError: naming the offending argument.

    """

    L_p: np.ndarray
    L_p0: np.ndarray
    L_v: np.ndarray
    L_v0: np.ndarray
    T: float
    m: int
    M: int
    k_p: float
    k_v: float
    alpha1: float
    rho_lower: float = 1.0
    h_lower: float = 1.0

    def __post_init__(self) -> None:
        n = _matrix("L_p", self.L_p, None).shape[0]
        for name in ("L_p", "L_p0", "L_v", "L_v0"):
            object.__setattr__(self, name, _matrix(name, getattr(self, name), n))
        _check_graph("L_p", "L_p0", self.L_p, self.L_p0)
        _check_graph("L_v", "L_v0", self.L_v, self.L_v0)
        rules = {"m": lambda v: v >= 0 and v.is_integer(), "M": lambda v: v >= 0 and v.is_integer(),
                 "T": lambda v: v > 0, "k_p": lambda v: v > 0, "k_v": lambda v: v > 0,
                 "alpha1": lambda v: v >= 0, "rho_lower": lambda v: v > 0,
                 "h_lower": lambda v: 0 < v <= 1}
        for name, rule in rules.items():
            v = getattr(self, name)
            try:
                f = float(v)
            except (TypeError, ValueError):
                f = float("nan")
            if isinstance(v, bool) or not np.isfinite(f) or not rule(f):
                raise ValueError(f"{name}: invalid value {v!r}")
            object.__setattr__(self, name, int(f) if name in ("m", "M") else f)
        if self.m > self.M:
            raise ValueError(f"m: lower delay bound {self.m} exceeds M = {self.M}")

    @property
    def n_followers(self) -> int:
        """Number of followers n."""
        return int(self.L_p.shape[0])

    def error_dynamics(self, h: np.ndarray | None = None):
        """Per-axis (A (2n,2n), B_x (2n,n), B_v (2n,n)) of eq. (24) for scalings h (default 1)."""
        n, T = self.n_followers, self.T
        H = np.diag(np.ones(n) if h is None else np.asarray(h, dtype=float))
        A = np.block([[np.eye(n), T * np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
        col = np.array([[T * T / 2], [T]])
        B_x = -np.kron(col, self.k_p * H @ (self.L_p + self.L_p0))
        B_v = -np.kron(col, self.k_v * H @ (self.L_v + self.L_v0))
        return A, B_x, B_v

    def stacked_dynamics(self, h: np.ndarray | None = None):
        """Return (A, A_p, A_v), each (2n, 2n): δ(k+1) = Aδ + A_pδ(k−τ_p) + A_vδ(k−τ_v)."""
        A, B_x, B_v = self.error_dynamics(h)
        Z = np.zeros_like(B_x)
        return A, np.hstack([B_x, Z]), np.hstack([Z, B_v])

    def to_dict(self) -> dict:
        """JSON-serialisable field values (exact float round trip)."""
        items = asdict(self).items()
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in items}


@dataclass(frozen=True, eq=False)
class Certificate:
    """Outcome of :func:`certify`.

    Attributes:
        feasible: True only if the SDP was solved *and* :func:`verify_solution` passed.
        alpha2: certified overshoot constant of eq. (32) (None unless feasible).
        status: human-readable outcome, including the solver's status.
        solve_time_s: wall-clock seconds of ``cvxpy.Problem.solve`` (compile + solve).
        min_eigenvalue_margin: smallest relative margin found by the verification (NaN if none).
        matrices: per-axis decision matrices in original coordinates: P, P4 (2n, 2n) on δ;
            P2, R_p, Q_p (n, n) on positions; P3, R_v, Q_v (n, n) on velocities.

    """

    feasible: bool
    alpha2: float | None
    status: str
    solve_time_s: float
    min_eigenvalue_margin: float
    matrices: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Verification:
    """Result of :func:`verify_solution`: pass flag, smallest relative margin, explanation."""

    passed: bool
    margin: float
    detail: str


def paper_problem(*, alpha1: float = 0.136, h_lower: float = 1.0) -> ConsensusLMIProblem:
    """Return the §5 configuration of [LMI] (Laplacian signs reconstructed).

    With α₁ = 0.136 it is *not* certifiable by any method: the constant-delay loop
    (τ_p, τ_v) = (2, 0) has spectral radius 0.99755, so α₁ < 0.00245 is necessary.
    """
    L_p = np.array([[0, 0, 0, 0, 0], [0, 0, 0, 0, 0], [-1, 0, 1, 0, 0], [-1, 0, 0, 1, 0],
                    [0, -1, 0, 0, 1]], dtype=float)
    L_v = np.array([[1, 0, -1, 0, 0], [0, 1, 0, -1, 0], [0, 0, 0, 0, 0], [0, 0, 0, 0, 0],
                    [0, 0, 0, -1, 1]], dtype=float)
    return ConsensusLMIProblem(L_p, np.diag([1.0, 1, 0, 0, 0]), L_v, np.diag([0.0, 0, 1, 1, 1]),
                               T=0.5, m=0, M=2, k_p=0.002, k_v=0.08, alpha1=alpha1,
                               rho_lower=1.0, h_lower=h_lower)


def lift_to_paper_coordinates(X: np.ndarray) -> np.ndarray:
    """Map a per-axis (2n, 2n) matrix to the paper's 10n ordering: Π (I₅ ⊗ X) Πᵀ."""
    n = X.shape[0] // 2
    full = np.zeros((10 * n, 10 * n))
    for axis in range(5):
        idx = [i * 10 + c * 5 + axis for c in (0, 1) for i in range(n)]
        full[np.ix_(idx, idx)] = X
    return full


def rate_upper_bound(problem: ConsensusLMIProblem) -> float:
    """Necessary bound: no certificate exists for α₁ ≥ min −ln ρ over constant delays.

    Constant delays (τ_p, τ_v) ∈ [m, M]² and H = I are admissible, so any certified rate is
    below −ln of each such loop's spectral radius (companion form of order 2n(max τ + 1));
    corners and up to six equal-delay pairs are checked.
    """
    A, A_p, A_v = problem.stacked_dynamics()
    s, m, M = A.shape[0], problem.m, problem.M
    pairs = {(m, M), (M, m)} | {(d, d) for d in np.unique(np.linspace(m, M, 6).round().astype(int))}
    best = np.inf
    for dp, dv in sorted(pairs):
        D = max(dp, dv)
        F = np.zeros((s * (D + 1), s * (D + 1)))
        F[:s, :s] += A
        F[:s, dp * s:(dp + 1) * s] += A_p
        F[:s, dv * s:(dv + 1) * s] += A_v
        F[s:, :-s] = np.eye(s * D)
        best = min(best, -np.log(max(np.abs(np.linalg.eigvals(F)).max(), 1e-300)))
    return float(best)


def _balancing(problem: ConsensusLMIProblem):
    """Block-diagonal coordinates x̃ = S_x x, ṽ = S_v v from the delay-free Lyapunov matrix."""
    A, B_x, B_v = problem.error_dynamics()
    n, acl = problem.n_followers, A + np.hstack([B_x, B_v])
    if np.abs(np.linalg.eigvals(acl)).max() >= 1:
        return np.eye(n), np.eye(n)
    P0 = sla.solve_discrete_lyapunov(acl.T, np.eye(2 * n))

    def sqrtm(X):
        w, V = np.linalg.eigh((X + X.T) / 2)
        return (V * np.sqrt(w)) @ V.T

    S_x, S_v = sqrtm(P0[:n, :n]), sqrtm(P0[n:, n:])
    scale = max(np.linalg.norm(S_x, 2), np.linalg.norm(S_v, 2))
    return S_x / scale, S_v / scale


def _weights(problem: ConsensusLMIProblem, names) -> dict:
    """Coefficients w_X with V(0) ≤ Σ w_X λ_max(X) z² (see module docstring)."""
    b, m, M = np.exp(-2 * problem.alpha1), problem.m, problem.M
    S = [float(sum(b**j for j in range(d))) for d in range(M + 1)]
    w = {"P": 1.0, "P2": S[M] + sum(S[m:M]), "P3": S[M] + sum(S[m:M]), "P4": S[M],
         "R_p": 4 * sum(S[1:]), "R_v": 4 * sum(S[1:])}
    return {k: w[k] for k in names if k in w}


def _names(problem: ConsensusLMIProblem, method: str) -> tuple:
    if problem.M == 0:
        return ("P",)
    return ("P", "P2", "P3", "R_p", "R_v") + (("P4", "Q_p", "Q_v") if method == "rcc" else ())


def _vertices(problem: ConsensusLMIProblem) -> list:
    n = problem.n_followers
    if problem.h_lower == 1.0:
        return [np.ones(n)]
    if n > 8:
        raise ValueError("h_lower: vertex enumeration (2^n LMIs) is limited to n <= 8 followers")
    return [np.array(v) for v in itertools.product((problem.h_lower, 1.0), repeat=n)]


def _lmi_parts(problem, method, X, bmat):
    """Gain-independent part Ψ of Ω, the positivity blocks, and the selectors J_k, J_xp, J_vv.

    Ω(h) = Ψ + Γ₁ᵀPΓ₁ + M(Γ₂ₓᵀR_pΓ₂ₓ + Γ₂ᵥᵀR_vΓ₂ᵥ) with Γ₁ = A J_k + B_x J_xp + B_v J_vv and
    Γ₂ = Γ₁ − J_k (M ≥ 1; see the module docstring and ``docs/baselines/lmi_certificate.md``).
    """
    n, m, M = problem.n_followers, problem.m, problem.M
    b = np.exp(-2 * problem.alpha1)
    pos = [X[k] for k in ("P", "P2", "P3", "R_p", "R_v", "P4") if k in X]
    nc = 6 if method == "rcc" else 4
    J = [np.eye(nc * n)[c * n:(c + 1) * n] for c in range(nc)]
    Jk, bM = np.vstack(J[:2]), b**M
    if method == "rcc":
        F = [np.vstack([J[0] - J[2], J[2] - J[4]]), np.vstack([J[1] - J[3], J[3] - J[5]])]
        W = [bmat([[X[r], X[q]], [X[q].T, X[r]]]) for r, q in (("R_p", "Q_p"), ("R_v", "Q_v"))]
        pos += W
    else:
        F, W = [J[0] - J[2], J[1] - J[3]], [X["R_p"], X["R_v"]]
    fixed = ((1 + M - m) * (J[0].T @ X["P2"] @ J[0] + J[1].T @ X["P3"] @ J[1])
             - bM * (J[2].T @ X["P2"] @ J[2] + J[3].T @ X["P3"] @ J[3])
             - b * Jk.T @ X["P"] @ Jk - (bM / M) * (F[0].T @ W[0] @ F[0] + F[1].T @ W[1] @ F[1]))
    if method == "rcc":
        JM = np.vstack(J[4:6])
        fixed = fixed + Jk.T @ X["P4"] @ Jk - bM * JM.T @ X["P4"] @ JM
    return fixed, pos, Jk, J[2], J[3]


def _lmis(problem, method, X, systems, bmat):
    """Ω(h) for each vertex system (balanced coordinates) plus the positivity blocks."""
    n, M = problem.n_followers, problem.M
    b = np.exp(-2 * problem.alpha1)
    if M == 0:
        pos = [X["P"]]
        return [(lambda g: g.T @ X["P"] @ g - b * X["P"])(A + np.hstack([Bx, Bv]))
                for A, Bx, Bv in systems], pos
    fixed, pos, Jk, Jx, Jv = _lmi_parts(problem, method, X, bmat)
    out = []
    for A, Bx, Bv in systems:
        g1 = A @ Jk + Bx @ Jx + Bv @ Jv
        g2 = g1 - Jk
        out.append(fixed + g1.T @ X["P"] @ g1
                   + M * (g2[:n].T @ X["R_p"] @ g2[:n] + g2[n:].T @ X["R_v"] @ g2[n:]))
    return out, pos


def _setup(problem):
    S_x, S_v = _balancing(problem)
    S = sla.block_diag(S_x, S_v)
    tr = {"s": S, "x": S_x, "v": S_v}
    inv = {k: np.linalg.inv(v) for k, v in tr.items()}
    systems = []
    for h in _vertices(problem):
        A, B_x, B_v = problem.error_dynamics(h)
        systems.append((S @ A @ inv["s"], S @ B_x @ inv["x"], S @ B_v @ inv["v"]))
    return tr, inv, systems


def verify_solution(problem: ConsensusLMIProblem, matrices: dict, margin_tol: float = 1e-7,
                    method: str | None = None) -> Verification:
    """Check a candidate certificate with numpy eigenvalues, independently of the solver.

    Every LMI Ω(h) must satisfy λ_max ≤ −margin_tol·σ and every positivity block
    λ_min ≥ margin_tol·σ, where σ is the largest spectral norm of the decision matrices;
    all computed in the balanced coordinates in which the SDP is posed.
    """
    method = method or ("rcc" if "Q_p" in matrices else "jensen")
    names = _names(problem, method)
    missing = [k for k in names if k not in matrices]
    if missing:
        return Verification(False, float("nan"), f"missing matrices {missing}")
    tr, inv, systems = _setup(problem)
    X = {}
    for k in names:
        Y = np.asarray(matrices[k], dtype=float)
        Ti = inv[_SPACE[k]]
        if Y.shape != (Ti.shape[0],) * 2 or not np.all(np.isfinite(Y)):
            return Verification(False, float("nan"), f"{k}: bad shape {Y.shape} or non-finite")
        if not k.startswith("Q") and np.abs(Y - Y.T).max() > 1e-9 * np.abs(Y).max():
            return Verification(False, float("nan"), f"{k}: not symmetric")
        X[k] = Ti.T @ (Y if k.startswith("Q") else (Y + Y.T) / 2) @ Ti
    sigma = max(np.linalg.norm(X[k], 2) for k in names if not k.startswith("Q"))
    if not sigma > 0:
        return Verification(False, float("nan"), "all decision matrices are zero")
    lmis, pos = _lmis(problem, method, X, systems, np.block)
    checks = [(f"LMI Ω at h-vertex {i}", -np.linalg.eigvalsh((F + F.T) / 2)[-1])
              for i, F in enumerate(lmis)]
    checks += [(f"positivity block {i}", np.linalg.eigvalsh((F + F.T) / 2)[0])
               for i, F in enumerate(pos)]
    label, worst = min(checks, key=lambda c: c[1])
    margin = float(worst / sigma)
    ok = margin >= margin_tol
    return Verification(ok, margin, f"worst: {label}, relative margin {margin:.3e} "
                        f"({'≥' if ok else '<'} {margin_tol:.0e})")


def certify(problem: ConsensusLMIProblem, solver: str = "CLARABEL", *, method: str = "rcc",
            margin: float = 1e-6, margin_tol: float = 1e-7, precheck: bool = True,
            solver_options: dict | None = None) -> Certificate:
    """Solve Theorem 1's LMIs (reconstructed) and verify the solution.

    Args:
        problem: the configuration.
        solver: cvxpy solver name (Clarabel recommended).
        method: ``"rcc"`` (reciprocally convex) or ``"jensen"`` (smaller, more conservative).
        margin: relative margin ε imposed in the SDP (Ω ⪯ −εσI, blocks ⪰ εσI, X ⪯ σI).
        margin_tol: relative margin the numpy verification must confirm (< margin).
        precheck: skip the SDP when :func:`rate_upper_bound` already rules α₁ out.
        solver_options: extra keyword arguments for ``cvxpy.Problem.solve``.

    Returns:
        A :class:`Certificate`; ``feasible`` only if the verification passed.

    """
    import cvxpy as cp  # deferred: importing cvxpy (and the JAX it pulls in) takes seconds

    if method not in ("rcc", "jensen"):
        raise ValueError(f"method: expected 'rcc' or 'jensen', got {method!r}")
    if precheck and problem.alpha1 >= (bound := rate_upper_bound(problem)):
        return Certificate(False, None, f"necessary condition violated: constant delays give "
                           f"decay rate {bound:.5g} <= alpha1 = {problem.alpha1:.5g}",
                           0.0, float("nan"))
    tr, inv, systems = _setup(problem)
    names = _names(problem, method)
    X = {k: cp.Variable((tr[_SPACE[k]].shape[0],) * 2, symmetric=not k.startswith("Q"))
         for k in names}
    lmis, pos = _lmis(problem, method, X, systems, cp.bmat)
    sigma = cp.Variable()
    bounds = {k: cp.Variable() for k in _weights(problem, names)}
    eye = {k: np.eye(v.shape[0]) for k, v in tr.items()}
    gram = {k: v.T @ v for k, v in inv.items()}
    cons = [(F + F.T) / 2 << -margin * sigma * np.eye(F.shape[0]) for F in lmis]
    cons += [(F + F.T) / 2 >> margin * sigma * np.eye(F.shape[0]) for F in pos]
    cons += [X[k] << sigma * eye[_SPACE[k]] for k in bounds]
    cons += [X[k] << bounds[k] * gram[_SPACE[k]] for k in bounds]
    cons += [X["P"] >> gram["s"]]
    w = _weights(problem, names)
    prob = cp.Problem(cp.Minimize(sum(w[k] * bounds[k] for k in bounds)), cons)
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():  # "may be inaccurate": reported in status instead
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=solver, **(solver_options or {}))
        status = str(prob.status)
    except cp.SolverError as exc:
        status = f"solver_error: {exc}"
    elapsed = time.perf_counter() - start
    if any(X[k].value is None for k in names) or "infeasible" in status:
        return Certificate(False, None, f"no certificate (solver: {status})", elapsed,
                           float("nan"))
    mats = {}
    for k in names:
        Y, Tc = X[k].value, tr[_SPACE[k]]
        mats[k] = Tc.T @ (Y if k.startswith("Q") else (Y + Y.T) / 2) @ Tc
    check = verify_solution(problem, mats, margin_tol, method)
    alpha2 = _alpha2(problem, mats) if check.passed else None
    text = "certified" if check.passed else "rejected by verification"
    return Certificate(check.passed, alpha2, f"{text}: {check.detail} (solver: {status})",
                       elapsed, check.margin, mats)


def certify_growth_reading(problem: ConsensusLMIProblem, **certify_kwargs) -> Certificate:
    """Theorem 1 with the printed sign: V(k+1) ≤ e^{+2α₁}V(k), a *growth* bound.

    The seed prints Ω₁₁ = CᵀPC "e^{α₁}" P … and ‖ξ‖ ≤ α₂ "e^{α₁k}" z with the minus signs lost.
    Read with +α₁ the LMI certifies only ‖ζ(k)‖ ≤ α₂ e^{+α₁k} z (errors may grow), which any
    stable or mildly unstable loop satisfies. For the paper's parameters this reading is
    feasible with α₂ ≈ 2.4 (paper: α₂ = 2), whereas the decay reading is infeasible for any
    gains (``rate_upper_bound``): evidence that the printed α₁ = 0.136 is a growth rate. The
    returned certificate is *not* a stability certificate.
    """
    flipped = replace(problem, alpha1=0.0)
    object.__setattr__(flipped, "alpha1", -float(problem.alpha1))  # bypasses α₁ ≥ 0 on purpose
    return certify(flipped, precheck=False, **certify_kwargs)


def _alpha2(problem: ConsensusLMIProblem, mats: dict) -> float:
    w = _weights(problem, mats)
    lam2 = sum(w[k] * np.linalg.eigvalsh(mats[k])[-1] for k in w)
    return float(np.sqrt(lam2 / np.linalg.eigvalsh(mats["P"])[0]))


def certified_radius(problem: ConsensusLMIProblem, certificate: Certificate) -> float:
    """Initial-error radius z within which the certificate covers the S_U-saturated loop.

    ‖π_i(k)‖ ≤ g α₂ z with g = max_i(k_p‖(L_P)_i‖ + k_v‖(L_V)_i‖) (cf. Corollary 1), and
    h_i ≥ min(1, ρ̲/‖π_i‖); so z ≤ ρ̲ / (h_lower g α₂) keeps every h_i(k) in [h_lower, 1].
    """
    if not certificate.feasible or certificate.alpha2 is None:
        return 0.0
    g = np.max(problem.k_p * np.linalg.norm(problem.L_p + problem.L_p0, axis=1)
               + problem.k_v * np.linalg.norm(problem.L_v + problem.L_v0, axis=1))
    return float(problem.rho_lower / (problem.h_lower * g * certificate.alpha2))


def max_certified_rate(problem: ConsensusLMIProblem, *, rel_tol: float = 0.02,
                       **certify_kwargs) -> tuple[float, Certificate]:
    """Largest α₁ the LMI certifies (bisection below :func:`rate_upper_bound`).

    Returns:
        (α₁*, certificate at α₁*); α₁* is NaN if even α₁ = 0 is not certified.

    """
    cert = certify(replace(problem, alpha1=0.0), **certify_kwargs)
    if not cert.feasible:
        return float("nan"), cert
    lo, hi = 0.0, rate_upper_bound(problem)
    stop = rel_tol * hi
    while hi - lo > stop:
        mid = 0.5 * (lo + hi)
        trial = certify(replace(problem, alpha1=mid), **certify_kwargs)
        lo, hi, cert = (mid, hi, trial) if trial.feasible else (lo, mid, cert)
    return lo, cert


@dataclass(frozen=True)
class GainSearch:
    """Result of :func:`search_gains`; ``candidates`` rows: (k_p, k_v, bound, rate)."""

    k_p: float | None
    k_v: float | None
    alpha1: float
    certificate: Certificate | None
    candidates: tuple


def search_gains(problem: ConsensusLMIProblem, k_p_grid=None, k_v_grid=None, *,
                     top: int = 3, **certify_kwargs) -> GainSearch:
    """Pick (k_p, k_v) maximising the certified rate on a grid (cross-check of Theorem 2).

    The LMI synthesis of Theorem 2 is :func:`auv_marl.baselines.lmi_synthesis.synthesize_gains`.
    Here every grid pair is ranked by :func:`rate_upper_bound` (cheap) and
    the ``top`` best are bisected with Theorem 1 (:func:`max_certified_rate`, which also
    receives the keyword arguments: ``rel_tol`` and :func:`certify`'s). The gains in
    ``problem`` are ignored.
    """
    kps = np.geomspace(1e-4, 1e-1, 7) if k_p_grid is None else np.asarray(k_p_grid, float)
    kvs = np.geomspace(1e-3, 1.0, 7) if k_v_grid is None else np.asarray(k_v_grid, float)
    ranked = sorted(((rate_upper_bound(replace(problem, k_p=float(a), k_v=float(b))), a, b)
                     for a in kps for b in kvs), reverse=True)
    rows, best = [], (float("nan"), None, None, None)
    for i, (bound, a, b) in enumerate(ranked):
        rate, cert = (float("nan"), None)
        if i < top and bound > 0:
            rate, cert = max_certified_rate(replace(problem, k_p=float(a), k_v=float(b)),
                                            **certify_kwargs)
            if cert.feasible and (best[1] is None or rate > best[0]):
                best = (rate, float(a), float(b), cert)
        rows.append((float(a), float(b), float(bound), rate))
    rate, a, b, cert = best
    return GainSearch(a, b, rate, cert, tuple(rows))


def certify_cached(problem: ConsensusLMIProblem, cache_dir: str | os.PathLike | None = None,
                   **certify_kwargs) -> Certificate:
    """:func:`certify` with a JSON cache keyed by a SHA-256 of problem and options.

    The default directory is ``$AUV_MARL_CACHE/lmi`` if that variable is set, else
    ``~/.cache/auv_marl/lmi``. Cached certificates are re-verified on load.
    """
    if cache_dir is None:
        root = os.environ.get("AUV_MARL_CACHE")
        cache_dir = Path(root) / "lmi" if root else Path.home() / ".cache" / "auv_marl" / "lmi"
    key_data = {"problem": problem.to_dict(), "options": certify_kwargs,
                "version": FORMULATION_VERSION}
    key = hashlib.sha256(json.dumps(key_data, sort_keys=True, default=str).encode()).hexdigest()
    path = Path(cache_dir) / f"{key}.json"
    if path.exists():
        d = json.loads(path.read_text())
        cert = Certificate(d["feasible"], d["alpha2"], d["status"], d["solve_time_s"],
                           float("nan") if d["margin"] is None else d["margin"],
                           {k: np.array(v) for k, v in d["matrices"].items()})
        tol = certify_kwargs.get("margin_tol", 1e-7)
        if not cert.feasible or verify_solution(problem, cert.matrices, tol).passed:
            return cert
    cert = certify(problem, **certify_kwargs)
    path.parent.mkdir(parents=True, exist_ok=True)
    margin = cert.min_eigenvalue_margin
    payload = {"key": key_data, "feasible": cert.feasible, "alpha2": cert.alpha2,
               "status": cert.status, "solve_time_s": cert.solve_time_s,
               "margin": margin if np.isfinite(margin) else None,
               "matrices": {k: v.tolist() for k, v in cert.matrices.items()}}
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps(payload, default=str))
    os.replace(tmp, path)
    return cert
