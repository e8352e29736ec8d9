"""Event-triggered MPC (EMPC) and time-triggered MPC for kinematic AUVs (SPEC §1, Algorithm 1).

Per follower, one :class:`~auv_marl.baselines.empc_ocp.FollowerOCP` (built once at the first
``reset``, cached by its structure) is re-solved with warm starts whenever the follower's
trigger fires; between events the follower applies the stored optimal input sequence
u*(s|t_k).  Each solve re-broadcasts the *assumed trajectory* p̂_i(s|t_k) = p*_i(s|t_k)
(N + 1 positions, flattened) through a :class:`~auv_marl.baselines.messaging.PolicyChannel`,
so neighbours see it only after the scenario's delays and losses; collision constraints use
the last *received* plans, aligned by their age and extended at their end by holding the last
point's velocity.  The leader transmits no plan: its assumed trajectory is the constant-velocity
prediction of the follower's leader estimate (LocalView).

Trigger (``triggers.DeviationTrigger``, eq. 27–29): re-solve when ‖η(t) − η*(t|t_k)‖ ≥ ρ(σ),
never sooner than σ and at the latest T after the last event.  Our addition (the issue's
"Speed" note): the trigger also fires, subject to the same σ, when a neighbour's newly received
plan moved by more than ``neighbor_threshold`` from the one held before, or the reference
(leader estimate + δ_i) moved that much from the one the current plan was solved for.
``"mpc"`` is the same policy with a periodic trigger of one step (the OCP every sample).

Assumed trajectory for the compatibility constraint (eq. 9): the previous plan shifted to the
current step, extended past its end by the terminal controller −K_i on the nominal model.
Terminal controller: v = v_d + k_t (p_d − p) (world frame, rotated to the body frame),
r = k_ψ wrap(ψ_d − ψ), clipped to the bounds.  A failed solve (IPOPT not converged or
non-finite) falls back to the shifted previous solution if one remains, else to the terminal
controller; it is counted in ``stats()["failures"]`` and never raises.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from auv_marl.baselines.empc_assumed import (
    align_plan,
    bound_compatibility,
    rollout_terminal,
    terminal_control,
)
from auv_marl.baselines.empc_ocp import FollowerOCP, OCPLayout, OCPWeights
from auv_marl.baselines.messaging import PolicyChannel
from auv_marl.baselines.obstacle_constraints import obstacle_params, slots_for
from auv_marl.baselines.policy import action_size, register_policy
from auv_marl.baselines.triggers import DeviationTrigger, PeriodicTrigger

_OCP_CACHE: dict[tuple, FollowerOCP] = {}


def check_kinematic_scenario(env: Any, who: str) -> None:
    """Raise ValueError unless every follower is a ``kinematic_auv`` and the leader reaches all."""
    for group in env.spec_core.groups:
        if group.model.name != "kinematic_auv":
            raise ValueError(
                f"{who}: needs kinematic_auv followers (SPEC §1 eq. 1); group "
                f"{group.agent_names[0]!r} is {group.model.name!r}"
            )
    env.spec_core.channels[0].graph.require_spanning_tree(
        f"{who}: channel {env.spec_core.channels[0].name!r} (leader information)")


@register_policy("empc")
class EMPCPolicy:
    """EMPC of SPEC §1 (module docstring); ``trigger_period`` set → time-triggered MPC.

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
        terminal_gain, terminal_yaw_gain: k_t [1/s], k_ψ [1/s] of the terminal controller.
        trigger_period: if set, a PeriodicTrigger of this many steps replaces the EMPC rule.
        max_iter: IPOPT iteration cap.
        weights: OCP weights (``OCPWeights`` fields as a dict).

    """

    name = "empc"

    def __init__(self, horizon_steps: int = 20, sigma: float = 0.5, c0: float = 0.05,
                 lipschitz: float = 2.0, epsilon: float = 0.5, theta: float = 0.9,
                 compat_floor: float = 0.4, margin_cap: float = 1.0,
                 neighbor_threshold: float = 0.3, terminal_gain: float = 1.0,
                 terminal_yaw_gain: float = 1.5, trigger_period: int | None = None,
                 max_iter: int = 100, weights: dict | None = None) -> None:
        if horizon_steps < 2:
            raise ValueError(f"horizon_steps: expected >= 2, got {horizon_steps}")
        self.n = int(horizon_steps)
        self.sigma, self.c0, self.lipschitz, self.epsilon = sigma, c0, lipschitz, epsilon
        self.theta, self.compat_floor, self.margin_cap = theta, compat_floor, margin_cap
        self.neighbor_threshold = neighbor_threshold
        self.k_t, self.k_psi = terminal_gain, terminal_yaw_gain
        self.trigger_period, self.max_iter = trigger_period, max_iter
        self.weights = OCPWeights(**(weights or {}))

    # ------------------------------------------------------------------ reset
    def reset(self, env: Any, seed: int | None) -> None:
        """Check the scenario, build (or reuse) the OCPs, open the plan channel."""
        check_kinematic_scenario(env, self.name)
        spec = env.spec_core
        self._env, self._spec, self._size = env, spec, action_size(env)
        self.dt = spec.dt
        base = env.scenario.baseline or {}
        self.safe = float(base.get("safe_distance", spec.collision_radius))
        self.h = float(base.get("obstacle_horizon", math.inf))
        group = spec.groups[0]
        self.limits = np.asarray(group.input_limit, dtype=float)
        self.model, self.params = group.model, group.params_nominal
        self.slots = slots_for(spec.obstacles)
        layout = OCPLayout(n=self.n, dt=self.dt, n_neighbors=spec.n_followers, slots=self.slots)
        key = (layout, tuple(self.limits), self.safe, self.weights, self.max_iter, group.model.name)
        if key not in _OCP_CACHE:
            _OCP_CACHE[key] = FollowerOCP(self.model, self.params, layout, self.limits, self.safe,
                                          self.weights, max_iter=self.max_iter)
        self.layout = layout
        self.ocps = {a: _OCP_CACHE[key] for a in spec.agent_names}
        self.channel = PolicyChannel(env, 3 * (self.n + 1), name="empc_plans")
        self.channel.reset(seed)
        self.horizon_s = self.n * self.dt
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
                "solver_time": 0.0, "solve_times": [], "trigger_steps": [],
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

    def _reference(self, view: Any) -> tuple[np.ndarray, float, np.ndarray]:
        """p_d over the horizon (N+1, 3), ψ_d, u_d (N, 4) from the LocalView."""
        m = np.arange(self.n + 1)[:, None] * self.dt
        p_des = view.desired_position + view.desired_velocity * m
        psi_d = view.leader_heading
        c, s = math.cos(psi_d), math.sin(psi_d)
        v = view.desired_velocity
        body = np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2], 0.0])
        return p_des, psi_d, np.tile(np.clip(body, -self.limits, self.limits), (self.n, 1))

    def _neighbors(self, agent: str, view: Any) -> tuple[list, bool]:
        """Assumed trajectories [(node, (N+1, 3))] of the neighbours; and 'a plan changed'."""
        st = self._agents[agent]
        node = view.index + 1
        out, changed = [], False
        m = np.arange(self.n + 1)[:, None] * self.dt
        if view.leader_known and self._spec.leader_kind == "vehicle":
            out.append((0, view.leader_position + view.leader_velocity * m))
        held = self.channel.held(node)
        state_msgs = view.messages[self._spec.channels[0].name]
        by_sender = {int(j): k for k, j in enumerate(state_msgs.senders)}
        for k, j in enumerate(held.senders):
            if j == 0:
                continue
            if held.valid[k]:
                plan = held.payload[k].reshape(self.n + 1, 3)
                traj = align_plan(plan, int(held.age_steps[k]), self.dt)
                sent = view.step - int(held.age_steps[k])
                previous = st["seen"].get(int(j))
                if previous is None or previous[0] != sent:
                    if previous is None or np.max(np.linalg.norm(
                            traj - align_plan(previous[1], view.step - previous[0], self.dt),
                            axis=1)) > self.neighbor_threshold:
                        changed = True
                    st["seen"][int(j)] = (sent, plan)
                out.append((int(j), traj))
            elif int(j) in by_sender and state_msgs.valid[by_sender[int(j)]]:
                msg = state_msgs.payload[by_sender[int(j)]]
                age = state_msgs.age_steps[by_sender[int(j)]] * self.dt
                out.append((int(j), msg[:3] + msg[5:8] * (m + age)))
        return out, changed

    def _control(self, agent: str, view: Any) -> tuple[np.ndarray, bool]:
        st = self._agents[agent]
        k = view.step
        p_des, psi_d, u_des = self._reference(view)
        neighbors, nb_changed = self._neighbors(agent, view)
        eta = np.concatenate([view.position, [view.heading]])
        idx = k - st["plan_step"]
        deviation = math.inf
        ref_moved = False
        if st["plan"] is not None and idx <= self.n:
            deviation = float(np.linalg.norm(eta - st["plan"][idx]))
            ref_moved = float(np.linalg.norm(p_des[0] - st["ref"][min(idx, self.n)])) > \
                self.neighbor_threshold
        fired = st["rule"].decide(k, deviation, external=nb_changed or ref_moved)
        if fired:
            st["trigger_steps"].append(k)
            self._solve(agent, view, eta, p_des, psi_d, u_des, neighbors)
            idx = 0
        if st["plan_u"] is not None and idx < self.n:
            return st["plan_u"][idx].copy(), fired
        return terminal_control(eta, p_des[0], view.desired_velocity, psi_d, self.k_t,
                                self.k_psi, self.limits), fired

    def _solve(self, agent: str, view: Any, eta: np.ndarray, p_des: np.ndarray, psi_d: float,
               u_des: np.ndarray, neighbors: list) -> None:
        st = self._agents[agent]
        ocp = self.ocps[agent]
        n = self.n
        k = view.step
        own = None
        if st["plan"] is not None:
            own = rollout_terminal(st["plan"], k - st["plan_step"], p_des, view.desired_velocity,
                                   psi_d, self.model, self.params, self.dt, self.k_t, self.k_psi,
                                   self.limits)
        own_pos = np.tile(view.position, (n + 1, 1)) if own is None else own[:, :3]
        n_nb = self.layout.n_neighbors
        p_nb = np.tile(view.position[:, None], (1, (n + 1) * n_nb)) + 1e3
        d_nb, nb_form = np.zeros((3, n_nb)), np.zeros(n_nb)
        margin, active = np.full(n_nb, self.safe), np.zeros(n_nb)
        offsets = self._spec.formation.offsets(view.t, view.leader_heading)
        trajs = []
        for slot, (j, traj) in enumerate(neighbors[:n_nb]):
            p_nb[:, slot * (n + 1):(slot + 1) * (n + 1)] = traj.T
            phi = 0.5 * (float(np.min(np.linalg.norm(traj - own_pos, axis=1))) - self.safe)
            now = float(np.linalg.norm(traj[1] - view.position))
            # The leader has no plan (its prediction is a constant-velocity guess): full cap.
            extra = self.margin_cap if j == 0 else float(np.clip(phi, 0.0, self.margin_cap))
            margin[slot] = min(self.safe + extra, max(self.safe, now - 0.25))
            active[slot] = 1.0
            if j > 0:
                d_nb[:, slot] = view.offset - offsets[j - 1]
                nb_form[slot] = 1.0
            trajs.append((traj, d_nb[:, slot], phi))
        compat = bound_compatibility(eta, p_des[0], psi_d, own_pos, trajs, self.weights,
                                     self.theta, self.horizon_s, self.dt, self.safe,
                                     self.compat_floor)
        tube = self.horizon_s * self.epsilon / (np.arange(1, n + 1) * self.dt)
        values = {
            "x0": eta, "p_des": p_des.T, "psi_des": np.array([psi_d]), "u_des": u_des.T,
            "u_prev": st["u_prev"], "tube": tube, "p_nb": p_nb, "d_nb": d_nb,
            "nb_form": nb_form, "nb_margin": margin, "nb_active": active,
            "p_own": own_pos.T, "compat": np.array([compat]),
            "compat_active": np.array([0.0 if own is None else 1.0]),
            "obstacles": obstacle_params(self._spec.obstacles, self.slots, view.position, self.h),
        }
        if own is not None:
            guess_x = own.copy()
            guess_x[0] = eta
            if st["plan_u"] is None:
                guess_u = np.tile(u_des[0], (n, 1))
            else:
                guess_u = st["plan_u"][min(k - st["plan_step"], n - 1):]
                guess_u = np.vstack([guess_u, np.tile(guess_u[-1], (n - len(guess_u), 1))])
        else:
            guess_x, guess_u = np.tile(eta, (n + 1, 1)), np.tile(u_des[0], (n, 1))
        start = time.perf_counter()
        ok, w, _info = ocp.solve(self.layout.pack(values), ocp.join(guess_x, guess_u),
                                 warm_duals=own is not None)
        if (not ok or w[-1] > 1e-3) and values["compat_active"][0] > 0:
            # Failed, or safe only with the safety slack ξ_o: retry once from a cold start
            # without the compatibility constraint (its terminal-controller tail ignores
            # obstacles), keeping the better of the two.
            values["compat_active"] = np.array([0.0])
            ok2, w2, _info = ocp.solve(self.layout.pack(values), ocp.join(guess_x, guess_u),
                                       warm_duals=False)
            if ok2 and (not ok or w2[-1] < w[-1]):
                ok, w = ok2, w2
            st["retries"] += 1
        elapsed = time.perf_counter() - start
        st["solves"] += 1
        st["solver_time"] += elapsed
        st["solve_times"].append(elapsed)
        if ok:
            xs, us, _ = ocp.split(w)
            st["plan"], st["plan_u"] = xs, us
        else:
            st["failures"] += 1
            if own is not None and k - st["plan_step"] < n:
                st["plan"], st["plan_u"] = own, guess_u
            else:
                st["plan"] = rollout_terminal(None, 0, p_des, view.desired_velocity, psi_d,
                                              self.model, self.params, self.dt, self.k_t,
                                              self.k_psi, self.limits, start=eta)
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
            "trigger_steps": {a: list(s["trigger_steps"]) for a, s in agents.items()},
            "solve_times_s": {a: list(s["solve_times"]) for a, s in agents.items()},
            "plan_transmissions": self.channel.transmissions.tolist(),
        }


@register_policy("mpc")
class MPCPolicy(EMPCPolicy):
    """Time-triggered MPC: the same OCP re-solved at every sample (SPEC §1 comparator)."""

    name = "mpc"

    def __init__(self, **params: Any) -> None:
        params.setdefault("trigger_period", 1)
        super().__init__(**params)
