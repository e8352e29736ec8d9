"""CLF–CBF quadratic-program safety filter around any nominal policy ([LYAP-OPT], LYAP-OPT).

The talk's QP ("Stabilization and Safety using QPs"),

    min_{u, δ}  ½‖u − u_nom‖² + ½ κ δ²
    s.t.        L_f V + L_g V u + γ(V) ≤ δ               (relaxed CLF)
                L_f h_j + L_g h_j u + α(h_j) ≥ 0          (hard CBF, every j)
                |u| ≤ u_max                               (input bounds)

is solved per agent and per step with the nominal policy's input as ``u_nom`` (the talk writes
½‖u‖², the pointwise min-norm controller; a *filter* minimises the deviation from the nominal
instead — reconstruction). Supported vehicle model: ``kinematic_auv`` ([EMPC] eq. 1), whose
inputs are velocities, so every CBF has relative degree one and acts on the velocity input:
u = b = [u, v, w] (body frame), ṗ = R_z(ψ) b; the yaw rate r and the transmit decision of
the nominal action pass through unchanged. Other models raise ``ValueError`` at ``reset``
(their CBFs would have relative degree two and need a high-order CBF — not implemented).

Functions (all onboard information):

- CLF ``V = ½‖e‖²``, e = p − p_ref, ``V̇ = eᵀ(R b − v_ref)``, γ(V) = λ V. The reference is
  ``nominal.reference(view) -> (p_ref, v_ref)`` when the nominal provides it, else the view's
  desired position and velocity. The row is the sampled-data (discrete-time) decrease
  q(b) = (V_{k+1} − V_k)/dt = eᵀ(R b − v_ref) + ½ dt ‖R b − v_ref‖² (exact for one step of
  ṗ = R b at the heading of the step, reference moving at v_ref), linearised at
  b* = clip(Rᵀ(v_ref − e/dt)), the input that minimises q on the box (one-step deadbeat):
  q(b*) + ẽᵀR(b − b*) + λV ≤ δ with ẽ = e + dt(R b* − v_ref). q is convex, so this is a
  relaxation of q(b) + λV ≤ δ, exact at b*. The continuous-time row eᵀ(R b − v_ref) + λV ≤ δ
  (``discrete_clf=False``) is the tangent at b = 0; far from the goal its multiplier μ = κδ is
  ≈ 20–230 1/s, so w = −a·sign(e_z) once |e_z| exceeds a few cm and the heave input jumps
  between ±a every step (a period-2 cycle of amplitude a·dt about the goal depth; measured
  in B around ``go_to_goal``: 122 and 149 flips in 400 steps). With b* the z-component of the
  row is 0 for |e_z| ≤ a·dt and e_z ∓ a·dt (same sign as e_z) beyond, so the CLF never drives
  z across the goal depth: 0 flips.
- Obstacle CBFs ``h_j = sd_j(p) − d_o`` with the exact signed distance and unit gradient n_j of
  ``spec_core.obstacles`` (only obstacles closer than the sensing range),
  ``ḣ_j = n_jᵀ R b``, α(h) = α h.
- Vehicle CBFs ``h_k = ‖p − p̂_k‖ − d_v`` for neighbours heard on any channel (held message,
  position extrapolated by its velocity over its age), ``ḣ_k = n_kᵀ(R b − v̂_k)``; each vehicle
  takes full responsibility (the leader does not avoid).
- Robustness: each CBF row is tightened by ``robust_margin`` [m/s] (bounded disturbance C₀ of
  [EMPC] and neighbour-prediction error).

Discrete-time safety: obstacles and the ball around a neighbour are convex, so sd is convex
outside them and h(p + Δ) ≥ h(p) + ∇hᵀΔ; with the CBF row over one step of length dt,
h_{k+1} ≥ (1 − α dt) h_k, which stays ≥ 0 for α dt ≤ 1 (up to the yaw change within a step).

Infeasibility: when the hard QP is infeasible (the bounds cannot satisfy every CBF), the step
is re-solved with one shared CBF slack σ ≥ 0 penalised by ``slack_penalty`` (the least
violation the bounds allow). Every such step is counted (``infeasible_steps``) and logged in
``stats()["infeasible_events"]`` as ``(step, agent, σ)``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from auv_marl.baselines.policy import Policy, make_policy, register_policy, require_kinds
from auv_marl.baselines.qp import solve_projection_qp

SUPPORTED_KINDS = ("kinematic",)
"""Velocity inputs: the CBFs of positions then have relative degree one."""


@register_policy("clf_cbf")
class ClfCbfFilter:
    """CLF–CBF QP safety filter around a nominal policy (see module docstring).

    Args:
        nominal: Registered policy name or a Policy instance.
        nominal_params: Constructor parameters when ``nominal`` is a name.
        alpha: Class-K gain α [1/s] of the CBFs, α(h) = α h (α·dt ≤ 1).
        clf_rate: λ [1/s], γ(V) = λ V.
        clf_penalty: κ, weight of the CLF relaxation δ.
        use_clf: False drops the CLF row (pure CBF filter).
        obstacle_clearance: d_o [m]; None: scenario ``baseline.safe_distance``, else
            ``max(vehicle_radius, collision_radius)``.
        vehicle_clearance: d_v [m]; None: ``collision_radius`` + 0.2.
        robust_margin: Tightening of every CBF row [m/s].
        neighbor_range: Neighbours farther than this [m] are ignored.
        slack_penalty: ρ, weight of the CBF slack of the infeasibility fallback.
        warm_start: Pass each agent's previously active rows (matched by what they are:
            obstacle, neighbour, CLF) to the QP as a guessed face (see
            ``qp.solve_projection_qp``). The solution is the same; only the time changes:
            in B it cuts the correcting solves around ``formation_pd`` by about a quarter
            and slows the tail around ``go_to_goal``, whose faces change more often
            (docs/baselines/clf_cbf.md), hence off by default.
        discrete_clf: True (default): the CLF row is the tangent of the one-step decrease
            at the box-constrained deadbeat input (module docstring); False: the
            continuous-time row eᵀ(R b − v_ref) + λV ≤ δ, which makes the heave input
            chatter between its bounds around ``go_to_goal`` in B.

    """

    name = "clf_cbf"

    def __init__(self, nominal: str | Policy = "formation_pd", nominal_params: dict | None = None,
                 alpha: float = 1.0, clf_rate: float = 0.2, clf_penalty: float = 1.0,
                 use_clf: bool = True, obstacle_clearance: float | None = None,
                 vehicle_clearance: float | None = None, robust_margin: float = 0.1,
                 neighbor_range: float = 10.0, slack_penalty: float = 1e4,
                 warm_start: bool = False, discrete_clf: bool = True) -> None:
        if isinstance(nominal, str):
            nominal = make_policy(nominal, **(nominal_params or {}))
        elif nominal_params:
            raise ValueError("nominal_params: only with a nominal policy given by name")
        for label, value in (("alpha", alpha), ("clf_penalty", clf_penalty),
                             ("slack_penalty", slack_penalty)):
            if not value > 0:
                raise ValueError(f"{label}: expected > 0, got {value}")
        self.nominal = nominal
        self.alpha, self.clf_rate, self.clf_penalty = alpha, clf_rate, clf_penalty
        self.use_clf = use_clf
        self.obstacle_clearance, self.vehicle_clearance = obstacle_clearance, vehicle_clearance
        self.robust_margin, self.neighbor_range = robust_margin, neighbor_range
        self.slack_penalty = slack_penalty
        self.warm_start = warm_start
        self.discrete_clf = discrete_clf
        self._reset_counters()

    def _reset_counters(self) -> None:
        self._qp_times: list[float] = []
        self._qp_corrected: list[bool] = []  # per solve: some constraint active (nominal unsafe)
        self._solves = 0
        self._active_steps = 0
        self._infeasible: list[tuple[int, str, float]] = []
        self._max_correction = 0.0
        self._previous_active: dict[str, tuple] = {}  # agent -> keys of its last active rows

    # ------------------------------------------------------------------ protocol
    def reset(self, env: Any, seed: int | None) -> None:
        """Check the team is supported, bind the obstacle field, reset the nominal."""
        spec = env.spec_core
        require_kinds(spec, SUPPORTED_KINDS, "clf_cbf",
                      "velocity inputs; with force inputs the CBFs would have relative degree two")
        scenario = env.scenario
        self._d_obs = self.obstacle_clearance
        if self._d_obs is None:
            safe = scenario.baseline.clf_cbf.safe_distance
            self._d_obs = float(max(scenario.vehicle_radius, scenario.collision_radius)
                                if safe is None else safe)
        self._d_veh = (scenario.collision_radius + 0.2 if self.vehicle_clearance is None
                       else self.vehicle_clearance)
        self._obstacles = spec.obstacles
        self._sensing = scenario.sensing.range
        self._leader_vehicle = spec.leader_kind == "vehicle"
        self._limits = {n: g.input_limit for g in spec.groups for n in g.agent_names}
        self.nominal.reset(env, seed)
        self._reset_counters()

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Return the filtered nominal actions (velocity part replaced by the QP solution)."""
        actions = self.nominal.act(views)
        reference = getattr(self.nominal, "reference", None)
        out = {}
        for agent, view in views.items():
            action = np.array(actions[agent], dtype=np.float32)
            limit = self._limits[agent]
            b_nom = action[:3].astype(float) * limit[:3]
            p_ref, v_ref = (reference(view) if reference is not None
                            else (view.desired_position, view.desired_velocity))
            b = self.filter_velocity(view, b_nom, limit[:3], p_ref, v_ref)
            action[:3] = np.clip(b / limit[:3], -1.0, 1.0)
            out[agent] = action
        return out

    def stats(self) -> dict[str, Any]:
        """QP counters, timing, infeasibility events, and the nominal's stats."""
        times = np.asarray(self._qp_times) if self._qp_times else np.zeros(1)
        return {
            "qp_solves": self._solves,
            "qp_time_s": float(np.sum(self._qp_times)),
            "qp_time_median_us": float(np.median(times) * 1e6),
            "qp_time_p95_us": float(np.percentile(times, 95) * 1e6),
            "filter_active_steps": self._active_steps,
            "max_correction": self._max_correction,
            "infeasible_steps": len(self._infeasible),
            "infeasible_events": list(self._infeasible),
            "nominal": self.nominal.stats(),
        }

    # ------------------------------------------------------------------ QP
    def constraints(self, view: Any, p_ref: np.ndarray, v_ref: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, int, list[tuple]]:
        """Rows ``A x ≥ b`` over x = [b_u, b_v, b_w, δ].

        Returns (A, b, number of CBF rows, row keys): the key of a row says what it is,
        ``("obstacle", j)``, ``("vehicle", sender)`` or ``("clf",)``, so that rows can be
        matched across steps. The input bounds |b| ≤ limit are passed to the solver as
        bounds, not rows.
        """
        c, s = np.cos(view.heading), np.sin(view.heading)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # world ← body
        rows, rhs, keys = [], [], []
        p = view.position
        if self._obstacles.n_obstacles:
            sd, grad = self._obstacles.signed_distance_and_gradient(p[None, :])
            for j in np.flatnonzero(sd[0] < self._sensing):
                rows.append(np.append(grad[0][j] @ rot, 0.0))  # n_jᵀ R b ≥ −α h_j + margin
                rhs.append(-self.alpha * (sd[0][j] - self._d_obs) + self.robust_margin)
                keys.append(("obstacle", int(j)))
        for sender, p_k, v_k in self._neighbors(view):
            diff = p - p_k
            dist = float(np.linalg.norm(diff))
            if dist > self.neighbor_range or dist < 1e-9:
                continue
            n = diff / dist
            rows.append(np.append(n @ rot, 0.0))  # n_kᵀ(R b − v_k) ≥ −α h_k + margin
            rhs.append(float(n @ v_k) - self.alpha * (dist - self._d_veh) + self.robust_margin)
            keys.append(("vehicle", sender))
        n_cbf = len(rows)
        if self.use_clf:
            e = p - p_ref
            v = 0.5 * float(e @ e)
            if self.discrete_clf:  # tangent of the sampled-data decrease at b* (docstring)
                dt = view.dt
                limit = self._limits[view.agent][:3]
                b_star = np.clip((v_ref - e / dt) @ rot, -limit, limit)  # min of q on the box
                step = rot @ b_star - v_ref
                normal = (e + dt * step) @ rot  # ∇q(b*) = Rᵀ ẽ, ẽ = e + dt(R b* − v_ref)
                q_star = float(e @ step) + 0.5 * dt * float(step @ step)
                rows.append(np.append(-normal, 1.0))  # −ẽᵀR b + δ ≥ λV + q(b*) − ẽᵀR b*
                rhs.append(self.clf_rate * v + q_star - float(normal @ b_star))
            else:
                rows.append(np.append(-(e @ rot), 1.0))  # −eᵀR b + δ ≥ λV − eᵀ v_ref
                rhs.append(self.clf_rate * v - float(e @ v_ref))
            keys.append(("clf",))
        a = np.array(rows, float) if rows else np.zeros((0, 4))
        return a, np.array(rhs, float), n_cbf, keys

    def filter_velocity(self, view: Any, b_nom: np.ndarray, limit: np.ndarray,
                        p_ref: np.ndarray, v_ref: np.ndarray) -> np.ndarray:
        """Solve the CLF–CBF QP for one agent; returns the safe body velocity (3,)."""
        a, b, n_cbf, keys = self.constraints(view, p_ref, v_ref)
        x0 = np.append(np.clip(b_nom, -limit, limit), 0.0)
        weights = np.array([1.0, 1.0, 1.0, self.clf_penalty])
        upper = np.append(limit, np.inf)
        lower = -upper
        guess = self._guess(view.agent, keys) if self.warm_start else ()
        start = time.perf_counter()
        result = solve_projection_qp(x0, weights, a, b, lower, upper, warm_start=guess)
        self._qp_times.append(time.perf_counter() - start)
        if self.warm_start:
            self._previous_active[view.agent] = tuple(keys[j] for j in result.active
                                                      if j < len(keys))
        self._qp_corrected.append(bool(result.active) or not result.feasible)
        self._solves += 1
        x = result.x
        if not result.feasible:
            x = self._slack_fallback(a, b, n_cbf, x0, weights, lower, upper, view)
        correction = float(np.linalg.norm(x[:3] - x0[:3]))
        self._active_steps += int(any(i < n_cbf for i in result.active))
        self._max_correction = max(self._max_correction, correction)
        return x[:3]

    def _guess(self, agent: str, keys: list[tuple]) -> tuple[int, ...]:
        """Indices, in this step's QP, of the rows active in the agent's previous QP.

        Rows are matched by key. Bounds are left out of the guess: a saturated input can
        flip from one bound to the other between steps (measured in B: the heave input of
        the ``go_to_goal`` nominal with ``discrete_clf=False``), and a guess is only worth its
        check when it holds.
        """
        previous = self._previous_active.get(agent)
        if not previous:
            return ()
        index = {key: j for j, key in enumerate(keys)}
        return tuple(index[key] for key in previous if key in index)

    def _slack_fallback(self, a: np.ndarray, b: np.ndarray, n_cbf: int, x0: np.ndarray,
                        weights: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                        view: Any) -> np.ndarray:
        """Re-solve with a shared CBF slack σ ≥ 0 (weight ρ); log the event."""
        column = np.zeros((a.shape[0], 1))
        column[:n_cbf] = 1.0
        result = solve_projection_qp(np.append(x0, 0.0), np.append(weights, self.slack_penalty),
                                     np.hstack([a, column]), b, np.append(lower, 0.0),
                                     np.append(upper, np.inf))
        sigma = float(result.x[-1]) if result.feasible else float("nan")
        self._infeasible.append((int(view.step), view.agent, sigma))
        if not result.feasible:  # only the bounds are hard now: cannot happen; brake
            return np.zeros(4)
        return result.x[:4]

    def _neighbors(self, view: Any) -> list[tuple[int, np.ndarray, np.ndarray]]:
        """Freshest held (sender, position, velocity) per neighbour, extrapolated over its age."""
        best: dict[int, tuple[int, np.ndarray, np.ndarray]] = {}
        own_node = view.index + 1
        for messages in view.messages.values():
            for sender, payload, age, ok in zip(messages.senders, messages.payload,
                                                messages.age_steps, messages.valid):
                if not ok or sender == own_node or (sender == 0 and not self._leader_vehicle):
                    continue
                if sender not in best or age < best[sender][0]:
                    velocity = np.asarray(payload[5:8], float)
                    position = np.asarray(payload[:3], float) + velocity * age * view.dt
                    best[int(sender)] = (int(age), position, velocity)
        return [(sender, p, v) for sender, (_, p, v) in best.items()]
