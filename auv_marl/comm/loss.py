"""Packet-loss models with explicit per-link state.

Every model is a frozen, validated, hashable dataclass with one pure method::

    step(link_state, uniform_noise, xp) -> (lost, new_link_state)

* ``link_state``: bool array of the link shape (any shape, usually ``(n, n)``); True means the
  link is in its *bad* state (only :class:`GilbertElliottLoss` uses it; the others return it
  unchanged).
* ``uniform_noise``: float array of shape ``(2, *link_shape)`` with samples of U[0, 1):
  ``uniform_noise[0]`` drives the link-state transition, ``uniform_noise[1]`` the loss draw.
* ``lost``: bool array of the link shape — True if a message sent on that link *in this step*
  is lost. The caller only applies it to links that actually carry a message.

The state advances once per simulation step whether or not the link carries a message, so a
bad spell of a Gilbert–Elliott channel lasts a stretch of *time*, as an acoustic fade does.
An event-triggered sender that stays silent through a fade therefore loses nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

from auv_marl.comm._checks import check_float


class LossModel(Protocol):
    """Interface shared by every loss model (structural typing)."""

    def step(self, link_state: Any, uniform_noise: Any, xp: Any) -> tuple[Any, Any]:
        """Return ``(lost, new_link_state)``, both bool of ``link_state.shape``."""
        ...


@dataclass(frozen=True)
class NoLoss:
    """No message is ever lost by the channel (range and age limits still apply)."""

    def step(self, link_state: Any, uniform_noise: Any, xp: Any) -> tuple[Any, Any]:
        """Return ``(all False, link_state)``."""
        return xp.zeros(link_state.shape, dtype=bool), link_state


@dataclass(frozen=True)
class BernoulliLoss:
    """Each message is lost independently with probability ``p``.

    ``lost = uniform_noise[1] < p``; the link state is unused and returned unchanged.

    Attributes:
        p: Loss probability in ``[0, 1]``.

    """

    p: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "p", check_float("BernoulliLoss", "p", self.p, 0.0, 1.0))

    def step(self, link_state: Any, uniform_noise: Any, xp: Any) -> tuple[Any, Any]:
        """Return ``(uniform_noise[1] < p, link_state)``."""
        return uniform_noise[1] < self.p, link_state


@dataclass(frozen=True)
class GilbertElliottLoss:
    """Two-state Markov (Gilbert–Elliott) burst-loss channel, one chain per link.

    Each step the link state is advanced first (good -> bad with probability
    ``p_good_to_bad``, bad -> good with ``p_bad_to_good``, using ``uniform_noise[0]``), then a
    message on the link is lost with probability ``loss_bad`` in the bad state and
    ``loss_good`` in the good state (using ``uniform_noise[1]``). Links start good.

    With ``loss_good = 0`` and ``loss_bad = 1`` losses come in bursts whose length is
    geometric with mean ``1 / p_bad_to_good`` steps, and the long-run loss fraction is
    ``p_good_to_bad / (p_good_to_bad + p_bad_to_good)``.

    Attributes:
        p_good_to_bad: Per-step transition probability good -> bad, in ``[0, 1]``.
        p_bad_to_good: Per-step transition probability bad -> good, in ``[0, 1]``.
        loss_good: Loss probability in the good state, in ``[0, 1]``.
        loss_bad: Loss probability in the bad state, in ``[0, 1]``.

    """

    p_good_to_bad: float
    p_bad_to_good: float
    loss_good: float = 0.0
    loss_bad: float = 1.0

    def __post_init__(self) -> None:
        for name in ("p_good_to_bad", "p_bad_to_good", "loss_good", "loss_bad"):
            value = check_float("GilbertElliottLoss", name, getattr(self, name), 0.0, 1.0)
            object.__setattr__(self, name, value)

    def step(self, link_state: Any, uniform_noise: Any, xp: Any) -> tuple[Any, Any]:
        """Advance every link's chain one step and draw the losses from the new state."""
        switch = xp.where(link_state, self.p_bad_to_good, self.p_good_to_bad)
        bad = xp.logical_xor(link_state, uniform_noise[0] < switch)
        lost = uniform_noise[1] < xp.where(bad, self.loss_bad, self.loss_good)
        return lost, bad
