"""Event-triggered MPC (EMPC) and time-triggered MPC for kinematic AUVs ([EMPC], Algorithm 1).

Per follower, one :class:`~auv_marl.baselines.empc_ocp.FollowerOCP` (built once at the first
``reset``, cached by its structure and shared by the followers and by ``mpc``) is re-solved
with warm starts when the follower's trigger fires and its tracking error is outside the
invariant set Ω_i; between events the follower applies the stored optimal input sequence
u*(s|t_k).  Dual mode (Algorithm 1, step 3): at an event with p^e(t_k) ∈ Ω_i = {‖p^e‖ ≤ δ}
the terminal controller −K_i takes over instead of the OCP (no solve), applied as state
feedback at every sample until the next event.  Reconstruction: −K_i has no avoidance, so
the switch also needs no obstacle within h and a terminal-controller trajectory that keeps
R_o + φ̄ from every neighbour's assumed trajectory; otherwise the OCP is solved.
Each event re-broadcasts the *assumed trajectory* p̂_i(s|t_k) (the OCP's p*_i or the terminal
controller's nominal trajectory; N + 1 positions, flattened) through a
:class:`~auv_marl.baselines.messaging.PolicyChannel`, so neighbours see it only after the
scenario's delays and losses; collision constraints use the last *received* plans, aligned
by their age and extended at their end by holding the last point's velocity.  The leader
transmits no plan: its assumed trajectory is the constant-velocity prediction of the
follower's leader estimate (LocalView).

Safety between samples (our addition; the paper's rows (41) hold at the prediction's samples
only).  The OCP's obstacle rows use R_o' = R_o + m_s + ε₁ instead of R_o, with m_s
(``obstacle_constraints.inter_sample_margin``) the margin at two consecutive samples that keeps
R_o on the whole path between them and ε₁ (``obstacle_constraints.one_step_deviation``) the
disturbance's effect over one sample.  Between events a follower flies its stored plan open
loop, and the deviation trigger tolerates ‖η − η*‖ < ρ(σ) (plus what σ lets accumulate), more
than m_s; so at every sample with an obstacle within h and no event, the policy predicts its
next position p̂_{k+1} with the nominal model under the input about to be applied and, if
sd(p̂_{k+1}) − ε₁ < R_o + m_s (exact signed distances of the known map), fires a *clearance
event* at once (not subject to σ; counted in ``stats()["clearance_events"]``).  The new plan's
first stage is p̂_{k+1} itself and satisfies sd ≥ R_o', so by induction every sample keeps
clearance ≥ R_o + m_s and every point between samples ≥ R_o, as long as the solves succeed.
``inter_sample=False`` restores the paper's rows at R_o without clearance events.

Trigger (``triggers.DeviationTrigger``, eq. 27–29): an event when ‖η(t) − η*(t|t_k)‖ ≥ ρ(σ),
never sooner than σ and at the latest T after the last event.  Our addition (the issue's
"Speed" note): the trigger also fires, subject to the same σ, when a neighbour's newly received
plan moved by more than ``neighbor_threshold`` from the one held before, when the reference
(leader estimate + δ_i) moved that much from the one the current plan was made for, or when
the set of obstacles within h (eq. 7) changed.  ``"mpc"`` is the same policy with a periodic
trigger of one step and no dual mode (the OCP every sample).

Assumed trajectory for the compatibility constraint (eq. 9): the previous plan shifted to the
current step, extended past its end by the terminal controller −K_i on the nominal model.
Terminal controller: v = v_d + k_t (p_d − p) (world frame, rotated to the body frame),
r = k_ψ wrap(ψ_d − ψ), clipped to the bounds; its nominal rollouts are one compiled CasADi
function (``empc_assumed.TerminalRollout``).

Solve and fallbacks: when the own assumed trajectory passes so close to a neighbour's that
the compatibility ball cannot clear the collision margin at some stage
(``empc_assumed.compatibility_conflicts``), or so close to an obstacle that no point of the
ball has clearance R_o (``obstacle_constraints.obstacle_conflicts``), the OCP with the
compatibility constraint is infeasible and is solved without it from the start (counted in
``stats()["compat_conflicts"]``).  fatrop starts from a larger barrier parameter when the
guess violates an inequality row (``empc_ocp.FollowerOCP.solve``; counted in
``stats()["infeasible_starts"]``).  A failed solve (not converged or non-finite) is retried
without the compatibility constraint, then from the terminal controller's rollout instead of
the shifted plan, then by IPOPT on the same NLP (fatrop's backup; each retry counted in
``stats()["retries"]``); if all fail, the follower
falls back to the shifted previous solution if one remains, else to the terminal controller;
it is counted in ``stats()["failures"]`` and never raises.
"""

from __future__ import annotations

import math
import shutil
import time
from typing import Any

import numpy as np

from auv_marl.baselines.empc_assumed import (
    TerminalRollout,
    bound_compatibility,
    compatibility_conflicts,
    terminal_control,
)
from auv_marl.baselines.empc_instance import (
    OFF_RADIUS,
    neighbor_blocks,
    neighbor_trajectories,
    plan_changes,
    reference,
    warm_start,
)
from auv_marl.baselines.empc_ocp import FollowerOCP, OCPLayout, OCPWeights
from auv_marl.baselines.messaging import PolicyChannel
from auv_marl.baselines.obstacle_constraints import (
    ObstacleParams,
    RangeMonitor,
    bounding_boxes,
    inter_sample_margin,
    obstacle_conflicts,
    one_step_deviation,
    slots_for,
)
from auv_marl.baselines.policy import action_size, register_policy, require_kinds
from auv_marl.baselines.triggers import DeviationTrigger, PeriodicTrigger
from auv_marl.dynamics.integrators import integrate_model

_OCP_CACHE: dict[tuple, FollowerOCP] = {}
_ROLLOUT_CACHE: dict[tuple, TerminalRollout] = {}


def _norm(x: np.ndarray) -> float:
    """‖x‖ of a 1-D array (the same arithmetic as ``np.linalg.norm``, without its overhead)."""
    return math.sqrt(float(x.dot(x)))


def check_kinematic_scenario(env: Any, who: str) -> None:
    """Raise ValueError unless every follower is kinematic and the leader reaches all."""
    require_kinds(env.spec_core, ("kinematic",), who, "[EMPC] eq. 1")
    env.spec_core.channels[0].graph.require_spanning_tree(
        f"{who}: channel {env.spec_core.channels[0].name!r} (leader information)")


@register_policy("empc")
class EMPCPolicy:
    """EMPC of [EMPC] (module docstring); ``trigger_period`` set → time-triggered MPC.

    Args:
        horizon_steps: N (T = N · T_p with T_p = the env's dt; paper: T = 2 s, N = 20).
        sigma: σ, minimum inter-event time [s] (Table 1 lost; 0.5 s).
        c0: C₀ of the trigger threshold ρ(σ) [m/s] (the scenario's disturbance bound).
        lipschitz: a = L_f (Lemma 1) [1/s].
        epsilon: ε, terminal-set radius [m] (eq. 42).
        theta: ϑ ∈ [0, 1) of ψ_i (eq. 32).
        compat_floor: lower bound on the compatibility radius [m] (reconstruction).
        margin_cap: cap on φ_ij in the collision margin R_o + φ_ij [m] (reconstruction).
        neighbor_threshold: plan/reference change that requests a re-solve [m].
        terminal_gain, terminal_yaw_gain: k_t [1/s], k_ψ [1/s] of the terminal controller
            (k_t = 3 ≥ ln(δ/ε)/σ ≈ 2.6, the decay rate k̂ Theorem 1 asks for).
        invariant_radius: δ of Ω_i (eq. 8) [m]; ``None``: the smallest δ that Theorem 1
            allows, δ = ε + C₀ σ e^{aT}.
        dual_mode: Algorithm 1 step 3, the terminal controller inside Ω_i (``False``: the
            OCP at every event, as the time-triggered ``mpc`` comparator).
        trigger_period: if set, a PeriodicTrigger of this many steps replaces the EMPC rule.
        max_iter: NLP solver iteration cap.
        solver: ``"fatrop"`` (default) or ``"ipopt"`` (docs/baselines/empc.md, "Solver").
        jit: compile the NLP's functions with the system C compiler (CasADi ``jit``, needs
            ``gcc`` on ``PATH``) when the OCP is built: ~25 % cheaper solves for a build of
            7–25 s (docs/baselines/empc.md, "Solver"; default off).
        weights: OCP weights (``OCPWeights`` fields as a dict).
        inter_sample: keep R_o between the samples (module docstring, "Safety between
            samples": tightened obstacle rows and clearance events); ``False``: the rows at
            R_o at the samples only.

    """

    name = "empc"

    def __init__(self, horizon_steps: int = 20, sigma: float = 0.5, c0: float = 0.05,
                 lipschitz: float = 2.0, epsilon: float = 0.5, theta: float = 0.9,
                 compat_floor: float = 0.4, margin_cap: float = 1.0,
                 neighbor_threshold: float = 0.3, terminal_gain: float = 3.0,
                 terminal_yaw_gain: float = 1.5, trigger_period: int | None = None,
                 max_iter: int = 100, weights: dict | None = None,
                 solver: str = "fatrop", jit: bool = False,
                 invariant_radius: float | None = None, dual_mode: bool = True,
                 inter_sample: bool = True) -> None:
        if horizon_steps < 2:
            raise ValueError(f"horizon_steps: expected >= 2, got {horizon_steps}")
        self.n = int(horizon_steps)
        self.sigma, self.c0, self.lipschitz, self.epsilon = sigma, c0, lipschitz, epsilon
        self.theta, self.compat_floor, self.margin_cap = theta, compat_floor, margin_cap
        self.neighbor_threshold = neighbor_threshold
        self.k_t, self.k_psi = terminal_gain, terminal_yaw_gain
        self.trigger_period, self.max_iter = trigger_period, max_iter
        self.weights = OCPWeights(**(weights or {}))
        self.solver = solver
        self.invariant_radius = invariant_radius
        self.dual_mode = bool(dual_mode)
        self.inter_sample = bool(inter_sample)
        if jit and shutil.which("gcc") is None:
            raise ValueError(f"{self.name}: jit=True needs a C compiler ('gcc') on PATH")
        self.jit = bool(jit)

    # ------------------------------------------------------------------ reset
    def reset(self, env: Any, seed: int | None) -> None:
        """Check the scenario, build (or reuse) the OCPs, open the plan channel."""
        check_kinematic_scenario(env, self.name)
        spec = env.spec_core
        self._env, self._spec, self._size = env, spec, action_size(env)
        self.dt = spec.dt
        params = env.scenario.baseline.empc
        self.safe = float(spec.collision_radius if params.safe_distance is None
                          else params.safe_distance)
        self.h = math.inf if params.obstacle_horizon is None else params.obstacle_horizon
        group = spec.groups[0]
        self.limits = np.asarray(group.input_limit, dtype=float)
        self.model, self.params = group.model, group.params_nominal
        self.slots = slots_for(spec.obstacles)
        self.obstacle_params = ObstacleParams(spec.obstacles, self.slots)
        self.obstacle_boxes = bounding_boxes(spec.obstacles)
        # Safety between samples (module docstring): R_o + m_s at the samples, ε₁ per step.
        if self.inter_sample:
            self.sample_margin = inter_sample_margin(self.limits, self.c0, self.dt, self.safe)
            self.step_deviation = one_step_deviation(self.limits, self.c0, self.dt)
        else:
            self.sample_margin = self.step_deviation = 0.0
        self.safe_obstacle = self.safe + self.sample_margin + self.step_deviation  # R_o'
        layout = OCPLayout(n=self.n, dt=self.dt, n_neighbors=spec.n_followers, slots=self.slots)
        key = (layout, tuple(self.limits), self.safe_obstacle, self.weights, self.max_iter,
               group.model.name, self.solver, self.jit)
        if key not in _OCP_CACHE:
            _OCP_CACHE[key] = FollowerOCP(self.model, self.params, layout, self.limits,
                                          self.safe_obstacle,
                                          self.weights, solver=self.solver,
                                          max_iter=self.max_iter, jit=self.jit)
        self.layout = layout
        self.ocps = {a: _OCP_CACHE[key] for a in spec.agent_names}
        rollout_key = (group.model.name, self.n, self.dt, self.k_t, self.k_psi, tuple(self.limits))
        if rollout_key not in _ROLLOUT_CACHE:
            _ROLLOUT_CACHE[rollout_key] = TerminalRollout(self.model, self.params, self.n,
                                                          self.dt, self.k_t, self.k_psi,
                                                          self.limits)
        self.rollout = _ROLLOUT_CACHE[rollout_key]
        self._zero_disturbance = np.zeros((1, self.model.disturbance_dim))
        self._zero_current = np.zeros((1, 3))
        self.channel = PolicyChannel(env, 3 * (self.n + 1), name="empc_plans")
        self.channel.reset(seed)
        self.horizon_s = self.n * self.dt
        # b_k = T ε / (k T_p), k = 1 … N: the shrinking tube (eq. 21–22)
        self.tube = self.horizon_s * self.epsilon / (np.arange(1, self.n + 1) * self.dt)
        drift = self.c0 * self.sigma * math.exp(self.lipschitz * self.horizon_s)
        self.delta = (self.epsilon + drift if self.invariant_radius is None
                      else float(self.invariant_radius))  # Theorem 1
        self._agents = {}
        for name in spec.agent_names:
            if self.trigger_period is not None:
                rule = PeriodicTrigger(self.trigger_period)
            else:
                rule = DeviationTrigger(self.c0, self.lipschitz, self.sigma, self.horizon_s,
                                        self.dt)
            self._agents[name] = {
                "rule": rule, "plan": None, "plan_u": None, "plan_step": 0, "ref": None,
                "u_prev": np.zeros(4), "seen": {}, "solves": 0, "failures": 0, "retries": 0,
                "solver_time": 0.0, "solve_times": [], "solve_cpu_times": [],
                "iterations": [], "trigger_steps": [], "duals": None, "terminal": False,
                "terminal_events": 0, "near": None, "compat_conflicts": 0,
                "clearance_events": 0,
                "infeasible_starts": 0,
                "in_range": RangeMonitor(spec.obstacles, self.h),
            }

    # ------------------------------------------------------------------ act
    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """One EMPC step for every follower (events, solves, plan broadcast)."""
        spec = self._spec
        n_nodes = spec.n_followers + 1
        transmit = np.zeros(n_nodes, dtype=bool)
        payloads = np.zeros((n_nodes, 3 * (self.n + 1)))
        positions = np.zeros((n_nodes, 3))
        actions = {}
        step = None
        for agent in sorted(views):
            view = views[agent]
            step = view.step
            node = view.index + 1
            positions[node] = view.position
            positions[0] = view.leader_position
            u, fired = self._control(agent, view)
            st = self._agents[agent]
            if fired:
                transmit[node] = True
                payloads[node] = st["plan"][:, :3].reshape(-1)
            st["u_prev"] = u
            action = np.zeros(self._size, dtype=np.float32)
            action[:4] = np.clip(u / self.limits, -1.0, 1.0)
            action[-1] = 1.0 if fired else -1.0
            actions[agent] = action
        if step is not None:
            self.channel.step(step, transmit, payloads, positions)
        return actions

    def _control(self, agent: str, view: Any) -> tuple[np.ndarray, bool]:
        st = self._agents[agent]
        k = view.step
        plans = self.channel.held(view.index + 1)
        eta = np.array([*view.position, view.heading])
        near = st["in_range"](view.position)  # eq. (7)
        obstacles_changed = st["near"] is None or not np.array_equal(near, st["near"])
        st["near"] = near
        idx = k - st["plan_step"]
        if self.trigger_period is None:  # what the event rule watches (a periodic one: none)
            nb_changed, st["seen"] = plan_changes(view, plans, st["seen"],
                                                  self.neighbor_threshold)
            deviation = math.inf
            ref_moved = False
            if st["plan"] is not None and idx <= self.n:
                deviation = _norm(eta - st["plan"][idx])
                ref_moved = _norm(view.desired_position - st["ref"][min(idx, self.n)]) > \
                    self.neighbor_threshold
            fired = st["rule"].decide(k, deviation,
                                      external=nb_changed or ref_moved or obstacles_changed)
        else:
            fired = st["rule"].decide(k)
        if fired:
            self._event(agent, view, eta)
            idx = 0
        u = self._input(st, view, eta, idx)
        if (self.inter_sample and not fired and any(near)
                and not self._next_sample_clear(eta, u)):
            st["rule"]._fire(k)  # a clearance event: at once, not subject to σ
            st["clearance_events"] += 1
            fired = True
            self._event(agent, view, eta)
            u = self._input(st, view, eta, 0)
        return u, fired

    def _input(self, st: dict, view: Any, eta: np.ndarray, idx: int) -> np.ndarray:
        """The input to apply: the stored plan's (eq. 9) or the terminal controller's."""
        if not st["terminal"] and st["plan_u"] is not None and idx < self.n:
            return st["plan_u"][idx].copy()
        return terminal_control(eta, view.desired_position, view.desired_velocity,
                                view.leader_heading, self.k_t, self.k_psi, self.limits)

    def _next_sample_clear(self, eta: np.ndarray, u: np.ndarray) -> bool:
        """Whether the next sample keeps R_o + m_s under u whatever the disturbance.

        p̂_{k+1}: the nominal model (C = 0) from η(t_k) under u; the plant is within ε₁ of it
        (``one_step_deviation``) and the signed distances are exact and 1-Lipschitz.
        """
        x = integrate_model(self.model, eta[None], self.dt, 1, "rk4", np.clip(
            u, -self.limits, self.limits)[None], self._zero_disturbance, self._zero_current,
            self.params, np)
        clearance = float(np.min(self._spec.obstacles.signed_distance(x[:, :3])))
        return clearance - self.step_deviation >= self.safe + self.sample_margin

    def _event(self, agent: str, view: Any, eta: np.ndarray) -> None:
        """An event at the current step: −K_i inside Ω_i (dual mode) or an OCP solve."""
        st = self._agents[agent]
        k = view.step
        plans = self.channel.held(view.index + 1)
        near = st["near"]
        st["trigger_steps"].append(k)
        p_des, psi_d, u_des = reference(view, self.n, self.limits)
        neighbors = neighbor_trajectories(view, plans, self._spec.channels[0].name,
                                          self._spec.leader_kind == "vehicle")
        rollout = None
        if self.dual_mode and not any(near):
            rollout = self._terminal_plan(view, eta, p_des, psi_d, neighbors)
        if rollout is not None:  # Algorithm 1, step 3: p^e(t_k) ∈ Ω_i → −K_i
            st["plan"], st["plan_u"], st["terminal"] = rollout, None, True
            st["plan_step"], st["ref"] = k, p_des
            st["terminal_events"] += 1
        else:
            st["terminal"] = False
            self._solve(agent, view, eta, p_des, psi_d, u_des, neighbors)

    def _terminal_plan(self, view: Any, eta: np.ndarray, p_des: np.ndarray, psi_d: float,
                       neighbors: list) -> np.ndarray | None:
        """The terminal controller's nominal trajectory if −K_i may take over, else ``None``.

        Algorithm 1, step 3: at an event t_k with p^e(t_k) ∈ Ω_i = {‖p^e‖ ≤ δ} the terminal
        controller replaces the OCP.  Reconstruction (the paper's −K_i has no avoidance):
        only with no obstacle within h (checked by the caller) and only if its nominal
        trajectory keeps R_o + φ̄ (``margin_cap``) from every neighbour's assumed trajectory.
        """
        if float(np.linalg.norm(view.position - p_des[0])) > self.delta:
            return None
        rollout, _ = self.rollout.assumed(None, 0, p_des, view.desired_velocity, psi_d,
                                          start=eta)
        for _, traj in neighbors:
            gap = np.linalg.norm(rollout[:, :3] - traj, axis=1)
            if float(np.min(gap)) < self.safe + self.margin_cap:
                return None
        return rollout

    def _solve(self, agent: str, view: Any, eta: np.ndarray, p_des: np.ndarray, psi_d: float,
               u_des: np.ndarray, neighbors: list) -> None:
        st = self._agents[agent]
        ocp = self.ocps[agent]
        k, v_d = view.step, view.desired_velocity
        shift = k - st["plan_step"]
        own = None
        if st["plan"] is not None:
            own, _ = self.rollout.assumed(st["plan"], shift, p_des, v_d, psi_d)
        own_pos = np.tile(view.position, (self.n + 1, 1)) if own is None else own[:, :3]
        nb = neighbor_blocks(neighbors, own_pos, view.position, view.offset,
                             self._spec.formation.offsets(view.t, view.leader_heading),
                             self.layout.n_neighbors, self.safe, self.margin_cap)
        compat = bound_compatibility(eta, p_des[0], psi_d, own_pos, nb.trajectories,
                                     self.weights, self.theta, self.horizon_s, self.dt,
                                     self.safe, self.compat_floor)
        values = {
            "x0": eta, "p_des": p_des.T, "psi_des": np.array([psi_d]), "u_des": u_des.T,
            "u_prev": st["u_prev"], "tube": self.tube, "p_nb": nb.p_nb, "d_nb": nb.d_nb,
            "nb_form": nb.nb_form, "nb_margin": nb.nb_margin,
            "p_own": own_pos.T, "compat": np.array([compat]),
            "obstacles": self.obstacle_params(st["near"]),
        }
        compat_on = own is not None  # no own plan broadcast yet at the first solve
        if compat_on and (compatibility_conflicts(
                own_pos, [t for t, _, _ in nb.trajectories], nb.nb_margin, compat)
                or obstacle_conflicts(self._spec.obstacles, own_pos, self.safe_obstacle, compat,
                                      self.obstacle_boxes)):
            compat_on = False  # eq. (35) excludes eq. (39) or (41): skip a doomed solve
            st["compat_conflicts"] += 1
        if own is None:
            guess_x, guess_u = self.rollout.assumed(None, 0, p_des, v_d, psi_d, start=eta)
        else:
            guess_x, guess_u = warm_start(own, st["plan_u"], shift, eta, u_des)
        start, start_cpu = time.perf_counter(), time.process_time()

        def guess_vector(xs: np.ndarray, us: np.ndarray) -> np.ndarray:
            err = np.linalg.norm(xs[1:, :3] - p_des[1:], axis=1)
            return ocp.join(xs, us, np.maximum(0.0, err - self.tube))  # feasible tube slacks

        def attempts():  # (compatibility radius, guess, backup solver), tried in this order
            warm = guess_vector(guess_x, guess_u)
            if compat_on:
                yield compat, warm, False
            # Failed (e.g. infeasible: the compatibility tube's terminal-controller tail
            # ignores obstacles and neighbours): without the compatibility constraint,
            yield OFF_RADIUS, warm, False
            if own is not None:  # then from the terminal controller's rollout (a warm start
                # through a neighbour's new plan can stall fatrop's restoration phase),
                yield OFF_RADIUS, guess_vector(*self.rollout.assumed(
                    None, 0, p_des, v_d, psi_d, start=eta)), False
            if ocp.solver_name != "ipopt":  # then with the backup solver (IPOPT).
                yield OFF_RADIUS, warm, True

        iterations = 0
        params, compat_at = self.layout.pack(values), self.layout.spans["compat"][0]
        for attempt, (radius, guess, backup) in enumerate(attempts()):
            params[compat_at] = radius
            duals = st["duals"] if attempt == 0 and compat_on else None
            ok, w, info = ocp.solve(params, guess, duals=duals, backup=backup)
            iterations += info["iterations"]
            st["retries"] += attempt > 0
            st["infeasible_starts"] += info.get("infeasible_start", False)
            if ok:
                break
        elapsed = time.perf_counter() - start
        st["solve_cpu_times"].append(time.process_time() - start_cpu)
        st["iterations"].append(iterations)
        st["duals"] = info["duals"]
        st["solves"] += 1
        st["solver_time"] += elapsed
        st["solve_times"].append(elapsed)
        if ok:
            st["plan"], st["plan_u"] = ocp.split(w)
        else:
            st["failures"] += 1
            if own is not None and shift < self.n:
                st["plan"], st["plan_u"] = own, guess_u
            else:
                st["plan"], _ = self.rollout.assumed(None, 0, p_des, v_d, psi_d, start=eta)
                st["plan_u"] = None
        st["plan_step"], st["ref"] = k, p_des

    def stats(self) -> dict[str, Any]:
        """Per-follower OCP solves, solver time, failures, triggers; plan transmissions."""
        agents = self._agents
        return {
            "ocp_solves": {a: s["solves"] for a, s in agents.items()},
            "solver_time_s": {a: s["solver_time"] for a, s in agents.items()},
            "failures": {a: s["failures"] for a, s in agents.items()},
            "retries": {a: s["retries"] for a, s in agents.items()},
            "triggers": {a: s["rule"].events for a, s in agents.items()},
            "terminal_events": {a: s["terminal_events"] for a, s in agents.items()},
            "compat_conflicts": {a: s["compat_conflicts"] for a, s in agents.items()},
            "clearance_events": {a: s["clearance_events"] for a, s in agents.items()},
            "infeasible_starts": {a: s["infeasible_starts"] for a, s in agents.items()},
            "trigger_steps": {a: list(s["trigger_steps"]) for a, s in agents.items()},
            "solve_times_s": {a: list(s["solve_times"]) for a, s in agents.items()},
            "solve_cpu_times_s": {a: list(s["solve_cpu_times"]) for a, s in agents.items()},
            "solve_iterations": {a: list(s["iterations"]) for a, s in agents.items()},
            "plan_transmissions": self.channel.transmissions.tolist(),
        }


@register_policy("mpc")
class MPCPolicy(EMPCPolicy):
    """Time-triggered MPC: the same OCP re-solved at every sample ([EMPC] comparator)."""

    name = "mpc"

    def __init__(self, **params: Any) -> None:
        params.setdefault("trigger_period", 1)
        params.setdefault("dual_mode", False)
        super().__init__(**params)
