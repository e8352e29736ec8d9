"""Scripted triggers for the state broadcast: the counterparts of a learned trigger.

:class:`TriggeredPolicy` wraps any base Policy and replaces the transmit component of its
actions by a trigger rule that decides, per agent and step, whether to broadcast its state:

- ``always`` — every step (the reference a learned trigger must save against);
- ``periodic:K`` — every K-th step;
- ``deviation:ε`` (alias ``et:ε``) — event-triggered: transmit when the agent's position has
  drifted more than ε metres from what its neighbours predict from its last broadcast
  (held message extrapolated at constant velocity, p_s + v_s·age·dt — exactly how the env's
  leader estimate uses held messages), or when nothing was sent for ``max_silence`` steps.

The wrapper only knows what the agent itself knows: its own state, and its own last broadcast
(a broadcast at step k carries the state at k + 1, which the wrapper reads at the next step).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_marl.baselines.policy import make_policy, register_policy
from auv_marl.baselines.triggers import PeriodicTrigger, RelativeThresholdTrigger
from auv_marl.dynamics import get_model


def parse_trigger(spec: str) -> tuple[str, float]:
    """Parse ``"always"``, ``"periodic:K"``, ``"deviation:EPS"`` / ``"et:EPS"``."""
    name, _, value = spec.partition(":")
    if name == "always" and not value:
        return "periodic", 1.0
    if name == "periodic":
        try:
            period = int(value)
        except ValueError:
            period = 0
        if period < 1:
            raise ValueError(f"trigger {spec!r}: periodic needs an integer period >= 1")
        return "periodic", float(period)
    if name in ("deviation", "et"):
        try:
            threshold = float(value)
        except ValueError:
            threshold = -1.0
        if not threshold > 0:
            raise ValueError(f"trigger {spec!r}: deviation needs a threshold > 0 [m]")
        return "deviation", threshold
    raise ValueError(
        f"trigger {spec!r}: unknown (use always, periodic:K, deviation:EPS or et:EPS)"
    )


@register_policy("triggered")
class TriggeredPolicy:
    """A base policy whose state broadcasts follow a scripted trigger rule."""

    name = "triggered"

    def __init__(self, trigger: str = "always", base: Any = "formation_pd",
                 max_silence: int = 50) -> None:
        self.rule, self.parameter = parse_trigger(trigger)
        self.trigger = trigger
        self.base = make_policy(base) if isinstance(base, str) else base
        self.max_silence = max_silence
        self.name = f"{getattr(self.base, 'name', 'base')}+{trigger}"

    def reset(self, env: Any, seed: int | None) -> None:
        """Reset the base policy and forget the last broadcasts."""
        self.base.reset(env, seed)
        self._dt = env.spec_core.dt
        self._sent: dict[str, tuple[np.ndarray, np.ndarray, int]] = {}
        self._pending: dict[str, bool] = {}
        self._rules = {agent: self._make_rule() for agent in env.possible_agents}
        self._transmissions = 0

    def _make_rule(self) -> Any:
        """Build one ``baselines.triggers`` rule: deviation ≥ ε (or silence), or every K steps."""
        if self.rule == "periodic":
            return PeriodicTrigger(int(self.parameter))
        return RelativeThresholdTrigger(rel=0.0, floor=self.parameter, min_steps=1,
                                        max_steps=self.max_silence)

    @staticmethod
    def _world_velocity(view: Any) -> np.ndarray:
        """Own world-frame velocity from the own state (what the own broadcast carries).

        Kinematic AUVs: R(ψ)[u, v] and w from the applied command; double integrators: the
        state's rates; other models: zero (the deviation trigger then predicts a constant
        position, which is conservative).
        """
        state = np.asarray(view.state)
        kind = get_model(view.model).kind
        if kind == "kinematic":
            u, v, w, r = view.applied
            c, s = np.cos(view.heading), np.sin(view.heading)
            return np.array([u * c - v * s, u * s + v * c, w])
        if kind == "pose_double_integrator":
            return state[5:8]
        return np.zeros(3)

    def _decide(self, agent: str, view: Any) -> bool:
        if self._pending.pop(agent, False):
            self._sent[agent] = (view.position.copy(), self._world_velocity(view), view.step)
        deviation = np.inf
        if agent in self._sent:
            position, velocity, step = self._sent[agent]
            predicted = position + velocity * (view.step - step) * self._dt
            deviation = float(np.linalg.norm(view.position - predicted))
        return self._rules[agent].decide(view.step, deviation)

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Base actions with the transmit component set by the trigger rule."""
        actions = self.base.act(views)
        for agent, view in views.items():
            send = self._decide(agent, view)
            if send:
                self._pending[agent] = True
                self._transmissions += 1
            action = np.array(actions[agent], dtype=np.float32, copy=True)
            action[-1] = 1.0 if send else -1.0
            actions[agent] = action
        return actions

    def stats(self) -> dict[str, Any]:
        """Base stats plus the broadcasts this trigger requested."""
        return {**self.base.stats(), "trigger_transmissions": self._transmissions}
