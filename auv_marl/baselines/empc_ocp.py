"""The per-follower EMPC optimal-control problem (SPEC §1 eq. 14–25, 30–41), built once.

Decision variables (multiple shooting, N intervals of length T_p = T/N):
``w = [X_0 … X_N (4 each), U_0 … U_{N−1} (4 each), ξ, ξ_o]`` with ``X_k = η(t_k + k T_p)``, ξ ≥ 0
the tube slack and ξ_o ≥ 0 the safety slack (penalty 100 w_ξ; zero whenever the hard
obstacle/collision constraints are feasible; a failed-safe solve is still counted by the
policy if ξ_o > 1e-3).  Everything that changes between solves is a parameter (the vector ``p`` laid
out by :class:`OCPLayout`), so the NLP is built and expanded once and re-solved with
primal–dual warm starts.

Cost (eq. 14–16, discretised with the rectangle rule; k = 1 … N):
  Σ_k [ w_p ‖p_k − p^d_k‖² + w_ψ (1 − cos(ψ_k − ψ^d))                      (‖p^e‖²_P)
        + w_q Σ_j a_j ‖p_k − p̂_{j,k} − d_ij‖²                              (‖p_ij‖²_Q)
        + w_r Σ_o a_o max(0, m_o − c_o(p_k))² ]                              (obstacle term)
  + Σ_k [ w_s ‖U_k − u^d_k‖² + w_du ‖U_k − U_{k−1}‖² ]                       (‖u^e‖²_S)
  + w_z (‖p_N − p^d_N‖² + Σ_j a_j ‖p_N − p̂_{j,N} − d_ij‖²) + w_ξ (ξ + ξ²)  (g_i, Z).
Reconstruction: the printed obstacle term ‖p_io‖²_R would *reward* closeness to an obstacle;
we read it as a repulsive penalty active within margin m_o of the constraint boundary.
The input-rate term w_du (our addition) is the "no speed jump" objective of contribution (2).

Constraints (g):
  (18) X_0 = η(t_k);  (19) X_{k+1} = RK4(X_k, U_k) with the plant's own model function
  (``casadi_ns``);  (20) |u|, |v|, |w| ≤ a, |r| ≤ r̄ (variable bounds);
  (21)+(22) ‖p_k − p^d_k‖² ≤ (b_k + ξ)², b_k = T ε / (k T_p) — the shrinking tube, whose last
  value b_N = ε is the terminal set Ω_ε (eq. 42).  Reconstruction: the paper assumes (21)–(22)
  feasible from t_0; with the formation-generation errors of both scenarios they are not,
  so a single slack ξ ≥ 0 with an exact L1 penalty makes the tube soft (ξ = 0 whenever the
  hard version is feasible and w_ξ is large enough);
  (23)/(35) a_c (‖p_k − p̂_{i,k}‖² − b_c²) ≤ 0 — compatibility with the own assumed trajectory;
  (24)/(39) a_j (‖p_k − p̂_{j,k}‖² − (R_o + φ_ij)²) ≥ 0 — collision against the neighbours'
  *assumed* (last received) trajectories, squared to be smooth;
  (25)/(41) a_o c_o(p_k) ≥ 0 — obstacles (``obstacle_constraints``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from auv_marl.baselines.casadi_ns import casadi_model_rhs, rk4_step
from auv_marl.baselines.obstacle_constraints import ObstacleSlots, obstacle_values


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
            "nb_active": (max(self.n_neighbors, 1),),
            "p_own": (3, n1), "compat": (1,), "compat_active": (1,),
            "obstacles": (self.slots.param_size,),
        }

    @property
    def n_params(self) -> int:
        """Length of the parameter vector."""
        return int(sum(np.prod(s) for s in self.blocks().values()))

    def pack(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """Flatten named blocks into the parameter vector (Fortran order, as CasADi reshapes)."""
        parts = []
        for name, shape in self.blocks().items():
            value = np.asarray(values[name], dtype=float)
            if value.shape != shape:
                raise ValueError(f"OCP parameter {name!r}: shape {value.shape}, expected {shape}")
            parts.append(value.reshape(-1, order="F"))
        return np.concatenate(parts)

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

    Args:
        model: The nominal vehicle model (``kinematic_auv``).
        params: Its nominal parameters.
        layout: Sizes and parameter layout.
        limits: (4,) input bounds ``[a, a, a, r̄]``.
        safe: R_o [m].
        weights: Cost weights.
        solver: ``"ipopt"`` (default; see docs/baselines/empc.md for the choice).
        max_iter: IPOPT iteration cap per solve.

    """

    def __init__(self, model: Any, params: Any, layout: OCPLayout, limits: np.ndarray,
                 safe: float, weights: OCPWeights = OCPWeights(), solver: str = "ipopt",
                 max_iter: int = 100) -> None:
        self.layout, self.limits = layout, np.asarray(limits)
        self.safe, self.weights = safe, weights
        n, nx, nu = layout.n, layout.nx, layout.nu
        rhs = casadi_model_rhs(model, params)
        xs = ca.SX.sym("X", nx, n + 1)
        us = ca.SX.sym("U", nu, n)
        xi = ca.SX.sym("xi")
        xo = ca.SX.sym("xo")  # obstacle/collision slack (exact L1 penalty, see docstring)
        p = ca.SX.sym("p", layout.n_params)
        b = layout.unpack_symbols(p)
        w = weights
        zero_w = ca.DM.zeros(model.disturbance_dim, 1)
        cost = 0
        g, lbg, ubg = [], [], []

        def add(expr: Any, lo: float, hi: float) -> None:
            g.append(expr)
            lbg.append(lo)
            ubg.append(hi)

        add(xs[:, 0] - b["x0"], 0.0, 0.0)  # eq. (18)
        n_nb = max(layout.n_neighbors, 1)
        for k in range(n):
            x_next = rk4_step(rhs, xs[:, k], us[:, k], zero_w, layout.dt)  # eq. (19)
            add(xs[:, k + 1] - x_next, 0.0, 0.0)
        for k in range(1, n + 1):
            pk = xs[:3, k]
            err = pk - b["p_des"][:, k]
            heading = 1 - ca.cos(xs[3, k] - b["psi_des"])
            stage = w.position * ca.dot(err, err) + w.heading * heading
            form = 0
            for j in range(n_nb):
                pj = b["p_nb"][:, j * (n + 1) + k]
                rel = pk - pj - b["d_nb"][:, j]
                form = form + b["nb_form"][j] * ca.dot(rel, rel)
                dist2 = ca.dot(pk - pj, pk - pj)
                add(b["nb_active"][j] * (dist2 - b["nb_margin"][j] ** 2) + xo, 0.0, ca.inf)  # (39)
            stage = stage + w.formation * form
            for act, value in obstacle_values(pk, b["obstacles"], layout.slots, safe):
                add(act * value + xo, 0.0, ca.inf)  # eq. (41)
                cost = cost + w.obstacle * act * ca.fmax(0, w.obstacle_margin - value) ** 2
            dev = pk - b["p_own"][:, k]
            add(b["compat_active"] * (ca.dot(dev, dev) - b["compat"] ** 2), -ca.inf, 0.0)  # (35)
            add(ca.dot(err, err) - (b["tube"][k - 1] + xi) ** 2, -ca.inf, 0.0)  # (21), (22)
            cost = cost + stage * layout.dt
            if k == n:
                cost = cost + w.terminal * (ca.dot(err, err) + form)
        for k in range(n):
            du = us[:, k] - (b["u_prev"] if k == 0 else us[:, k - 1])
            ue = us[:, k] - b["u_des"][:, k]
            cost = cost + layout.dt * (w.input * ca.dot(ue, ue) + w.input_rate * ca.dot(du, du))
        cost = cost + w.slack * (xi + xi**2) + 1e2 * w.slack * (xo + xo**2)
        self._w = ca.veccat(xs, us, xi, xo)
        nlp = {"x": self._w, "p": p, "f": cost, "g": ca.vertcat(*g)}
        self.lbg = np.concatenate([np.full(int(ca.vertcat(e).numel()), lo)
                                   for e, lo in zip(g, lbg)])
        self.ubg = np.concatenate([np.full(int(ca.vertcat(e).numel()), hi)
                                   for e, hi in zip(g, ubg)])
        big = 1e3
        lbx = np.concatenate([np.full(nx * (n + 1), -big), np.tile(-self.limits, n), [0.0, 0.0]])
        ubx = np.concatenate([np.full(nx * (n + 1), big), np.tile(self.limits, n), [big, big]])
        lbx[: nx * (n + 1)] = -ca.inf
        ubx[: nx * (n + 1)] = ca.inf
        self.lbx, self.ubx = lbx, ubx
        opts = {
            "expand": True, "print_time": False, "error_on_fail": False,
            "ipopt": {"print_level": 0, "sb": "yes", "max_iter": max_iter, "tol": 1e-6,
                      "acceptable_tol": 1e-4, "acceptable_iter": 5,
                      "warm_start_init_point": "yes", "warm_start_bound_push": 1e-6,
                      "warm_start_mult_bound_push": 1e-6, "mu_init": 1e-3},
        }
        self.solver = ca.nlpsol("empc_follower", solver, nlp, opts)
        self.n_w = int(self._w.numel())
        self._lam_x = np.zeros(self.n_w)
        self._lam_g = np.zeros(self.lbg.size)

    def split(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Decision vector → (X (N+1, 4), U (N, 4), ξ)."""
        n, nx, nu = self.layout.n, self.layout.nx, self.layout.nu
        xs = w[: nx * (n + 1)].reshape(n + 1, nx)
        us = w[nx * (n + 1): nx * (n + 1) + nu * n].reshape(n, nu)
        return xs, us, float(w[-2])

    def join(self, xs: np.ndarray, us: np.ndarray, xi: float = 0.0) -> np.ndarray:
        """(X, U, ξ) → decision vector (the warm-start guess)."""
        return np.concatenate([np.asarray(xs).ravel(), np.asarray(us).ravel(), [xi, 0.0]])

    def solve(self, params: np.ndarray, guess: np.ndarray,
              warm_duals: bool = True) -> tuple[bool, np.ndarray, dict]:
        """Solve from ``guess``; returns (success, w*, info with ``status``, ``iterations``)."""
        args = {"x0": guess, "p": params, "lbx": self.lbx, "ubx": self.ubx,
                "lbg": self.lbg, "ubg": self.ubg}
        if warm_duals:
            args["lam_x0"] = self._lam_x
            args["lam_g0"] = self._lam_g
        sol = self.solver(**args)
        st = self.solver.stats()
        status = st.get("return_status")
        ok = bool(st.get("success", False)) or status == "Solved_To_Acceptable_Level"
        w = np.asarray(sol["x"]).ravel()
        if ok and np.all(np.isfinite(w)):
            self._lam_x = np.asarray(sol["lam_x"]).ravel()
            self._lam_g = np.asarray(sol["lam_g"]).ravel()
        else:
            ok = False
            self._lam_x = np.zeros(self.n_w)
            self._lam_g = np.zeros(self.lbg.size)
        return ok, w, {"status": st.get("return_status", ""),
                       "iterations": int(st.get("iter_count", -1))}
