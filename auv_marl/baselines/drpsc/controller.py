"""One closed-form step of DRPSC / FTSMC / SMC for a whole team, as a pure function.

:class:`TeamController` holds the constants of one scenario (laws, vehicle maps, triggers,
observer) and :meth:`TeamController.step` maps ``(ControllerState, onboard inputs) →
(ControllerState, actuator commands)`` without side effects, written against the array
namespace ``xp``. The policy (``policy.py``) runs it with numpy or jitted with JAX; the pure
controller ``baselines.pure.DRPSCController`` runs it inside ``rollout.scan_from``'s
``jax.lax.scan`` next to the functional env step.

One step (Algorithm 1 of Liu et al. 2025):

1. PTSO (eq. 19, ``observer``): every follower updates its leader estimate from the
   neighbours' estimates received on the estimate channel (delays/losses apply) and, if
   pinned, the leader's held message on the env's ``state`` channel.
2. Tracking errors (eq. 28 USV; eq. 29–31 AUV LOS errors) against χ̂_L + β (``vehicles``).
3. Sliding surface and reaching law (``laws``): DRPSC eq. (35)/(45), FTSMC or SMC.
4. Control on the *nominal* model (eq. 45) plus the PTADS compensation k_c χ_c (eq. 38).
5. Trigger shaping (DRPSC only, eq. 46): τ̄ = −(1 + ξ₁κ₁) τ tanh(s_effᵀ τ / l)
   + Θ₂ξ₂ + Θ₁ξ₁κ₂ τ_E(t − Λ), s_eff = Dᵀ s the sliding variable seen in the input
   directions; a scalar inner product for the USV (printed s_skᵀ τ_sk), per channel for the
   AUV (printed s_A A_λ τ_λ); the printed (46) lost its leading minus sign (without it
   sᵀDτ̄ ≥ 0 and the loop diverges). Θ₁, Θ₂ are the constants printed in §5.1
   (``theta_terms=False``: the earlier reading without the two offsets).
6. Event trigger on each controller → actuator channel (``triggers``): METM (eq. 47) or the
   memoryless relative rule; the actuator holds τ_E (zero-order hold).
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import numpy as np

from auv_marl.baselines.drpsc.laws import FixedTimeLaw, LinearLaw, PredefinedTimeLaw
from auv_marl.baselines.drpsc.observer import LeaderObserver, ObserverState
from auv_marl.baselines.drpsc.params import (
    AUV_GAINS,
    CARROT_M,
    MEMORY_S,
    PTSO,
    USV_GAINS,
    GroupGains,
)
from auv_marl.baselines.drpsc.ptime import pt_gain
from auv_marl.baselines.drpsc.triggers import EventTrigger
from auv_marl.baselines.drpsc.vehicles import AUVMap, USVMap
from auv_marl.envs import core

LAWS = ("drpsc", "ftsmc", "smc")
SUPPORTED_KINDS = ("underactuated_auv", "surface_vessel")
"""The vehicles of [DRPSC]: underactuated 5-DOF AUVs (eq. (14)–(15)) and USVs (eq. (6))."""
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


class ControllerState(NamedTuple):
    """Everything the team controller remembers between steps (a pytree under JAX).

    Attributes:
        observer: PTSO state (estimates, their rates, the estimate channel).
        chi_c: per group (n_g, 3) PTADS state χ_c (eq. 38).
        trigger: per group ``TriggerState`` of the actuator channels.
        errors: per group (n_g, 3) tracking errors of the last step (USV: x, y, ψ;
            AUV: ρ − Δ, θ_L, φ_L) [m, rad].

    """

    observer: ObserverState
    chi_c: tuple
    trigger: tuple
    errors: tuple


class _Group:
    """Constants of one vehicle type (law, map, PTADS gains, trigger)."""

    def __init__(self, group: Any, law: str, trigger: str, shaped: bool, dt: float,
                 theta_terms: bool = True, gains: dict | None = None) -> None:
        self.spec = group
        self.rows = slice(group.start, group.start + group.count)
        self.auv = group.model.kind == "underactuated_auv"  # else a surface vessel
        g = AUV_GAINS if self.auv else USV_GAINS
        self.gains = g = dataclasses.replace(g, **gains) if gains else g
        self.law = make_law(law, g, coupled=not self.auv, eta=0.05 if self.auv else 1.0)
        self.map = AUVMap(group.params_nominal, CARROT_M) if self.auv else USVMap(
            group.params_nominal)
        shape = (group.count, 3)
        self.trigger = EventTrigger(g.xi1, g.xi2, shape, dt, memory=trigger == "memory",
                                    xi3=g.xi3, xi4=g.xi4, memory_s=MEMORY_S)
        self.shaped, self.theta_terms = shaped, theta_terms
        self.limit = np.asarray(group.input_limit, float)
        self.iota2 = g.arr("iota2")
        self.dt = dt

    def ptads(self, chi: Any, s_eff: Any, excess: Any, xp: Any) -> Any:
        """χ_c after one Euler step of the PTADS eq. (38); ``excess`` = Δτ = τ̄ − sat(τ̄)."""
        g = self.gains
        v = 0.5 * xp.sum(chi * chi, axis=1, keepdims=True)
        decay = pt_gain(v, self.iota2, g.t_c, 2.0, xp) * chi
        norm2 = xp.sum(chi * chi, axis=1, keepdims=True)
        big = xp.sqrt(norm2) >= g.sigma
        coupling = (xp.abs(xp.sum(s_eff * excess, axis=1, keepdims=True))
                    + 0.5 * xp.sum(excess * excess, axis=1, keepdims=True))
        rate = -g.kc * chi - decay
        rate = rate + xp.where(big, -coupling / xp.maximum(norm2, 1e-12) * chi - excess, 0.0)
        return chi + self.dt * rate

    def command(self, tau: Any, s_eff: Any, chi: Any, trig: Any, xp: Any) -> Any:
        """τ̄: τ + k_c χ_c, then the METM shaping of eq. (46) when ``shaped``.

        ``trig`` is the channel's ``TriggerState`` (κ₁, κ₂ and τ_E(t − Λ) of the last step).
        """
        g = self.gains
        tau = tau + g.kc * chi
        if not self.shaped:
            return tau
        factor = 1.0 + g.xi1 * trig.kappa1
        if self.auv:  # per channel: s_A A_λ τ_λ, λ = u, q, r
            out = -factor * tau * xp.tanh(s_eff * tau / g.l)
        else:  # USV: the scalar s_skᵀ τ_sk of the printed eq. (46), s in the input
            # directions (s_eff = (R_b M⁻¹)ᵀ s, so s_effᵀ τ = sᵀ R_b M⁻¹ τ)
            out = -factor * tau * xp.tanh(xp.sum(s_eff * tau, axis=1, keepdims=True) / g.l)
        if not self.theta_terms:
            return out
        kappa2, old = self.trigger.memory_term(trig, xp)
        return out + g.theta2 * g.xi2 + g.theta1 * g.xi1 * kappa2 * old

    def control(self, x: Any, est: Any, acc: Any, offsets: Any, offset_rates: Any, xp: Any):
        """(τ, s_eff, e) of this group from its states (n, d) and leader estimates (n, 8)."""
        if self.auv:
            p_d = est[:, :3] + offsets
            v_d = est[:, 4:7] + offset_rates
            pc = self.map.target(p_d, v_d, x[:, 4], xp)
            e, de, g, drift = self.map.evaluate(x, pc, v_d, acc[:, :3], xp)
            s, ddot_eq = self.law.surface(e, de, xp)
            tau, s_eff = self.map.control(g, drift, ddot_eq, self.law.reaching(s, xp), s, xp)
            return tau, s_eff, e
        pose_d = xp.stack([est[:, 0] + offsets[:, 0], est[:, 1] + offsets[:, 1], est[:, 3]], 1)
        rate_d = xp.stack([est[:, 4] + offset_rates[:, 0], est[:, 5] + offset_rates[:, 1],
                           est[:, 7]], 1)
        acc_d = xp.stack([acc[:, 0], acc[:, 1], acc[:, 3]], 1)
        e, de = self.map.errors(x, pose_d, rate_d, xp)
        s, ddot_eq = self.law.surface(e, de, xp)
        tau, s_eff = self.map.control(x, acc_d, ddot_eq, self.law.reaching(s, xp), s, xp)
        return tau, s_eff, e


class TeamController:
    """Constants and the pure step of the team controller for one scenario.

    Args:
        spec: The env's ``CoreSpec`` (groups must be ``auv5`` / ``usv3``; checked by the policy).
        law: ``"drpsc"``, ``"ftsmc"`` or ``"smc"``.
        trigger: ``"memory"`` (METM) or ``"relative"``.
        shaped: Apply the eq. (46) command shaping.
        theta_terms: Include eq. (46)'s offsets Θ₂ξ₂ + Θ₁ξ₁κ₂τ_E(t − Λ) in the shaping.
        gains: Overrides of ``GroupGains`` fields for both vehicle types and every law
            (sensitivity studies only; default: the §5.1 values).
        initial_estimates: (N, 8) PTSO χ̂(0), or None (first leader message).
        ptso: PTSO parameters (``params.PTSO`` keys).

    """

    def __init__(self, spec: Any, law: str, trigger: str, shaped: bool,
                 initial_estimates: np.ndarray | None = None, ptso: dict | None = None,
                 theta_terms: bool = True, gains: dict | None = None) -> None:
        if law not in LAWS:
            raise ValueError(f"law: expected one of {LAWS}, got {law!r}")
        if trigger not in TRIGGERS:
            raise ValueError(f"trigger: expected one of {TRIGGERS}, got {trigger!r}")
        self.spec, self.dt = spec, spec.dt
        self.groups = [_Group(g, law, trigger, shaped, spec.dt, theta_terms, gains)
                       for g in spec.groups]
        self.observer = LeaderObserver(spec, initial=initial_estimates, **{**PTSO, **(ptso or {})})

    def init(self, first_leader: np.ndarray) -> ControllerState:
        """State at step 0 (PTSO χ̂(0), χ_c(0), empty triggers)."""
        return ControllerState(
            observer=self.observer.init(first_leader),
            chi_c=tuple(np.full((g.spec.count, 3), g.gains.chi_c0) for g in self.groups),
            trigger=tuple(g.trigger.init() for g in self.groups),
            errors=tuple(np.zeros((g.spec.count, 3)) for g in self.groups))

    def step(self, state: ControllerState, step: Any, positions: Any, leader: Any,
             leader_valid: Any, xs: tuple, noise: Any, xp: Any = np) -> ControllerState:
        """One controller step (pure); the held commands are ``new.trigger[g].held``.

        Args:
            state: State after the previous step.
            step: Env step k (t = k dt).
            positions: (N, 3) follower positions [m].
            leader: (N, 8) held leader message per follower, advanced by its age
                ([x, y, z, ψ, ẋ, ẏ, ż, ψ̇]); meaningful where ``leader_valid``.
            leader_valid: (N,) bool.
            xs: Per group (n_g, state_dim) vehicle states.
            noise: ``ChannelNoise`` for the PTSO estimate channel at this step.
            xp: Array namespace.

        """
        t = step * self.dt
        obs = self.observer.step(state.observer, step, positions, leader, leader_valid, noise, xp)
        est, acc = obs.estimate, obs.rate[:, 4:]
        offsets = core.formation_offsets(self.spec, t, est[:, 3], xp)
        offset_rates = (core.formation_offsets(self.spec, t + self.dt, est[:, 3], xp)
                        - offsets) / self.dt
        chis, trigs, errs = [], [], []
        for grp, x, chi, trig in zip(self.groups, xs, state.chi_c, state.trigger):
            r = grp.rows
            tau, s_eff, e = grp.control(x, est[r], acc[r], offsets[r], offset_rates[r], xp)
            command = grp.command(tau, s_eff, chi, trig, xp)
            limit = xp.asarray(grp.limit)
            chis.append(grp.ptads(chi, s_eff, command - xp.clip(command, -limit, limit), xp))
            trig, _ = grp.trigger.update(trig, step, command, xp)
            trigs.append(trig)
            errs.append(e)
        return ControllerState(obs, tuple(chis), tuple(trigs), tuple(errs))

    def actions(self, state: ControllerState, xp: Any = np) -> tuple:
        """Per group (n_g, 3) held commands as fractions of the input limits, in [−1, 1]."""
        return tuple(xp.clip(trig.held / xp.asarray(g.limit), -1.0, 1.0)
                     for g, trig in zip(self.groups, state.trigger))
