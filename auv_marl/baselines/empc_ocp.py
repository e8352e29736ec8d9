"""The per-follower EMPC optimal-control problem ([EMPC] eq. 14–25, 30–41), built once.

Stage-ordered multiple shooting (N intervals of length T_p = T/N), laid out for fatrop's
Riccati-based interior-point method (and equally usable by IPOPT):

  w = [x_0, v_0, x_1, v_1, …, x_{N−1}, v_{N−1}, x_N, v_N],   x_k = η_k (4)
  v_0 = U_0,  v_k = [U_k (4), ξ_k] (0 < k < N),  v_N = [ξ_N]   (ξ_k: stage k's tube slack)

Constraint rows, per stage, dynamics first: the gap x_{k+1} − RK4(x_k, U_k) = 0, then the
stage-k path constraints, then the next stage; the initial condition x_0 = η(t_k) is the
path constraint of stage 0.  Every cost term and constraint depends on one stage only, so
the constraint Jacobian and the Lagrangian Hessian have fatrop's block structure (declared
with ``structure_detection='manual'``).  Slacks are per stage: a single global slack would
couple every stage and break that structure.  Everything that changes between solves is a
parameter (the vector ``p`` laid out by :class:`OCPLayout`), so the NLP is built once and
re-solved with warm starts.  The objective is divided by w_ξ (fatrop has no automatic
scaling).

Cost (eq. 14–16, discretised with the rectangle rule; k = 1 … N):
  Σ_k [ w_p ‖p_k − p^d_k‖² + w_ψ (1 − cos(ψ_k − ψ^d))                      (‖p^e‖²_P)
        + w_q Σ_j a_j ‖p_k − p̂_{j,k} − d_ij‖²                              (‖p_ij‖²_Q)
        + w_r Σ_o a_o max(0, m_o − c_o(p_k))² ] T_p                          (obstacle term)
  + Σ_{k<N} w_s ‖U_k − u^d_k‖² T_p + w_du ‖U_0 − u_prev‖² T_p               (‖u^e‖²_S)
  + w_z (‖p_N − p^d_N‖² + Σ_j a_j ‖p_N − p̂_{j,N} − d_ij‖²)                   (g_i, Z)
  + Σ_k w_ξ (ξ_k + ξ_k²)                                                      (tube slacks)
  + Σ_{k<N} w_e k_c atan(1.5 ‖U_k‖² / k_c) T_p       (economic term of [LYAP-OPT], off: w_e = 0).
Reconstruction: the printed obstacle term ‖p_io‖²_R would *reward* closeness to an obstacle;
we read it as a repulsive penalty active within margin m_o of the constraint boundary.
The input-rate term w_du (our addition) is the "no speed jump" objective of contribution (2)
at the sampling instants: the jump from the applied input u_prev (an intra-plan rate term
U_k − U_{k−1} would couple stages).

Constraints (g):
  (18) x_0 = η(t_k);  (19) η_{k+1} = RK4(η_k, U_k) with the plant's own model function
  (``casadi_ns``);  (20) |u|, |v|, |w| ≤ a, |r| ≤ r̄ (variable bounds);
  (21)+(22) ‖p_k − p^d_k‖² ≤ (b_k + ξ_k)², b_k = T ε / (k T_p) — the shrinking tube, whose last
  value b_N = ε is the terminal set Ω_ε (eq. 42).  Reconstruction: the paper assumes (21)–(22)
  feasible from t_0; with the formation-generation errors of both scenarios they are not,
  so per-stage slacks ξ_k ≥ 0 with an exact L1 penalty make the tube soft (ξ_k = 0 whenever
  the hard version is feasible and w_ξ is large enough);
  (23)/(35) ‖p_k − p̂_{i,k}‖² ≤ b_c² — compatibility with the own assumed trajectory;
  (24)/(39) ‖p_k − p̂_{j,k}‖² ≥ (R_o + φ_ij)² — collision against the neighbours' *assumed*
  (last received) trajectories, squared to be smooth;
  (25)/(41) c_o(p_k) ≥ 0 — obstacles (``obstacle_constraints``).
  Collision and obstacle constraints are hard: an infeasible instance is a failed solve,
  handled by the policy's fallback.  A switched-off constraint (no own plan yet, unused
  neighbour slot) is given a far-away parameter rather than a degenerate ``0 ≥ 0`` row.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from auv_marl.baselines.casadi_ns import BufferedFunction, casadi_model_rhs, rk4_step
from auv_marl.baselines.obstacle_constraints import ObstacleSlots, obstacle_values

SOLVERS = ("fatrop", "ipopt")
"""NLP solvers the OCP can be built for (fatrop is the default, docs/baselines/empc.md)."""

WARM_MU_INIT = 1e-5
"""fatrop's initial barrier parameter for a guess that satisfies every inequality row: such a
guess (the shifted previous solution) is taken to be near-optimal (docs/baselines/empc.md)."""

INFEASIBLE_START_MU_INIT = 1e-3
"""fatrop's initial barrier parameter for a guess that violates an inequality row (a collision,
obstacle, compatibility or tube constraint): not near-optimal, so the interior-point method
starts from a larger barrier, as IPOPT's ``mu_init`` here (docs/baselines/empc.md, "Solver")."""

START_VIOLATION_TOL = 1e-6
"""A guess counts as violating an inequality row beyond this (constraint units: m², log G);
below it, round-off (the tube slacks of a guess are set to make its rows exactly active)."""


@dataclass(frozen=True)
class OCPWeights:
    """Cost weights (P, Q, R, S, Z of eq. 15–16 as scalar multiples of I; Table 1 is lost)."""

    position: float = 10.0  # w_p
    heading: float = 2.0  # w_ψ
    formation: float = 1.0  # w_q
    obstacle: float = 50.0  # w_r
    obstacle_margin: float = 0.5  # m_o (in units of log G)
    input: float = 0.5  # w_s
    input_rate: float = 2.0  # w_du
    terminal: float = 20.0  # w_z
    slack: float = 1e3  # w_ξ
    energy: float = 0.0  # w_e of the economic term w_e·l_e(U), l_e = k_c atan(1.5‖U‖²/k_c)
    energy_kc: float = 1.0  # k_c of l_e ([LYAP-OPT], "economic MPC")


@dataclass(frozen=True)
class OCPLayout:
    """Sizes and the parameter-vector layout of one follower's OCP."""

    n: int  # N, intervals
    dt: float  # T_p [s]
    n_neighbors: int  # vehicles with assumed trajectories (leader + other followers)
    slots: ObstacleSlots = field(default_factory=ObstacleSlots)
    nx: int = 4
    nu: int = 4

    def blocks(self) -> dict[str, tuple[int, ...]]:
        """Parameter blocks name → shape (column-major flattening, CasADi convention)."""
        n1 = self.n + 1
        return {
            "x0": (self.nx,), "p_des": (3, n1), "psi_des": (1,), "u_des": (self.nu, self.n),
            "u_prev": (self.nu,), "tube": (self.n,),
            "p_nb": (3, n1 * max(self.n_neighbors, 1)), "d_nb": (3, max(self.n_neighbors, 1)),
            "nb_form": (max(self.n_neighbors, 1),), "nb_margin": (max(self.n_neighbors, 1),),
            "p_own": (3, n1), "compat": (1,),
            "obstacles": (self.slots.param_size,),
        }

    @cached_property
    def spans(self) -> dict[str, tuple[int, int, tuple[int, ...]]]:
        """Parameter blocks name → (start, stop, shape) in the parameter vector."""
        out, i = {}, 0
        for name, shape in self.blocks().items():
            size = int(np.prod(shape))
            out[name] = (i, i + size, shape)
            i += size
        return out

    @cached_property
    def n_params(self) -> int:
        """Length of the parameter vector."""
        return int(sum(np.prod(s) for s in self.blocks().values()))

    def pack(self, values: dict[str, np.ndarray], out: np.ndarray | None = None) -> np.ndarray:
        """Flatten named blocks into the parameter vector (Fortran order, as CasADi reshapes).

        ``out``: an (n_params,) array to fill in place (returned); a new one if omitted.
        """
        out = np.empty(self.n_params) if out is None else out
        for name, (start, stop, shape) in self.spans.items():
            value = np.asarray(values[name], dtype=float)
            if value.shape != shape:
                raise ValueError(f"OCP parameter {name!r}: shape {value.shape}, expected {shape}")
            if len(shape) == 2:  # column-major: the block's columns one after the other
                out[start:stop].reshape(shape[1], shape[0])[...] = value.T
            else:
                out[start:stop] = value
        return out

    def unpack_symbols(self, p: Any) -> dict[str, Any]:
        """Slice the symbolic parameter vector into named (reshaped) blocks."""
        out, i = {}, 0
        for name, shape in self.blocks().items():
            size = int(np.prod(shape))
            block = p[i:i + size]
            out[name] = ca.reshape(block, shape[0], shape[1]) if len(shape) == 2 else block
            i += size
        return out


class FollowerOCP:
    """One follower's NLP, built once and re-solved with warm starts (see module docstring).

    With fatrop, two instances of the same NLP (same tolerance and iteration cap) differ only in
    the initial barrier parameter: ``WARM_MU_INIT`` for a guess that satisfies every inequality
    row, ``INFEASIBLE_START_MU_INIT`` for one that does not (:meth:`solve`); IPOPT on the same
    NLP is fatrop's backup.

    Args:
        model: The nominal vehicle model (``kinematic_auv``).
        params: Its nominal parameters.
        layout: Sizes and parameter layout.
        limits: (4,) input bounds ``[a, a, a, r̄]``.
        safe: R_o [m].
        weights: Cost weights.
        solver: ``"fatrop"`` (default) or ``"ipopt"``; see docs/baselines/empc.md.
        max_iter: Iteration cap per solve.
        jit: Compile the NLP functions with the system C compiler (CasADi ``jit``).
        tol: Convergence tolerance on the scaled problem (``None``: 1e-4 for fatrop, the
            real-time setting of docs/baselines/empc.md; 1e-6 for IPOPT).

    """

    def __init__(self, model: Any, params: Any, layout: OCPLayout, limits: np.ndarray,
                 safe: float, weights: OCPWeights = OCPWeights(), solver: str = "fatrop",
                 max_iter: int = 100, jit: bool = False, tol: float | None = None) -> None:
        if solver not in SOLVERS:
            raise ValueError(f"FollowerOCP: solver {solver!r} unknown, expected one of {SOLVERS}")
        if solver == "fatrop" and not ca.has_nlpsol("fatrop"):
            raise ValueError("FollowerOCP: this CasADi build has no fatrop; use solver='ipopt'")
        self.layout, self.limits = layout, np.asarray(limits, dtype=float)
        self.safe, self.weights, self.solver_name = safe, weights, solver
        n, nx, nu = layout.n, layout.nx, layout.nu
        rhs = casadi_model_rhs(model, params)
        zero_w = ca.DM.zeros(model.disturbance_dim, 1)
        p = ca.SX.sym("p", layout.n_params)
        b = layout.unpack_symbols(p)
        w = weights
        xs = [ca.SX.sym(f"x{k}", nx) for k in range(n + 1)]
        # Stage controls: v_0 = U_0, v_k = [U_k, ξ_k] (0 < k < N), v_N = [ξ_N].
        vs = [ca.SX.sym("v0", nu)] + [ca.SX.sym(f"v{k}", nu + 1) for k in range(1, n)]
        vs.append(ca.SX.sym(f"v{n}", 1))
        n_nb = max(layout.n_neighbors, 1)
        inf = np.inf
        cost = 0
        g, lbg, ubg, ng, lbx, ubx = [], [], [], [], [], []
        for k in range(n + 1):
            x, v = xs[k], vs[k]
            path: list = []  # (expression, lower, upper) of this stage
            if k < n:
                uk = v[:nu]
                ue = uk - b["u_des"][:, k]
                cost = cost + layout.dt * w.input * ca.dot(ue, ue)
                if w.energy > 0:  # economic MPC: a bounded, saturating energy price
                    cost = cost + layout.dt * w.energy * w.energy_kc * ca.atan(
                        1.5 * ca.dot(uk, uk) / w.energy_kc)
                if k == 0:
                    du = uk - b["u_prev"]
                    cost = cost + layout.dt * w.input_rate * ca.dot(du, du)
                    path.append((x - b["x0"], 0.0, 0.0))  # eq. (18)
                # eq. (19), dynamics first: x_{k+1} − RK4(x_k, U_k) = 0.
                g.append(xs[k + 1] - rk4_step(rhs, x, uk, zero_w, layout.dt))
                lbg.append(np.zeros(nx))
                ubg.append(np.zeros(nx))
            if k > 0:
                xi = v[-1]
                pk = x[:3]
                err = pk - b["p_des"][:, k]
                heading = 1 - ca.cos(x[3] - b["psi_des"])
                stage = w.position * ca.dot(err, err) + w.heading * heading
                form = 0
                for j in range(n_nb):
                    pj = b["p_nb"][:, j * (n + 1) + k]
                    rel = pk - pj - b["d_nb"][:, j]
                    form = form + b["nb_form"][j] * ca.dot(rel, rel)
                    dist2 = ca.dot(pk - pj, pk - pj)
                    path.append((dist2 - b["nb_margin"][j] ** 2, 0.0, inf))  # eq. (39)
                stage = stage + w.formation * form
                for act, value in obstacle_values(pk, b["obstacles"], layout.slots, safe):
                    path.append((value, 0.0, inf))  # eq. (41)
                    stage = stage + w.obstacle * act * ca.fmax(0, w.obstacle_margin - value) ** 2
                dev = pk - b["p_own"][:, k]
                path.append((ca.dot(dev, dev) - b["compat"] ** 2, -inf, 0.0))  # eq. (35)
                path.append((ca.dot(err, err) - (b["tube"][k - 1] + xi) ** 2,
                             -inf, 0.0))  # eq. (21), (22)
                cost = cost + stage * layout.dt + w.slack * (xi + xi**2)
                if k == n:
                    cost = cost + w.terminal * (ca.dot(err, err) + form)
            for expr, lo, hi in path:
                g.append(expr)
                lbg.append(np.full(int(expr.numel()), lo))
                ubg.append(np.full(int(expr.numel()), hi))
            ng.append(int(sum(int(e[0].numel()) for e in path)))
            lo_v, hi_v = np.zeros(int(v.numel())), np.full(int(v.numel()), inf)
            if k < n:
                lo_v[:nu], hi_v[:nu] = -self.limits, self.limits
            lbx += [np.full(nx, -inf), lo_v]
            ubx += [np.full(nx, inf), hi_v]
        self._w = ca.vertcat(*[e for pair in zip(xs, vs) for e in pair])
        self.lbx, self.ubx = np.concatenate(lbx), np.concatenate(ubx)
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        # Objective scaling (what IPOPT's gradient-based scaling would do; fatrop has none):
        # divide by w_ξ so the slack penalty's gradient at ξ = 0 is 1.
        self.cost_scale = 1.0 / w.slack
        nlp = {"x": self._w, "p": p, "f": self.cost_scale * cost, "g": ca.vertcat(*g)}
        self._sizes = [int(v.numel()) for v in vs]
        self._offsets = np.cumsum([0] + [nx + s for s in self._sizes])
        base: dict[str, Any] = {"expand": True, "print_time": False, "error_on_fail": False}
        opts = dict(base)
        if jit:
            opts.update(jit=True, compiler="shell", jit_options={"flags": ["-O1"]})
        ipopt = {"print_level": 0, "sb": "yes", "max_iter": max_iter,
                 "tol": 1e-6 if tol is None or solver == "fatrop" else tol,
                 "acceptable_tol": 1e-4, "acceptable_iter": 5, "warm_start_init_point": "yes",
                 "warm_start_bound_push": 1e-6, "warm_start_mult_bound_push": 1e-6,
                 "mu_init": 1e-3}
        def fatrop_opts(mu_init: float) -> dict:
            return {"structure_detection": "manual", "N": n, "nx": [nx] * (n + 1),
                    "nu": self._sizes, "ng": ng,
                    "fatrop": {"print_level": 0, "max_iter": max_iter, "tol": tol,
                               "mu_init": mu_init}}

        if solver == "fatrop":
            tol = 1e-4 if tol is None else tol
            opts.update(fatrop_opts(WARM_MU_INIT))
        else:
            opts["ipopt"] = ipopt
        self.solver = ca.nlpsol("empc_follower", solver, nlp, opts)
        self.n_w = int(self._w.numel())
        self._buffers = {"warm": self._buffered(self.solver)}
        if solver != "ipopt":
            # A guess that violates an inequality row: the same NLP, options and tolerance,
            # with the larger initial barrier (module constants).  Built now so that no episode
            # pays for it; never compiled, whatever ``jit`` says (a minority of solves use it).
            self._buffers["infeasible"] = self._buffered(ca.nlpsol(
                "empc_follower_infeasible_start", solver, nlp,
                {**base, **fatrop_opts(INFEASIBLE_START_MU_INIT)}))
            # fatrop's backup: IPOPT on the same NLP, built now so that no episode pays for
            # it (rarely used, so never compiled, whatever ``jit`` says).
            backup = ca.nlpsol("empc_follower_backup", "ipopt", nlp, {**base, "ipopt": ipopt})
            self._buffers["backup"] = self._buffered(backup)
        # The largest inequality-row violation of a guess, as one function of (w, p):
        # lb − g over the rows with a finite lower bound, g − ub over those with a finite
        # upper one (equality rows excluded), and 0.
        gx = nlp["g"]
        ineq = self.lbg < self.ubg
        excess = [self.lbg[i] - gx[i] for i in np.flatnonzero(ineq & np.isfinite(self.lbg))]
        excess += [gx[i] - self.ubg[i] for i in np.flatnonzero(ineq & np.isfinite(self.ubg))]
        self._violation = BufferedFunction(ca.Function(
            "empc_follower_violation", [self._w, p], [ca.mmax(ca.vertcat(0, *excess))]))
        starts = self._offsets[:-1]
        # Positions of X (N+1, nx), U (N, nu) and the slacks ξ_1..ξ_N in w.
        self._x_idx = starts[:, None] + np.arange(nx)
        self._u_idx = starts[:n, None] + nx + np.arange(nu)
        self._xi_idx = starts[1:] + nx + np.array(self._sizes[1:]) - 1

    def _buffered(self, solver: ca.Function) -> BufferedFunction:
        """``solver`` on preallocated arrays, with the fixed bounds written once."""
        buffered = BufferedFunction(solver)
        for i, bound in zip((2, 3, 4, 5), (self.lbx, self.ubx, self.lbg, self.ubg)):
            buffered.inputs[i][:] = bound
        return buffered

    def split(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Decision vector → (X (N+1, 4), U (N, 4))."""
        return w[self._x_idx], w[self._u_idx]

    def join(self, xs: np.ndarray, us: np.ndarray, tube_slack: np.ndarray | None = None
             ) -> np.ndarray:
        """(X (N+1, 4), U (N, 4)) → decision vector (the warm-start guess).

        ``tube_slack`` (N,): ξ_1 … ξ_N of the guess (zero if omitted); pass
        ``max(0, ‖p_k − p^d_k‖ − b_k)`` so that the guess satisfies the soft tube.
        """
        w = np.empty(self.n_w)
        w[self._x_idx] = xs
        w[self._u_idx] = us
        w[self._xi_idx] = 0.0 if tube_slack is None else tube_slack
        return w

    def start_violation(self, params: np.ndarray, guess: np.ndarray) -> float:
        """The largest violation of an inequality row (eq. 21–25, 35, 39, 41) by ``guess``.

        Equality rows (initial condition, dynamics) are not counted: an interior-point method
        takes their residual in its stride; bounds neither (the solver projects the guess
        into them).  0 if the guess satisfies every inequality row.
        """
        fn = self._violation
        fn.inputs[0][:], fn.inputs[1][:] = guess, params
        return float(fn.evaluate()[0][0])

    def solve(self, params: np.ndarray, guess: np.ndarray, duals: tuple | None = None,
              backup: bool = False) -> tuple[bool, np.ndarray, dict]:
        """Solve from ``guess``; returns (success, w*, info).

        ``backup``: solve with IPOPT instead (the same NLP; for fatrop's rare failures on
        hard, nearly infeasible instances, where IPOPT's restoration phase is more robust).

        fatrop starts from a small barrier parameter (``WARM_MU_INIT``) when the guess
        satisfies every inequality row, else from ``INFEASIBLE_START_MU_INIT`` (the same NLP
        and tolerance: docs/baselines/empc.md, "Solver").

        ``info``: ``status``, ``iterations``, ``cost`` (unscaled objective),
        ``infeasible_start`` (whether the guess violated an inequality row, fatrop only) and
        ``duals`` (the multipliers, to pass back as ``duals`` for the next solve of the same
        follower: IPOPT then starts from them; fatrop takes a primal guess only and
        initialises its multipliers itself).  The solver runs on preallocated numpy buffers
        (``casadi_ns.BufferedFunction``; the fixed bounds written once): no ``DM``
        conversion per call.
        """
        infeasible = False
        if self.solver_name == "ipopt":
            buffered = self._buffers["warm"]
        elif backup:
            buffered = self._buffers["backup"]
        else:
            infeasible = self.start_violation(params, guess) > START_VIOLATION_TOL
            buffered = self._buffers["infeasible" if infeasible else "warm"]
        x0, p, lam_x0, lam_g0 = (buffered.inputs[i] for i in (0, 1, 6, 7))
        x0[:], p[:] = guess, params
        if duals is None:
            lam_x0[:], lam_g0[:] = 0.0, 0.0
        else:
            lam_x0[:], lam_g0[:] = duals
        x, cost, _, lam_x, lam_g, _ = buffered.evaluate()
        st = buffered.stats()
        status = str(st.get("return_status", ""))
        ok = bool(st.get("success", False)) or status == "Solved_To_Acceptable_Level"
        w = x.copy()
        ok = ok and bool(np.all(np.isfinite(w)))
        return ok, w, {"status": status, "iterations": int(st.get("iter_count", -1)),
                       "cost": float(cost[0]) / self.cost_scale, "infeasible_start": infeasible,
                       "duals": (lam_x.copy(), lam_g.copy()) if ok else None}
