"""PT-ADRC formation policies: ``pt_adrc`` (proposed), ``adrc`` and ``fixed_time`` ([PT-ADRC]).

All three act on LocalViews only: own state, held ``state``-channel messages of the
in-neighbours (node 0 = the virtual leader, for pinned agents), the formation design
δ_i(t) and the *nominal* WL-2 inertia M̄ = diag(m11, m55, m66); the lumped unknown dynamics
(Coriolis, damping, restoring, the disturbance, any model error) are left to the FxESO.
They transmit their state every step. The law is :func:`.controller.step`, pure and batched
over the followers: the policies stack their LocalViews into its ``Onboard`` and run it with
numpy; ``baselines.pure.PTADRCController`` runs the same step on the env's core state under
``jax.jit``.

Parameters (Table 4) are the defaults; ``t_c=None`` takes ``T_c`` from the scenario's
``baseline:`` section (``baseline_params.PTADRCParams``; 6 s in ``pt_adrc_spiral_dive``).
The output bounds default to the paper's time-varying tube
(:class:`~auv_marl.baselines.pt_adrc.utabf.SinusoidalBounds`, docs/baselines/pt_adrc.md);
``bounds=UNBOUNDED`` runs the unconstrained case (Remark 1).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_marl.baselines.policy import (
    action_size,
    control_action,
    register_policy,
    require_kinds,
)
from auv_marl.baselines.pt_adrc.controller import (
    ControllerState,
    Onboard,
    TeamConfig,
    initial_state,
    raise_failures,
    step,
)
from auv_marl.baselines.pt_adrc.laws import LawGains
from auv_marl.baselines.pt_adrc.observers import ESOGains, TDGains
from auv_marl.baselines.pt_adrc.terms import pt_gain
from auv_marl.baselines.pt_adrc.utabf import SinusoidalBounds, check_margins
from auv_marl.baselines.pt_adrc.virtual_point import virtual_point
from auv_marl.envs.views import link_tables

DEFAULT_TD_SCALE = 4.0
"""Default FxTD: Table 4's on a clock 4× faster (``TDGains().time_scaled(4)``).

Remark 5 of the paper requires the FxTD to converge before the formation error
(T_td < T_p) "by regulating the parameters". Table 4's TD is too slow for this loop: its
α̇ estimate φ₂ lags the saturated transient, and whether the error settles before T_p then
depends on the start (measurements: docs/baselines/pt_adrc.md). The same TD is used by the
comparators; ``td=TDGains()`` gives the printed Table 4 TD.
"""

VARIANTS = ("pt_adrc", "fixed_time", "adrc")


class PTADRCFamily:
    """Shared implementation of the three formation laws (see ``laws.py`` for the variants).

    Args:
        variant: ``"pt_adrc"``, ``"fixed_time"`` or ``"adrc"``.
        t_c: T_c [s] (None: the scenario's ``baseline.T_c``, else 6).
        ell: Virtual-point distance ℓ [m] (not printed in the paper; 2 m, see the docs).
        bounds: UTABF output bounds.
        kappa1: κ₁ (None: 2, ADRC 9).
        kappa3: κ₃ (None: 4, ADRC 14).
        h: Exponent h (1/11).
        beta1: β₁ (1).
        beta2: β₂ (9).
        epsilon1: ε₁ (0.02).
        kappa_s: κ_S (0.1).
        ads_kappa2: κ₂ (1).
        ads_sigma: σ (20).
        td: FxTD gains (None: Table 4's time-scaled by ``DEFAULT_TD_SCALE``, see there).
        eso: FxESO gains.

    """

    def __init__(self, variant: str = "pt_adrc", t_c: float | None = None, ell: float = 2.0,
                 bounds: SinusoidalBounds | None = None, kappa1: float | None = None,
                 kappa3: float | None = None, h: float = 1.0 / 11.0, beta1: float = 1.0,
                 beta2: float = 9.0, epsilon1: float = 0.02, kappa_s: float = 0.1,
                 ads_kappa2: float = 1.0, ads_sigma: float = 20.0,
                 td: TDGains | None = None, eso: ESOGains | None = None) -> None:
        if variant not in VARIANTS:
            raise ValueError(f"variant: expected one of {VARIANTS}, got {variant!r}")
        if not ell > 0:
            raise ValueError(f"ell: expected > 0, got {ell}")
        self.name = variant
        self.variant, self.t_c, self.ell = variant, t_c, ell
        self.bounds = SinusoidalBounds() if bounds is None else bounds
        adrc = variant == "adrc"
        self.kappa1 = (9.0 if adrc else 2.0) if kappa1 is None else kappa1
        self.kappa3 = (14.0 if adrc else 4.0) if kappa3 is None else kappa3
        self.h, self.beta1, self.beta2, self.epsilon1 = h, beta1, beta2, epsilon1
        self.kappa_s, self.ads_kappa2, self.ads_sigma = kappa_s, ads_kappa2, ads_sigma
        self.td_gains = TDGains().time_scaled(DEFAULT_TD_SCALE) if td is None else td
        self.eso_gains = ESOGains() if eso is None else eso
        self._cfg: TeamConfig | None = None
        self._state: ControllerState | None = None
        self._diag = None
        self._transmissions = 0
        self._saturated = 0
        self._inputs = 0

    def team_config(self, spec: Any) -> TeamConfig:
        """The :class:`TeamConfig` of ``spec`` (also for the pure controller).

        Raises:
            ValueError: if ``spec`` is not a leader-pinned auv5 formation with a spanning
                tree on its ``state`` channel.

        """
        require_kinds(spec, ("underactuated_auv",), self.name, "inputs [tau_u, tau_q, tau_r]")
        names = [c.name for c in spec.channels]
        if "state" not in names:
            raise ValueError(f"{self.name}: needs a 'state' channel (scenario has {names})")
        channel = spec.channels[names.index("state")]
        if not np.any(np.asarray(channel.graph.pinning) > 0):
            raise ValueError(f"{self.name}: needs leader information: no follower is pinned "
                             "to the leader (node 0) on channel 'state'")
        channel.graph.require_spanning_tree(
            f"{self.name}: needs a directed spanning tree rooted at the leader (Assumption 2); "
            "channel 'state'")
        t_c = self.t_c
        if t_c is None:
            t_c = spec.scenario.baseline.pt_adrc.T_c
            t_c = 6.0 if t_c is None else float(t_c)
        self.t_c_used = t_c
        k_pt = pt_gain(self.h, t_c, self.beta1, self.beta2)
        k_law = {"pt_adrc": k_pt, "fixed_time": 1.0, "adrc": 0.0}[self.variant]
        gains = LawGains(k_virtual=k_law, k_command=k_law, h=self.h, beta1=self.beta1,
                         beta2=self.beta2, epsilon1=self.epsilon1, kappa1=self.kappa1,
                         kappa3=self.kappa3, kappa_s=self.kappa_s)
        links = link_tables(spec)[names.index("state")]
        slots = np.zeros(links.padded.shape, dtype=bool)
        weights = np.zeros(links.padded.shape)
        for i, w in enumerate(links.weights):
            slots[i, : len(w)] = True
            weights[i, : len(w)] = w
        mass = np.concatenate([
            np.tile([[g.params_nominal.m11, g.params_nominal.m55, g.params_nominal.m66]],
                    (g.count, 1)) for g in spec.groups]).astype(float)
        limit = np.concatenate([np.tile(np.asarray(g.input_limit, float), (g.count, 1))
                                for g in spec.groups])
        return TeamConfig(
            gains=gains, td=self.td_gains, eso=self.eso_gains, ads_kappa2=self.ads_kappa2,
            ads_sigma=self.ads_sigma, ads_gain=k_law, ell=self.ell, bounds=self.bounds,
            formation=spec.formation, mass=mass, limit=limit, dt=spec.dt,
            senders=np.asarray(links.padded), weights=weights, slots=slots)

    def check_start(self, cfg: TeamConfig, states: np.ndarray, t: float, agents: list) -> None:
        """Raise ValueError if a follower's x_1(0) is outside the output bounds (Theorem 1)."""
        x1 = virtual_point(states, self.ell) - np.asarray(cfg.formation.offsets(t, 0.0, np))
        for name, row in zip(agents, x1):
            if np.any(self.bounds.violated(row, t)):
                lower, upper = self.bounds.interval(t)
                raise ValueError(
                    f"{self.name}: agent {name!r} starts outside the output bounds "
                    f"(x_1 = {np.round(row, 3).tolist()}, bounds {lower.tolist()} .. "
                    f"{upper.tolist()}); the UTABF needs x_1(0) inside (Theorem 1)"
                )

    # ------------------------------------------------------------------ protocol
    def reset(self, env: Any, seed: int | None) -> None:
        """Bind to ``env``; raise ValueError if it is not a leader-pinned auv5 formation."""
        del seed
        spec = env.spec_core
        self._cfg = self.team_config(spec)
        self._size = action_size(env)
        self._names = [name for g in spec.groups for name in g.agent_names]
        views = env.local_views()
        t = views[self._names[0]].t
        self.check_start(self._cfg, np.stack([views[a].state for a in self._names]), t,
                         self._names)
        self._state = initial_state(spec.n_followers)
        self._diag = None
        self._transmissions = self._saturated = self._inputs = 0

    def _onboard(self, views: dict[str, Any]) -> Onboard:
        """The batched onboard information of the followers' LocalViews."""
        cfg, n = self._cfg, len(self._names)
        payload = np.zeros(cfg.senders.shape + (10,))
        age = np.zeros(cfg.senders.shape, dtype=int)
        valid = np.zeros(cfg.senders.shape, dtype=bool)
        for i, name in enumerate(self._names):
            msgs = views[name].messages["state"]
            k = len(msgs.senders)
            payload[i, :k], age[i, :k], valid[i, :k] = msgs.payload, msgs.age_steps, msgs.valid
        view = views[self._names[0]]
        return Onboard(step=view.step,
                       states=np.stack([np.asarray(views[a].state, float) for a in self._names]),
                       applied=np.stack([np.asarray(views[a].applied, float)
                                         for a in self._names]).reshape(n, 3),
                       payload=payload, age=age, valid=valid)

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """τ / input_limit per agent (zero-padded), and transmit every step."""
        onboard = self._onboard(views)
        tau, state, diag = step(self._cfg, self._state, onboard)
        if np.any(diag.ready):
            low, up, _, _ = self.bounds.at(onboard.step * self._cfg.dt)
            check_margins(low, up, np.asarray(self.bounds.margin_lower),
                          np.asarray(self.bounds.margin_upper))
        raise_failures(diag)
        self._state, self._diag = state, diag
        scaled = tau / self._cfg.limit
        index = {name: i for i, name in enumerate(self._names)}
        actions = {}
        for agent in sorted(views):
            row = scaled[index[agent]]
            self._transmissions += 1
            self._saturated += int(np.any(np.abs(row) >= 1.0 - 1e-9))
            self._inputs += 1
            actions[agent] = control_action(self._size, row, True)
        return actions

    @property
    def state(self) -> ControllerState:
        """The :class:`ControllerState` after the last ``act``."""
        return self._state

    def stats(self) -> dict[str, Any]:
        """Transmissions and the fraction of agent-steps with a saturated input."""
        return {"transmissions": self._transmissions,
                "saturated_fraction": self._saturated / max(self._inputs, 1)}

    def diagnostics(self) -> dict[str, dict[str, np.ndarray]]:
        """Per agent, the last internal signals (e1, e2, α, F̂, x̃, ϖ, τ_c) — for evaluation."""
        d = self._diag
        out: dict[str, dict[str, np.ndarray]] = {name: {} for name in self._names}
        if d is None:
            return out
        for i, name in enumerate(self._names):
            if d.ready[i]:
                out[name] = {"e1": d.e1[i], "e2": d.e2[i], "alpha": d.alpha[i],
                             "f_hat": d.f_hat[i], "x_tilde": d.x_tilde[i],
                             "varpi": d.varpi[i].copy(), "tau_c": d.tau_c[i]}
        return out


@register_policy("pt_adrc")
class PTADRC(PTADRCFamily):
    """Proposed predefined-time ADRC formation law (eqs. (14), (20)–(25))."""

    def __init__(self, **params: Any) -> None:
        super().__init__(variant="pt_adrc", **params)


@register_policy("fixed_time")
class FixedTimeFormation(PTADRCFamily):
    """Fixed-time comparator ([53] in the paper): the PT law with the π/(h T_c√(β₁β₂)) factor 1."""

    def __init__(self, **params: Any) -> None:
        super().__init__(variant="fixed_time", **params)


@register_policy("adrc")
class ADRCFormation(PTADRCFamily):
    """Plain ADRC comparator ([49] in the paper): linear laws with κ₁ = 9, κ₃ = 14."""

    def __init__(self, **params: Any) -> None:
        super().__init__(variant="adrc", **params)
