"""Acoustic channels as a pure transition: send, delay, lose, deliver, hold, count.

DESIGN principle 6, *communication is explicit*: a message exists only if its sender
transmitted it; the receiver sees it after the link's delay unless it was lost; between
messages the receiver holds the last one it received (zero-order hold); every transmission is
counted and costed.

Nodes ``0..n-1`` with ``n = N + 1``: node 0 is the leader, ``1..N`` the followers (see
:mod:`auv_marl.comm.graph`). Array axes over links are ``(receiver i, sender j)``.

One call of :func:`channel_step` at step ``k`` (time ``k * dt``) does, in this order:

a) **Send.** Every node ``j`` with ``transmit[j]`` broadcasts ``payloads[j]`` on each link
   ``i <- j`` of the graph (``receive[i, j]``). Each copy gets a delay ``d_ij`` (steps, from
   the delay model evaluated at the send time) and is *lost* if the loss model says so, or the
   distance exceeds ``range_limit``, or ``d_ij > max_age_steps`` (a message that old counts as
   lost: the "unbounded delays capped at M-bar" of [LMI]). Surviving copies enter the
   in-flight buffer with ``send_step = k`` and ``arrival_step = k + d_ij``.
b) **Deliver.** Every in-flight message with ``arrival_step <= k`` is delivered and removed;
   so ``d = 0`` is visible right after the sending step, ``d`` steps later otherwise.
c) **Hold.** Per link, the newest delivered message replaces the held one only if its
   ``send_step`` is greater than the held ``send_step``: late out-of-order arrivals never
   overwrite newer data (they still count as deliveries).
d) **Count.** ``transmissions[j] += 1`` once per transmitting node (broadcast, however many
   receivers); ``deliveries[i, j]`` and ``lost[i, j]`` count messages per link.

Buffer: each link has ``S = max_delay + 1`` slots, ``max_delay = min(delay bound,
max_age_steps)`` (delays above ``S - 1`` are lost, so this is also the age cap). A message
sent at step ``k`` goes to slot ``k mod S``. No collision: the previous occupant of that slot
was sent at ``k' <= k - S`` with delay ``<= S - 1``, so it arrived at ``<= k - 1`` and was
delivered and removed by an earlier call. This requires calling :func:`channel_step` once per
step with consecutive ``step_index`` values (0, 1, 2, ...).

Delays are drawn per message at its send step. The LMI paper ([LMI]) writes the delay on
the receiver's side, ``u(k)`` uses ``xi(k - tau(k))``; here the receiver at step ``k`` holds
the newest message ``s`` with ``s + d(s) <= k``, so its age ``k - s`` stays in ``[m, M]``
whenever every delay does, nothing is lost and the sender transmits every step (the
bounded time-varying delay the LMI certificate covers); step by step, though, ages follow
``d(s)``, not ``tau(k)``.

All steps are int32. The transition is deterministic given :class:`ChannelNoise` (the caller
owns the randomness), has fixed shapes and no Python branching on array values, so it runs
under numpy and under ``jax.jit`` (pass ``spec`` as a static argument or close over it).
Multi-channel networks are in :mod:`auv_marl.comm.multi`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from auv_marl.comm._checks import check_float, check_int
from auv_marl.comm.delay import DelayModel, NoDelay
from auv_marl.comm.graph import Graph
from auv_marl.comm.loss import LossModel, NoLoss
from auv_marl.comm.noise import ChannelNoise, sample_channel_noise, sample_channel_noise_jax

__all__ = [
    "NEVER_AGE",
    "ChannelNoise",
    "ChannelSpec",
    "ChannelState",
    "channel_step",
    "ideal_channel_step",
    "init_channel_state",
    "message_age",
    "sample_channel_noise",
    "sample_channel_noise_jax",
    "transmission_cost",
]

NEVER_AGE = 2**30
"""Age (steps) reported by :func:`message_age` for a link that never received a message."""


@dataclass(frozen=True)
class ChannelSpec:
    """Static description of one channel (e.g. ``"position"`` or ``"velocity"``).

    Hashable by value, so it can be a static ``jit`` argument.

    Attributes:
        name: Channel name, non-empty.
        graph: Who listens to whom (:class:`~auv_marl.comm.graph.Graph`).
        payload_dim: Length ``d`` of one message vector, ``>= 1``.
        delay: Delay model (:mod:`auv_marl.comm.delay`).
        loss: Loss model (:mod:`auv_marl.comm.loss`).
        range_limit: Messages over links longer than this [m] are lost; ``inf`` = no limit.
            A link of exactly ``range_limit`` still delivers.
        max_age_steps: Messages with a delay above this [steps] are lost; ``None`` = only
            the delay model's own bound applies.
        cost_per_transmission: Cost charged per broadcast (any unit the reward uses).

    """

    name: str
    graph: Graph
    payload_dim: int
    delay: DelayModel = NoDelay()
    loss: LossModel = NoLoss()
    range_limit: float = math.inf
    max_age_steps: int | None = None
    cost_per_transmission: float = 0.0

    def __post_init__(self) -> None:
        owner = f"ChannelSpec({self.name!r})"
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"ChannelSpec.name = {self.name!r}: expected a non-empty string")
        if not isinstance(self.graph, Graph):
            raise ValueError(f"{owner}.graph: expected a Graph, got {type(self.graph).__name__}")
        if not (hasattr(self.delay, "steps") and hasattr(self.delay, "max_delay_steps")):
            raise ValueError(f"{owner}.delay = {self.delay!r}: expected a delay model")
        if not hasattr(self.loss, "step"):
            raise ValueError(f"{owner}.loss = {self.loss!r}: expected a loss model")
        object.__setattr__(
            self, "payload_dim", check_int(owner, "payload_dim", self.payload_dim, 1)
        )
        limit = check_float(owner, "range_limit", self.range_limit, minimum=0.0, allow_inf=True)
        object.__setattr__(self, "range_limit", limit)
        if self.max_age_steps is not None:
            object.__setattr__(
                self, "max_age_steps", check_int(owner, "max_age_steps", self.max_age_steps)
            )
        cost = check_float(owner, "cost_per_transmission", self.cost_per_transmission, 0.0)
        object.__setattr__(self, "cost_per_transmission", cost)

    @property
    def n_nodes(self) -> int:
        """Number of nodes ``n = N + 1`` (leader included)."""
        return self.graph.n_nodes

    @functools.cached_property
    def receive(self) -> np.ndarray:
        """``graph.receive_matrix``, computed once (read-only)."""
        return self.graph.receive_matrix

    @property
    def uses_distances(self) -> bool:
        """Whether a step needs the link distances (finite range or a distance-based delay).

        Delay models declare this with a ``uses_distances`` attribute (assumed True if absent).
        """
        return not math.isinf(self.range_limit) or getattr(self.delay, "uses_distances", True)

    @property
    def is_ideal(self) -> bool:
        """Whether every sent copy is delivered in its send step (no delay, loss or range limit).

        Then nothing is ever left in flight after a step, and :func:`ideal_channel_step` gives
        exactly the state :func:`channel_step` gives.
        """
        return (
            isinstance(self.delay, NoDelay)
            and isinstance(self.loss, NoLoss)
            and math.isinf(self.range_limit)
            and (self.max_age_steps is None or self.max_age_steps >= 0)
        )

    def buffer_slots(self, dt: float | None = None) -> int:
        """In-flight slots per link, ``S = min(delay bound, max_age_steps) + 1``.

        Args:
            dt: Step length [s]; needed only by delay models whose bound depends on it
                (:class:`~auv_marl.comm.delay.AcousticDelay`).

        Raises:
            ValueError: If neither the delay model (given ``dt`` and ``range_limit``) nor
                ``max_age_steps`` bounds the delay.

        """
        bounds = [self.delay.max_delay_steps(dt, self.range_limit), self.max_age_steps]
        finite = [b for b in bounds if b is not None]
        if not finite:
            raise ValueError(
                f"channel {self.name!r}: delay {self.delay!r} has no finite bound "
                f"(dt={dt!r}, range_limit={self.range_limit!r}); pass dt with a finite "
                "range_limit, or set max_age_steps"
            )
        return min(finite) + 1


@dataclass(frozen=True)
class ChannelState:
    """Everything a channel remembers between steps (a JAX pytree of arrays).

    Shapes use ``n`` nodes, ``S`` buffer slots and payload length ``d``; steps are int32.
    Arrays may carry common leading batch axes (vectorised envs); :func:`channel_step`
    itself works on one unbatched state (use ``jax.vmap`` for batches). Shapes are checked
    when every field is a numpy array.

    Attributes:
        flight_payload: ``(n, n, S, d)`` messages in flight per link ``(receiver, sender)``
            and slot; zero where empty.
        flight_send_step: ``(n, n, S)`` step each in-flight message was sent; ``-1`` = empty.
        flight_arrival_step: ``(n, n, S)`` step it will be delivered; ``-1`` = empty.
        held_payload: ``(n, n, d)`` last received message per link (zero-order hold); zero
            until the first delivery.
        held_send_step: ``(n, n)`` send step of the held message; ``-1`` = never received.
        link_bad: ``(n, n)`` bool loss-model state per link (True = bad).
        sent_payload: ``(n, d)`` last payload each node transmitted (sender-side hold, what an
            event trigger compares against); zero before the first transmission.
        sent_step: ``(n,)`` step of each node's last transmission; ``-1`` = never.
        transmissions: ``(n,)`` broadcasts per sender so far.
        deliveries: ``(n, n)`` messages delivered per link so far.
        lost: ``(n, n)`` messages lost per link so far (loss model, range or age).

    """

    flight_payload: Any
    flight_send_step: Any
    flight_arrival_step: Any
    held_payload: Any
    held_send_step: Any
    link_bad: Any
    sent_payload: Any
    sent_step: Any
    transmissions: Any
    deliveries: Any
    lost: Any

    def __post_init__(self) -> None:
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        if not all(isinstance(v, np.ndarray) for v in fields.values()):
            return  # jax arrays, tracers or placeholder leaves: validated by numpy runs only
        if self.flight_payload.ndim < 4:
            raise ValueError(
                f"ChannelState.flight_payload: shape {self.flight_payload.shape}, "
                "expected ([batch...,] n, n, S, d)"
            )
        *batch, n, _, s, d = self.flight_payload.shape
        expected = {
            "flight_payload": (n, n, s, d),
            "flight_send_step": (n, n, s),
            "flight_arrival_step": (n, n, s),
            "held_payload": (n, n, d),
            "held_send_step": (n, n),
            "link_bad": (n, n),
            "sent_payload": (n, d),
            "sent_step": (n,),
            "transmissions": (n,),
            "deliveries": (n, n),
            "lost": (n, n),
        }
        expected = {name: (*batch, *shape) for name, shape in expected.items()}
        for name, shape in expected.items():
            if fields[name].shape != shape:
                raise ValueError(
                    f"ChannelState.{name}: shape {fields[name].shape}, expected {shape} "
                    f"(n={n} nodes, S={s} slots, d={d})"
                )

    @classmethod
    def unchecked(cls, **fields: Any) -> ChannelState:
        """Build a state without the shape check (for outputs shaped like a checked input)."""
        state = object.__new__(cls)
        for name, value in fields.items():
            object.__setattr__(state, name, value)
        return state

    @property
    def n_nodes(self) -> int:
        """Number of nodes ``n``."""
        return int(self.flight_payload.shape[-4])

    @property
    def buffer_slots(self) -> int:
        """In-flight slots per link ``S``."""
        return int(self.flight_payload.shape[-2])

    @property
    def payload_dim(self) -> int:
        """Message length ``d``."""
        return int(self.flight_payload.shape[-1])


_PYTREE_REGISTERED = False


def register_jax_pytrees() -> None:
    """Register :class:`ChannelState` as a JAX pytree (idempotent).

    Call before passing channel states through ``jax.jit``/``jax.vmap``. Not done at import
    time, so that numpy-only users never pay for importing JAX.
    """
    global _PYTREE_REGISTERED
    if _PYTREE_REGISTERED:
        return
    import jax

    names = [f.name for f in dataclasses.fields(ChannelState)]
    jax.tree_util.register_dataclass(ChannelState, data_fields=names, meta_fields=[])
    _PYTREE_REGISTERED = True


def init_channel_state(
    spec: ChannelSpec, n_nodes: int | None = None, xp: Any = np, *, dt: float | None = None
) -> ChannelState:
    """Empty channel: nothing in flight, nothing held, links good, counts zero.

    Args:
        spec: The channel.
        n_nodes: Number of nodes; ``None`` takes ``spec.n_nodes``. Checked against the graph.
        xp: Array namespace (numpy or ``jax.numpy``); floats get its default float dtype.
        dt: Step length [s]; required only if the delay bound depends on it (see
            :meth:`ChannelSpec.buffer_slots`).

    Raises:
        ValueError: If ``n_nodes`` does not match the graph or the delay is unbounded.

    """
    n = spec.n_nodes if n_nodes is None else int(n_nodes)
    if n != spec.n_nodes:
        raise ValueError(
            f"channel {spec.name!r}: n_nodes={n} but the graph has {spec.n_nodes} nodes "
            f"(leader + {spec.graph.n_followers} followers)"
        )
    s, d, i32 = spec.buffer_slots(dt), spec.payload_dim, xp.int32
    return ChannelState(
        flight_payload=xp.zeros((n, n, s, d)),
        flight_send_step=xp.full((n, n, s), -1, dtype=i32),
        flight_arrival_step=xp.full((n, n, s), -1, dtype=i32),
        held_payload=xp.zeros((n, n, d)),
        held_send_step=xp.full((n, n), -1, dtype=i32),
        link_bad=xp.zeros((n, n), dtype=bool),
        sent_payload=xp.zeros((n, d)),
        sent_step=xp.full((n,), -1, dtype=i32),
        transmissions=xp.zeros((n,), dtype=i32),
        deliveries=xp.zeros((n, n), dtype=i32),
        lost=xp.zeros((n, n), dtype=i32),
    )


def _check_shape(spec: ChannelSpec, name: str, array: Any, shape: tuple[int, ...]) -> None:
    if tuple(array.shape) != shape:
        raise ValueError(
            f"channel {spec.name!r}: {name} has shape {tuple(array.shape)}, expected {shape}"
        )


def channel_step(
    spec: ChannelSpec,
    state: ChannelState,
    step_index: Any,
    dt: Any,
    transmit: Any,
    payloads: Any,
    positions: Any,
    noise: ChannelNoise,
    xp: Any = np,
) -> ChannelState:
    """Advance one channel by one step (send, deliver, hold, count; see module docstring).

    Args:
        spec: The channel (static under ``jit``).
        state: State after step ``step_index - 1`` (or :func:`init_channel_state`).
        step_index: Current step ``k`` (int, may be traced); calls must be consecutive.
        dt: Step length [s] (may be traced); the delay is evaluated at ``t = k * dt``.
        transmit: ``(n,)`` bool, which nodes broadcast this step.
        payloads: ``(n, d)`` float, each node's message (ignored where not transmitting).
        positions: ``(n, 3)`` [m] node positions, for range and acoustic delay.
        noise: Uniform samples for this step (:func:`sample_channel_noise`).
        xp: Array namespace (numpy or ``jax.numpy``).

    Returns:
        The state after step ``k``: held values visible to receivers now.

    Raises:
        ValueError: If an input's shape does not match the channel (checked on shapes
            only, so it is safe under ``jit``).

    """
    n, s, d = state.n_nodes, state.buffer_slots, state.payload_dim
    if n != spec.n_nodes or d != spec.payload_dim:
        raise ValueError(
            f"channel {spec.name!r}: state has n={n}, d={d}; spec has "
            f"n={spec.n_nodes}, d={spec.payload_dim}"
        )
    transmit = xp.asarray(transmit, dtype=bool)
    fdtype = state.held_payload.dtype
    payloads = xp.asarray(payloads, dtype=fdtype)
    positions = xp.asarray(positions)
    for name, array, shape in (
        ("transmit", transmit, (n,)),
        ("payloads", payloads, (n, d)),
        ("positions", positions, (n, 3)),
        ("noise.delay", noise.delay, (n, n)),
        ("noise.loss", noise.loss, (2, n, n)),
    ):
        _check_shape(spec, name, array, shape)
    i32 = xp.int32
    receive = xp.asarray(spec.receive)
    k = xp.asarray(step_index, dtype=i32)
    t = xp.asarray(step_index, dtype=fdtype) * dt

    # a) send: per-link delay, loss, range and age limits.
    if spec.uses_distances:
        offsets = positions[:, None, :] - positions[None, :, :]
        distances = xp.sqrt(xp.sum(offsets * offsets, axis=-1))
    else:
        distances = noise.delay  # only its (n, n) shape is used
    delays = xp.asarray(spec.delay.steps(t, dt, distances, noise.delay, xp), dtype=i32)
    sent = xp.logical_and(transmit[None, :], receive)
    dropped = delays > s - 1
    if not isinstance(spec.loss, NoLoss):
        model_lost, link_bad = spec.loss.step(state.link_bad, noise.loss, xp)
        link_bad = xp.logical_and(link_bad, receive)
        dropped = model_lost | dropped
    else:
        link_bad = xp.logical_and(state.link_bad, receive)
    if not math.isinf(spec.range_limit):
        dropped = dropped | (distances > spec.range_limit)
    lost_now = xp.logical_and(sent, dropped)
    accepted = xp.logical_and(sent, xp.logical_not(dropped))
    slot_hit = xp.arange(s, dtype=i32) == k % s
    write = xp.logical_and(accepted[:, :, None], slot_hit[None, None, :])
    f_send = xp.where(write, k, state.flight_send_step)
    f_arrival = xp.where(write, k + delays[:, :, None], state.flight_arrival_step)
    f_payload = xp.where(write[..., None], payloads[None, :, None, :], state.flight_payload)

    # b) deliver everything due; c) hold the newest, never overwrite with older data.
    due = xp.logical_and(f_send >= 0, f_arrival <= k)
    candidates = xp.where(due, f_send, -1)
    newest_slot = xp.argmax(candidates, axis=2)
    newest_send = xp.max(candidates, axis=2)
    newest_payload = xp.take_along_axis(f_payload, newest_slot[:, :, None, None], axis=2)[
        :, :, 0, :
    ]
    newer = newest_send > state.held_send_step
    held_payload = xp.where(newer[..., None], newest_payload, state.held_payload)
    held_send_step = xp.where(newer, newest_send, state.held_send_step)

    # d) count, and remember what each sender last transmitted.
    return ChannelState.unchecked(
        flight_payload=xp.where(due[..., None], xp.zeros((), dtype=fdtype), f_payload),
        flight_send_step=xp.where(due, -1, f_send),
        flight_arrival_step=xp.where(due, -1, f_arrival),
        held_payload=held_payload,
        held_send_step=held_send_step,
        link_bad=link_bad,
        sent_payload=xp.where(transmit[:, None], payloads, state.sent_payload),
        sent_step=xp.where(transmit, k, state.sent_step),
        transmissions=state.transmissions + xp.asarray(transmit, dtype=i32),
        deliveries=state.deliveries + xp.asarray(xp.sum(due, axis=2), dtype=i32),
        lost=state.lost + xp.asarray(lost_now, dtype=i32),
    )


def ideal_channel_step(
    spec: ChannelSpec, state: ChannelState, step_index: Any, transmit: Any, payloads: Any, xp: Any
) -> ChannelState:
    """:func:`channel_step` of an ideal channel (``spec.is_ideal``), with fewer array operations.

    Every copy sent at step ``k`` is delivered at ``k`` and, being newer than anything held,
    replaces the held message; the in-flight buffers stay empty. The returned state equals
    ``channel_step``'s (value for value, dtypes included) whenever nothing is in flight in
    ``state`` and every held send step is below ``step_index``, which holds for every state
    reached from :func:`init_channel_state` by consecutive steps. The noise draws and node
    positions ``channel_step`` takes are not needed.

    Args:
        spec: The channel, with ``spec.is_ideal`` (static under ``jit``).
        state: State after step ``step_index - 1`` (or :func:`init_channel_state`).
        step_index: Current step ``k`` (int, may be traced); calls must be consecutive.
        transmit: ``(n,)`` bool, which nodes broadcast this step.
        payloads: ``(n, d)`` float, each node's message (ignored where not transmitting).
        xp: Array namespace (numpy or ``jax.numpy``).

    Raises:
        ValueError: If the channel is not ideal or an input's shape does not match it.

    """
    if not spec.is_ideal:
        raise ValueError(
            f"channel {spec.name!r}: ideal_channel_step needs no delay, no loss and no range "
            f"limit (delay={spec.delay!r}, loss={spec.loss!r}, range_limit={spec.range_limit!r})"
        )
    n, d = state.n_nodes, state.payload_dim
    if n != spec.n_nodes or d != spec.payload_dim:
        raise ValueError(
            f"channel {spec.name!r}: state has n={n}, d={d}; spec has "
            f"n={spec.n_nodes}, d={spec.payload_dim}"
        )
    transmit = xp.asarray(transmit, dtype=bool)
    payloads = xp.asarray(payloads, dtype=state.held_payload.dtype)
    _check_shape(spec, "transmit", transmit, (n,))
    _check_shape(spec, "payloads", payloads, (n, d))
    i32 = xp.int32
    receive = xp.asarray(spec.receive)
    k = xp.asarray(step_index, dtype=i32)
    sent = xp.logical_and(transmit[None, :], receive)
    return ChannelState.unchecked(
        flight_payload=state.flight_payload,
        flight_send_step=state.flight_send_step,
        flight_arrival_step=state.flight_arrival_step,
        held_payload=xp.where(sent[..., None], payloads[None, :, :], state.held_payload),
        held_send_step=xp.where(sent, k, state.held_send_step),
        link_bad=xp.logical_and(state.link_bad, receive),
        sent_payload=xp.where(transmit[:, None], payloads, state.sent_payload),
        sent_step=xp.where(transmit, k, state.sent_step),
        transmissions=state.transmissions + xp.asarray(transmit, dtype=i32),
        deliveries=state.deliveries + xp.asarray(sent, dtype=i32),
        lost=state.lost,
    )


def message_age(state: ChannelState, step_index: Any, xp: Any = np) -> Any:
    """Return the steps since each link's held message was sent, ``(n, n)`` int32.

    ``NEVER_AGE`` (``2**30``) where the link has never received anything (including
    non-links and the diagonal).
    """
    k = xp.asarray(step_index, dtype=xp.int32)
    held = state.held_send_step
    return xp.where(held >= 0, k - held, xp.asarray(NEVER_AGE, dtype=xp.int32))


def transmission_cost(spec: ChannelSpec, state: ChannelState) -> Any:
    """Cumulative transmission cost per sender, ``(n,)``: ``cost_per_transmission * count``.

    The cost of one step is ``spec.cost_per_transmission * transmit`` (the difference of
    this value between consecutive states).
    """
    return spec.cost_per_transmission * state.transmissions
