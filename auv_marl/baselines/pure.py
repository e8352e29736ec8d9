"""Pure controllers: closed-form laws as functions of the episode state, for compiled loops.

A :class:`PureController` runs inside ``jax.jit`` / ``lax.scan`` (``xp = jax.numpy``) and on
the numpy host alike: ``init(spec, state, xp)`` gives its state at the episode start and
``act(spec, state, policy_state, key, xp)`` its physical controls per group, the transmit
decisions and the next policy state. It reads only onboard information of the
``functional.EnvState`` (own states, held messages, the leader estimate the core builds from
them). It is the base controller of the batched env's trigger mode
(``BatchedFormationEnv(action_mode="trigger", base_controller=...)``, a train config's
``base_controller:``) and the controller of ``rollout.scan_episode``.

Registered (:func:`make_pure_controller`):

- ``zero``: no input (the negative control);
- ``formation_pd``: the kinematic-AUV formation law of ``FormationPD``
  (``formation_pd.kinematic_formation_controls``);
- ``drpsc``, ``ftsmc``, ``smc``: the team controller of [DRPSC] (``drpsc.TeamController``,
  the same pure step the ``drpsc`` Policy runs: PTSO leader observer, sliding-mode law,
  PTADS, memory event-triggered actuator updates), with its comparator laws;
- ``pt_adrc``, ``adrc``, ``fixed_time``: the PT-ADRC team controller of [PT-ADRC]
  (``pt_adrc.controller.step``, the same pure step the ``pt_adrc`` Policy runs).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from auv_marl import functional
from auv_marl.baselines.drpsc.observer import held_leader
from auv_marl.baselines.drpsc.policy import check_scenario, team_controller
from auv_marl.baselines.formation_pd import kinematic_formation_controls
from auv_marl.baselines.pt_adrc import controller as pt_adrc_controller
from auv_marl.baselines.pt_adrc.policy import PTADRCFamily
from auv_marl.comm import sample_channel_noise
from auv_marl.envs import core


@runtime_checkable
class PureController(Protocol):
    """A controller written as pure functions of the episode state (see the module doc)."""

    name: str

    def init(self, spec: Any, state: functional.EnvState, xp: Any) -> Any:
        """Policy state at the start of the episode ``state`` (a pytree; ``()`` if none)."""

    def act(self, spec: Any, state: functional.EnvState, policy_state: Any, key: Any,
            xp: Any) -> tuple:
        """``(controls per group [physical units], transmit (N,) bool, new policy state)``.

        ``key`` is a JAX PRNG key under JAX, a numpy Generator under numpy (the controller's
        own randomness, e.g. its private network).
        """


@dataclass(frozen=True)
class ZeroController:
    """No input at all, every follower transmitting: the negative control of closed-loop claims.

    A claim that also holds for it does not depend on the controller.
    """

    name: str = "zero"

    def init(self, spec: Any, state: functional.EnvState, xp: Any) -> tuple:
        """No policy state."""
        return ()

    def act(self, spec: Any, state: functional.EnvState, policy_state: Any, key: Any,
            xp: Any) -> tuple:
        """Zero controls; transmit on."""
        controls = tuple(xp.zeros((g.count, g.model.input_dim)) for g in spec.groups)
        return controls, xp.ones(spec.n_followers, dtype=bool), policy_state


@dataclass(frozen=True)
class FormationPDController:
    """The kinematic-AUV formation PD law (``FormationPD``), stateless; transmits every step.

    Attributes:
        k_p: Position gain [1/s].
        k_psi: Heading gain [1/s].

    """

    k_p: float = 0.8
    k_psi: float = 1.5
    name: str = "formation_pd"

    def init(self, spec: Any, state: functional.EnvState, xp: Any) -> tuple:
        """No policy state."""
        kinematic_formation_controls(spec, state.core, xp)  # raises for vehicles it cannot drive
        return ()

    def act(self, spec: Any, state: functional.EnvState, policy_state: Any, key: Any,
            xp: Any) -> tuple:
        """Commands [u, v, w, r] of every follower; transmit on."""
        controls = kinematic_formation_controls(spec, state.core, xp, self.k_p, self.k_psi)
        return controls, xp.ones(spec.n_followers, dtype=bool), policy_state


@dataclass(frozen=True)
class DRPSCController:
    """The [DRPSC] team controller (or a comparator law) as a pure controller.

    Each step: the held leader message of the env's ``state`` channel (age-advanced) feeds
    the PTSO observer, whose estimates travel on the controller's own estimate channel; the
    sliding-mode law with PTADS gives τ, which reaches the actuators only at the trigger's
    events (held between them). Followers do not broadcast their state (``transmit`` off),
    as in the ``drpsc`` Policy's default.

    Attributes:
        law: ``"drpsc"``, ``"ftsmc"`` or ``"smc"``.
        trigger: ``"memory"`` (METM) or ``"relative"`` (memoryless relative + absolute).
        team: A ``TeamController`` to run on every spec of its scenario (e.g. one with
            other gains or triggers); default: ``team_controller(spec, law, trigger)``.

    """

    law: str = "drpsc"
    trigger: str = "memory"
    name: str = "drpsc"
    team: Any = field(default=None, compare=False, repr=False)
    _controllers: dict = field(default_factory=dict, compare=False, repr=False)

    def controller(self, spec: Any):
        """The ``TeamController`` of ``spec`` (``team``, else built once per spec)."""
        if self.team is not None:
            return self.team
        if id(spec) not in self._controllers:
            check_scenario(spec, self.name)
            self._controllers.clear()
            self._controllers[id(spec)] = (spec, team_controller(spec, self.law, self.trigger))
        return self._controllers[id(spec)][1]

    def init(self, spec: Any, state: functional.EnvState, xp: Any) -> Any:
        """PTSO χ̂(0) (the paper's initial estimates, else the first leader message)."""
        controller = self.controller(spec)
        policy_state = controller.init(np.zeros(8))
        if controller.observer.initial is None:
            leader, valid = held_leader(spec, state.core, xp)
            first = xp.sum(xp.where(valid[:, None] & (xp.cumsum(valid) == 1)[:, None],
                                    leader, 0.0), axis=0)  # the first follower holding one
            estimate = xp.zeros_like(xp.asarray(policy_state.observer.estimate)) + first
            policy_state = policy_state._replace(
                observer=policy_state.observer._replace(estimate=estimate))
        return policy_state

    def fractions(self, spec: Any, state: functional.EnvState, policy_state: Any, key: Any,
                  xp: Any) -> tuple:
        """``(held commands per group as fractions of the input limits, new policy state)``."""
        controller = self.controller(spec)
        random, _ = functional.random_and_namespace(key)
        leader, valid = held_leader(spec, state.core, xp)
        policy_state = controller.step(
            policy_state, state.core.step, core.positions(spec, state.core, xp), leader, valid,
            state.core.groups, sample_channel_noise(random, spec.n_followers + 1), xp)
        return controller.actions(policy_state, xp), policy_state

    def act(self, spec: Any, state: functional.EnvState, policy_state: Any, key: Any,
            xp: Any) -> tuple:
        """Held actuator commands of every follower; transmit off."""
        fractions, policy_state = self.fractions(spec, state, policy_state, key, xp)
        controls = tuple(fraction * xp.asarray(group.input_limit)
                         for fraction, group in zip(fractions, spec.groups))
        return controls, xp.zeros(spec.n_followers, dtype=bool), policy_state


@dataclass(frozen=True)
class PTADRCController:
    """The [PT-ADRC] team controller (or a comparator law) as a pure controller.

    Each step: every follower's held ``state``-channel messages of its in-neighbours (the
    channel's ``held_payload``/``held_send_step`` at the ``envs.views.link_tables`` slots)
    feed ``pt_adrc.controller.step`` (UTABF, formation error, virtual and command laws,
    FxTD, FxESO, ADS); τ is applied at once and every follower broadcasts its state
    (``transmit`` on), as the ``pt_adrc`` Policy does. The host-only failure checks of the
    Policy (an output leaving the UTABF tube, a diverging FxTD) are not raised here.

    Attributes:
        variant: ``"pt_adrc"``, ``"fixed_time"`` or ``"adrc"``.
        params: Further ``PTADRCFamily`` parameters (``t_c``, ``ell``, gains …).

    """

    variant: str = "pt_adrc"
    params: dict = field(default_factory=dict)
    name: str = "pt_adrc"
    _configs: dict = field(default_factory=dict, compare=False, repr=False)

    def config(self, spec: Any) -> pt_adrc_controller.TeamConfig:
        """The ``TeamConfig`` of ``spec`` (built once per spec)."""
        if id(spec) not in self._configs:
            family = PTADRCFamily(variant=self.variant, **self.params)
            self._configs.clear()
            self._configs[id(spec)] = (spec, family.team_config(spec))
        return self._configs[id(spec)][1]

    def init(self, spec: Any, state: functional.EnvState, xp: Any) -> Any:
        """No follower started, observer states zero."""
        self.config(spec)
        return pt_adrc_controller.initial_state(spec.n_followers, xp)

    def onboard(self, spec: Any, state: functional.EnvState, xp: Any):
        """The controller's inputs (``pt_adrc.controller.Onboard``).

        Own states and applied inputs, and the held ``state`` messages of each follower's
        in-neighbour slots.
        """
        cfg = self.config(spec)
        s = state.core
        channel = s.channels[[c.name for c in spec.channels].index("state")]
        receivers = np.arange(1, spec.n_followers + 1)[:, None]
        sent = channel.held_send_step[receivers, cfg.senders]
        valid = sent >= 0
        return pt_adrc_controller.Onboard(
            step=s.step, states=xp.concatenate(s.groups, axis=0),
            applied=xp.concatenate(s.applied, axis=0),
            payload=channel.held_payload[receivers, cfg.senders],
            age=xp.where(valid, s.step - sent, 0), valid=valid)

    def act(self, spec: Any, state: functional.EnvState, policy_state: Any, key: Any,
            xp: Any) -> tuple:
        """Saturated τ of every follower; transmit on."""
        tau, policy_state, _ = pt_adrc_controller.step(self.config(spec), policy_state,
                                                       self.onboard(spec, state, xp), xp)
        controls = tuple(tau[g.start:g.start + g.count] for g in spec.groups)
        return controls, xp.ones(spec.n_followers, dtype=bool), policy_state


def _pt_adrc(variant: str):
    return lambda **kw: PTADRCController(variant=variant, params=kw, name=variant)


_PURE = {
    "zero": ZeroController,
    "formation_pd": FormationPDController,
    "drpsc": lambda **kw: DRPSCController(**{"law": "drpsc", **kw}),
    "ftsmc": lambda **kw: DRPSCController(**{"law": "ftsmc", "name": "ftsmc", **kw}),
    "smc": lambda **kw: DRPSCController(**{"law": "smc", "name": "smc", **kw}),
    "pt_adrc": _pt_adrc("pt_adrc"),
    "adrc": _pt_adrc("adrc"),
    "fixed_time": _pt_adrc("fixed_time"),
}


def list_pure_controllers() -> list[str]:
    """Names of the registered pure controllers."""
    return sorted(_PURE)


def make_pure_controller(name: str, **params: Any) -> PureController:
    """The registered pure controller ``name`` with ``params``."""
    if name not in _PURE:
        raise ValueError(f"pure controller {name!r}: unknown (registered: "
                         f"{', '.join(list_pure_controllers())})")
    return _PURE[name](**params)


__all__ = [
    "DRPSCController",
    "FormationPDController",
    "PTADRCController",
    "PureController",
    "ZeroController",
    "list_pure_controllers",
    "make_pure_controller",
]
