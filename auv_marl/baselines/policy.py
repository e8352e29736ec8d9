"""The one Policy protocol of auv_marl, and the policy registry.

Every scripted controller and learned agent implements :class:`Policy` (DESIGN principle 7):

- ``reset(env, seed)`` — called at the start of every episode with the env (for the scenario,
  the nominal vehicle models and the agent list — never the true, perturbed plant) and the
  episode seed; a policy that cannot control the scenario raises ``ValueError`` here, saying
  what it needs;
- ``act(views)`` — ``{agent: LocalView} -> {agent: action}`` with control-mode actions
  (``Box(-1, 1, (m + 1,))``: normalized inputs, then the transmit component);
- ``stats()`` — counters such as OCP solves, transmissions, solver time and failures.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np

from auv_marl.dynamics import models_of_kind


@runtime_checkable
class Policy(Protocol):
    """Controller interface shared by scripted baselines and learned agents."""

    name: str

    def reset(self, env: Any, seed: int | None) -> None:
        """Prepare for a new episode of ``env``; raise ValueError if it cannot be controlled."""

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Control-mode actions for every agent in ``views``."""

    def stats(self) -> dict[str, Any]:
        """Counters of the episode so far."""


_REGISTRY: dict[str, Callable[..., Policy]] = {}


def register_policy(name: str) -> Callable[[Callable[..., Policy]], Callable[..., Policy]]:
    """Class decorator registering a policy factory under ``name``."""

    def decorate(factory: Callable[..., Policy]) -> Callable[..., Policy]:
        if name in _REGISTRY:
            raise ValueError(f"policy {name!r} is already registered")
        _REGISTRY[name] = factory
        return factory

    return decorate


def list_policies() -> list[str]:
    """Names of the registered policies, sorted."""
    return sorted(_REGISTRY)


def make_policy(name: str, env: Any = None, **params: Any) -> Policy:
    """Instantiate the registered policy ``name`` with ``params`` (and reset it on ``env``)."""
    if name not in _REGISTRY:
        raise ValueError(f"policy {name!r}: unknown (registered: {', '.join(list_policies())})")
    policy = _REGISTRY[name](**params)
    if env is not None:
        policy.reset(env, None)
    return policy


def require_kinds(spec: Any, kinds: tuple[str, ...], who: str, why: str = "") -> None:
    """Raise ``ValueError`` unless every group of the CoreSpec ``spec`` has a model of ``kinds``.

    For a controller written for one vehicle structure (``VehicleModel.kind``); the message
    names the offending group, its model and the registered models that would do.
    """
    for group in spec.groups:
        if group.model.kind not in kinds:
            fits = ", ".join(repr(name) for name in models_of_kind(*kinds))
            raise ValueError(
                f"{who}: model {group.model.name!r} of {', '.join(group.agent_names)} is not "
                f"supported (kind {group.model.kind!r}); needs kind {' or '.join(kinds)}: "
                f"{fits}{' (' + why + ')' if why else ''}"
            )


def action_size(env: Any) -> int:
    """Length of a control-mode action of ``env`` (inputs + transmit)."""
    return env.spec_core.max_input_dim + 1


def control_action(size: int, normalized_inputs: np.ndarray, transmit: bool) -> np.ndarray:
    """A control-mode action of length ``size`` (float32).

    The first ``len(normalized_inputs)`` components are the inputs divided by their limits,
    clipped to [−1, 1] (what the env would do to them); the components after them, up to the
    last, are 0 (inputs a smaller vehicle of a heterogeneous team does not have); the last is
    the transmit component, +1 to broadcast this step and −1 not to.
    """
    inputs = np.asarray(normalized_inputs, dtype=float)
    if inputs.ndim != 1 or inputs.size > size - 1:
        raise ValueError(f"control_action: expected at most {size - 1} inputs in a 1-D array, "
                         f"got shape {inputs.shape}")
    action = np.zeros(size, dtype=np.float32)
    action[: inputs.size] = np.clip(inputs, -1.0, 1.0)
    action[-1] = 1.0 if transmit else -1.0
    return action


@register_policy("zero")
class ZeroPolicy:
    """No control input and no transmission."""

    name = "zero"

    def reset(self, env: Any, seed: int | None) -> None:
        """Remember the action size."""
        self._size = action_size(env)

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """All-zero actions (the transmit component 0 means: do not transmit)."""
        return {agent: np.zeros(self._size, dtype=np.float32) for agent in views}

    def stats(self) -> dict[str, Any]:
        """No counters."""
        return {}


@register_policy("random")
class RandomPolicy:
    """Uniform random actions in [-1, 1], seeded."""

    name = "random"

    def __init__(self, seed: int | None = None) -> None:
        self._rng = np.random.default_rng(seed)

    def reset(self, env: Any, seed: int | None) -> None:
        """Reseed (when a seed is given) and remember the action size."""
        self._size = action_size(env)
        if seed is not None:
            self._rng = np.random.default_rng(seed + 1_000_003)

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Independent uniform actions per agent, in sorted agent order."""
        return {
            agent: self._rng.uniform(-1.0, 1.0, self._size).astype(np.float32)
            for agent in sorted(views)
        }

    def stats(self) -> dict[str, Any]:
        """No counters."""
        return {}
