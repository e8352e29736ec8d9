"""DRPSC and its comparators as :class:`~auv_marl.baselines.policy.Policy` objects.

One step of :class:`SlidingModeFormation` (Algorithm 1 of Liu et al. 2025):

1. PTSO (eq. 19, ``observer``): every follower updates its leader estimate from the
   neighbours' estimates received on a :class:`PolicyChannel` (delays/losses apply) and, if
   pinned, the leader's held message on the env's ``state`` channel.
2. Tracking errors (eq. 28 USV; eq. 29–31 AUV LOS errors) against χ̂_L + β (``vehicles``).
3. Sliding surface and reaching law (``laws``): DRPSC eq. (35)/(45), FTSMC or SMC.
4. Control on the *nominal* model (eq. 45) plus the PTADS compensation k_c χ_c (eq. 38).
5. Trigger shaping (DRPSC only, eq. 46): τ̄ = −(1 + ξ₁κ₁) τ tanh(s_effᵀ τ / l) per channel,
   s_eff = Dᵀ s the sliding variable seen by that input (the printed (46) lost its minus
   sign: without it sᵀDτ̄ ≥ 0 and the loop diverges; the Θ terms of (46) are the bounded
   time-varying factors of the proof of Theorem 3, not part of the implemented law).
6. Event trigger on each controller → actuator channel (``triggers``): METM (eq. 47) or the
   memoryless relative rule; the actuator holds τ_E (zero-order hold) and the policy outputs
   τ_E / input_limit.

**What is transmitted where.** (a) Leader → pinned followers: the env's ``state`` channel
(the virtual leader broadcasts its state every leader period; followers only read it).
(b) Follower ↔ follower: the 8-vector PTSO estimate [x̂, ŷ, ẑ, ψ̂, x̂̇, ŷ̇, ẑ̇, ψ̂̇], every
step, on the policy's own PolicyChannel over the same graph (counted in ``stats()``).
(c) Controller → actuator: τ_E on each input channel, only at trigger instants (counted per
channel). The followers' own state broadcast on the env channel is not needed by DRPSC;
``broadcast_state=True`` turns it on (transmit component +1 every step), default off (−1).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_marl.baselines.drpsc.laws import FixedTimeLaw, LinearLaw, PredefinedTimeLaw
from auv_marl.baselines.drpsc.observer import LEADER_POS, LEADER_VEL, LeaderObserver
from auv_marl.baselines.drpsc.params import (
    AUV_GAINS,
    CARROT_M,
    MEMORY_S,
    PAPER_INITIAL_ESTIMATES,
    PTSO,
    USV_GAINS,
    GroupGains,
)
from auv_marl.baselines.drpsc.ptime import pt_gain
from auv_marl.baselines.drpsc.triggers import MemoryTrigger, RelativeTrigger
from auv_marl.baselines.drpsc.vehicles import AUVMap, USVMap
from auv_marl.baselines.policy import action_size, register_policy
from auv_marl.envs import core

LAWS = ("drpsc", "ftsmc", "smc")
TRIGGERS = ("memory", "relative")


def make_law(kind: str, gains: GroupGains, coupled: bool, eta: float):
    """Build the surface/reaching law ``kind`` with the group's gains (comparators share them)."""
    if kind == "drpsc":
        return PredefinedTimeLaw(k=gains.arr("k"), iota1=gains.iota1, t_s=gains.t_s,
                                 k1=gains.arr("k1"), iota2=gains.arr("iota2"), t_c=gains.t_c,
                                 upsilon=gains.upsilon, epsilon=gains.epsilon, coupled=coupled)
    if kind == "ftsmc":
        return FixedTimeLaw(k=gains.arr("k"), k1=gains.arr("k1"), upsilon=gains.upsilon,
                            epsilon=gains.epsilon)
    return LinearLaw(k=gains.arr("k"), k1=gains.arr("k1"), upsilon=gains.upsilon,
                     epsilon=gains.epsilon, eta=eta)


class _Group:
    """Per-vehicle-type controller state (law, map, PTADS, trigger)."""

    def __init__(self, group: Any, law: str, trigger: str, shaped: bool, dt: float) -> None:
        self.spec = group
        self.auv = group.model.name == "auv5"
        self.gains = AUV_GAINS if self.auv else USV_GAINS
        g = self.gains
        self.law = make_law(law, g, coupled=not self.auv, eta=0.05 if self.auv else 1.0)
        self.map = AUVMap(group.params_nominal, CARROT_M) if self.auv else USVMap(
            group.params_nominal)
        shape = (group.count, 3)
        if trigger == "memory":
            self.trigger = MemoryTrigger(g.xi1, g.xi2, g.xi3, g.xi4, MEMORY_S, shape, dt)
        else:
            self.trigger = RelativeTrigger(g.xi1, g.xi2, shape, dt)
        self.shaped = shaped
        self.limit = np.asarray(group.input_limit, float)
        self.iota2 = g.arr("iota2")
        self.dt = dt
        self.reset()

    def reset(self) -> None:
        self.trigger.reset()
        self.chi_c = np.full((self.spec.count, 3), self.gains.chi_c0)
        self.errors = np.zeros((self.spec.count, 3))

    def ptads(self, s_eff: np.ndarray, excess: np.ndarray) -> None:
        """Integrate the PTADS eq. (38) one step (Euler); ``excess`` = Δτ = τ̄ − Γ(τ̄)."""
        g, chi = self.gains, self.chi_c
        v = 0.5 * np.sum(chi * chi, axis=1, keepdims=True)
        decay = pt_gain(v, self.iota2, g.t_c, 2.0) * chi
        norm2 = np.sum(chi * chi, axis=1, keepdims=True)
        big = np.sqrt(norm2) >= g.sigma
        coupling = (np.abs(np.sum(s_eff * excess, axis=1, keepdims=True))
                    + 0.5 * np.sum(excess * excess, axis=1, keepdims=True))
        rate = -g.kc * chi - decay
        rate = rate + np.where(big, -coupling / np.maximum(norm2, 1e-12) * chi - excess, 0.0)
        self.chi_c = chi + self.dt * rate

    def command(self, tau: np.ndarray, s_eff: np.ndarray) -> np.ndarray:
        """τ̄: τ + k_c χ_c, then the METM shaping of eq. (46) when ``shaped``."""
        tau = tau + self.gains.kc * self.chi_c
        if not self.shaped:
            return tau
        factor = 1.0 + self.gains.xi1 * self.trigger.kappa1
        return -factor * tau * np.tanh(s_eff * tau / self.gains.l)


class SlidingModeFormation:
    """Distributed sliding-mode formation controller with event-triggered actuation.

    Args:
        law: ``"drpsc"`` (predefined-time, eq. 35/45), ``"ftsmc"`` or ``"smc"``.
        trigger: ``"memory"`` (METM, eq. 47) or ``"relative"`` (memoryless rule).
        shaped: Apply the METM command shaping of eq. (46) (default: only for DRPSC).
        paper_initial_estimates: Start the PTSO at §5.1's values (5-follower scenario only;
            otherwise every estimate starts at the first leader message).
        broadcast_state: Also broadcast the own state on the env channel every step.
        ptso: Overrides of the PTSO parameters (``params.PTSO``).
        name: Policy name.

    """

    name = "drpsc"

    def __init__(self, law: str = "drpsc", trigger: str = "memory", shaped: bool | None = None,
                 paper_initial_estimates: bool = True, broadcast_state: bool = False,
                 ptso: dict | None = None, name: str | None = None) -> None:
        if law not in LAWS:
            raise ValueError(f"law: expected one of {LAWS}, got {law!r}")
        if trigger not in TRIGGERS:
            raise ValueError(f"trigger: expected one of {TRIGGERS}, got {trigger!r}")
        self.law, self.trigger_kind = law, trigger
        self.shaped = (law == "drpsc") if shaped is None else shaped
        self.paper_initial = paper_initial_estimates
        self.broadcast_state = broadcast_state
        self.ptso = {**PTSO, **(ptso or {})}
        if name is not None:
            self.name = name
        self.observer: LeaderObserver | None = None

    # ------------------------------------------------------------------ reset
    def reset(self, env: Any, seed: int | None) -> None:
        """Check the scenario (models, leader, spanning tree) and build the components."""
        spec = env.spec_core
        for group in spec.groups:
            if group.model.name not in ("auv5", "usv3"):
                raise ValueError(
                    f"{self.name}: group of {group.model.name!r} vehicles "
                    f"({', '.join(group.agent_names)}) is not supported; DRPSC needs "
                    "underactuated 'auv5' AUVs and/or 'usv3' surface vessels"
                )
        if not spec.channels or "state" not in [c.name for c in spec.channels]:
            raise ValueError(f"{self.name}: needs the env's 'state' channel (leader messages)")
        graph = next(c for c in spec.channels if c.name == "state").graph
        if not np.any(np.asarray(graph.pinning) > 0):
            raise ValueError(f"{self.name}: no follower is pinned to the leader; the PTSO "
                             "needs the leader's state at one follower at least")
        graph.require_spanning_tree(f"{self.name} (PTSO, Assumption 1)")
        self._spec, self._dt = spec, spec.dt
        self._size = action_size(env)
        self._groups = [_Group(g, self.law, self.trigger_kind, self.shaped, spec.dt)
                        for g in spec.groups]
        initial = PAPER_INITIAL_ESTIMATES if (self.paper_initial
                                              and spec.n_followers == 5) else None
        self.observer = LeaderObserver(env, initial=initial, **self.ptso)
        self._seed = seed
        self._started = False
        self.trace: dict[str, list] | None = None

    # ------------------------------------------------------------------ act
    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Actions (held actuator commands / limits, and the transmit flag) for all agents."""
        spec = self._spec
        n = spec.n_followers
        any_view = next(iter(views.values()))
        step, t = any_view.step, any_view.t
        positions = np.zeros((n, 3))
        leader = np.zeros((n, 8))
        valid = np.zeros(n, bool)
        for view in views.values():
            i = view.index
            positions[i] = view.position
            msgs = view.messages["state"]
            hit = np.flatnonzero((msgs.senders == 0) & msgs.valid)
            if hit.size:
                row = msgs.payload[hit[0]]
                age = msgs.age_steps[hit[0]] * self._dt
                leader[i, :4] = row[list(LEADER_POS)] + age * row[list(LEADER_VEL)]
                leader[i, 4:] = row[list(LEADER_VEL)]
                valid[i] = True
        if not self._started:
            first = leader[np.argmax(valid)] if valid.any() else np.zeros(8)
            self.observer.reset(self._seed, first)
            self._started = True
        est = self.observer.step(step, positions, leader, valid)
        acc = self.observer.rate[:, 4:]
        offsets = core.formation_offsets(spec, t, est[:, 3], np)
        offset_rates = (core.formation_offsets(spec, t + self._dt, est[:, 3], np)
                        - offsets) / self._dt
        actions = {}
        flag = 1.0 if self.broadcast_state else -1.0
        for grp in self._groups:
            rows = slice(grp.spec.start, grp.spec.start + grp.spec.count)
            x = np.stack([views[a].state for a in grp.spec.agent_names])
            tau, s_eff = self._group_control(grp, x, est[rows], acc[rows], offsets[rows],
                                             offset_rates[rows])
            command = grp.command(tau, s_eff)
            grp.ptads(s_eff, command - np.clip(command, -grp.limit, grp.limit))
            grp.trigger.update(step, command)
            normalized = np.clip(grp.trigger.held / grp.limit, -1.0, 1.0)
            for k, agent in enumerate(grp.spec.agent_names):
                action = np.zeros(self._size, dtype=np.float32)
                action[:3] = normalized[k]
                action[-1] = flag
                actions[agent] = action
        return actions

    def _group_control(self, grp: _Group, x, est, acc, offsets, offset_rates):
        """(τ, s_eff) of one group from its states and leader estimates."""
        if grp.auv:
            p_d = est[:, :3] + offsets
            v_d = est[:, 4:7] + offset_rates
            pc = grp.map.target(p_d, v_d, x[:, 4])
            e, de, g, drift = grp.map.evaluate(x, pc, v_d, acc[:, :3])
            s, ddot_eq = grp.law.surface(e, de)
            grp.errors = e
            return grp.map.control(g, drift, ddot_eq, grp.law.reaching(s), s)
        pose_d = np.stack([est[:, 0] + offsets[:, 0], est[:, 1] + offsets[:, 1], est[:, 3]], 1)
        rate_d = np.stack([est[:, 4] + offset_rates[:, 0], est[:, 5] + offset_rates[:, 1],
                           est[:, 7]], 1)
        acc_d = np.stack([acc[:, 0], acc[:, 1], acc[:, 3]], 1)
        e, de = grp.map.errors(x, pose_d, rate_d)
        s, ddot_eq = grp.law.surface(e, de)
        grp.errors = e
        return grp.map.control(x, acc_d, ddot_eq, grp.law.reaching(s), s)

    # ------------------------------------------------------------------ stats
    def stats(self) -> dict[str, Any]:
        """Per-channel actuator transmissions, minimum inter-event times, PTSO messages."""
        out: dict[str, Any] = {"transmissions": {}, "min_inter_event_s": {}}
        for grp in getattr(self, "_groups", []):
            names = grp.spec.model.input_names
            for k, agent in enumerate(grp.spec.agent_names):
                out["transmissions"][agent] = {
                    c: int(grp.trigger.count[k, j]) for j, c in enumerate(names)}
                out["min_inter_event_s"][agent] = {
                    c: float(grp.trigger.min_inter_event_s()[k, j]) for j, c in enumerate(names)}
        if self.observer is not None:
            out["ptso_messages"] = int(np.sum(self.observer.channel.transmissions))
        return out


def _factory(name: str, law: str, trigger: str):
    def make(**kwargs: Any) -> SlidingModeFormation:
        return SlidingModeFormation(law=law, trigger=trigger, name=name, **kwargs)

    make.__name__ = f"make_{name}"
    make.__doc__ = f"Policy {name!r}: law {law!r}, trigger {trigger!r}."
    return register_policy(name)(make)


make_drpsc = _factory("drpsc", "drpsc", "memory")
make_drpsc_memoryless = _factory("drpsc_memoryless", "drpsc", "relative")
make_ftsmc = _factory("ftsmc", "ftsmc", "relative")
make_smc = _factory("smc", "smc", "relative")
