"""DRPSC and its comparators as :class:`~auv_marl.baselines.policy.Policy` objects.

The control law is :class:`~auv_marl.baselines.drpsc.controller.TeamController` (one pure
step for the whole team, see there for the algorithm). This module turns LocalViews into its
inputs and its held actuator commands into actions, and runs it with numpy
(``backend="numpy"``, the reference) or jitted with JAX in float64 (``backend="jax"``, the
default: one compiled call per step).

**What is transmitted where.** (a) Leader → pinned followers: the env's ``state`` channel
(the virtual leader broadcasts its state every leader period; followers only read it).
(b) Follower ↔ follower: the 8-vector PTSO estimate [x̂, ŷ, ẑ, ψ̂, x̂̇, ŷ̇, ẑ̇, ψ̂̇], every
step, on the policy's own estimate channel (a copy of the scenario's ``state`` channel
spec: same graph, delays, losses; counted in ``stats()``). (c) Controller → actuator: τ_E
on each input channel, only at trigger instants (counted per channel). The followers' own
state broadcast on the env channel is not needed by DRPSC; ``broadcast_state=True`` turns it
on (transmit component +1 every step), default off (−1).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from auv_marl.baselines.drpsc.controller import LAWS, SUPPORTED_KINDS, TRIGGERS, TeamController
from auv_marl.baselines.drpsc.observer import LEADER_POS, LEADER_VEL, SEED_OFFSET
from auv_marl.baselines.drpsc.params import PAPER_INITIAL_ESTIMATES
from auv_marl.baselines.policy import action_size, register_policy, require_kinds
from auv_marl.comm import sample_channel_noise

BACKENDS = ("jax", "numpy")


def check_scenario(spec: Any, name: str) -> None:
    """Raise ``ValueError`` saying what DRPSC needs if ``spec`` does not provide it."""
    require_kinds(spec, SUPPORTED_KINDS, name,
                  "DRPSC needs underactuated AUVs, eq. (14)–(15), and/or USVs, eq. (6)")
    if not spec.channels or "state" not in [c.name for c in spec.channels]:
        raise ValueError(f"{name}: needs the env's 'state' channel (leader messages)")
    graph = next(c for c in spec.channels if c.name == "state").graph
    if not np.any(np.asarray(graph.pinning) > 0):
        raise ValueError(f"{name}: no follower is pinned to the leader; the PTSO "
                         "needs the leader's state at one follower at least")
    graph.require_spanning_tree(f"{name} (PTSO, Assumption 1)")


def team_controller(spec: Any, law: str, trigger: str, shaped: bool | None = None,
                    paper_initial_estimates: bool = True, ptso: dict | None = None,
                    theta_terms: bool = True, gains: dict | None = None) -> TeamController:
    """The :class:`TeamController` the policy of these settings runs on ``spec``."""
    shaped = (law == "drpsc") if shaped is None else shaped
    initial = (PAPER_INITIAL_ESTIMATES if paper_initial_estimates and spec.n_followers == 5
               else None)
    return TeamController(spec, law, trigger, shaped, initial, ptso, theta_terms, gains)


_JIT_CACHE: dict[int, Any] = {}
_LEADER_POS, _LEADER_VEL = np.asarray(LEADER_POS), np.asarray(LEADER_VEL)


class PackedStep(NamedTuple):
    """``controller.step`` + ``controller.actions`` jitted on packed float64 vectors.

    ``call(flat_state, k, flat_inputs) → (flat_state', fractions)``: the state and the
    inputs (positions, leader, valid, xs, noise, in that order) each travel as one float64
    vector, ``fractions`` is the (N, 3) concatenation of ``controller.actions``. A JAX call's
    dispatch cost grows with its number of array leaves; the state has 29, and passing them
    one by one cost about half of the call (``bench/controller_step.py``). Integer and bool
    leaves travel as exact float64 values and are cast back inside the call.

    Attributes:
        call: The jitted step (call under ``jax.enable_x64``).
        pack_state: ``ControllerState`` → flat float64 vector.
        unpack_state: flat vector → ``ControllerState`` (JAX arrays).

    """

    call: Any
    pack_state: Any
    unpack_state: Any


def pack_inputs(positions: np.ndarray, leader: np.ndarray, valid: np.ndarray, xs: tuple,
                noise: Any) -> np.ndarray:
    """The inputs of one controller step as the flat float64 vector ``PackedStep.call`` takes."""
    parts = [positions.ravel(), leader.ravel(), valid.astype(np.float64)]
    parts += [x.ravel() for x in xs]
    parts += [np.ravel(noise.delay), np.ravel(noise.loss)]
    return np.concatenate(parts)


def jitted_step(controller: TeamController) -> PackedStep:
    """The :class:`PackedStep` of ``controller`` (``xp = jax.numpy``, float64), cached."""
    key = id(controller)
    if key not in _JIT_CACHE:
        import jax
        import jax.numpy as jnp
        from jax.flatten_util import ravel_pytree

        from auv_marl.comm import register_jax_pytrees

        register_jax_pytrees()
        n = controller.spec.n_followers
        inputs = (np.zeros((n, 3)), np.zeros((n, 8)), np.zeros(n),
                  tuple(np.zeros((g.count, g.model.state_dim)) for g in controller.spec.groups),
                  sample_channel_noise(np.random.default_rng(0), n + 1))
        with jax.enable_x64(True):
            _, unpack_state = ravel_pytree(controller.init(np.zeros(8)))
            _, unpack_inputs = ravel_pytree(inputs)

        def pack_state(state: Any) -> Any:
            with jax.enable_x64(True):
                return ravel_pytree(state)[0]

        def step(flat_state, k, flat_inputs):
            positions, leader, valid, xs, noise = unpack_inputs(flat_inputs)
            new = controller.step(unpack_state(flat_state), k, positions, leader, valid > 0.5,
                                  xs, noise, jnp)
            return ravel_pytree(new)[0], jnp.concatenate(controller.actions(new, jnp), axis=0)

        _JIT_CACHE.clear()  # one live controller at a time keeps memory bounded
        _JIT_CACHE[key] = (controller, PackedStep(jax.jit(step), pack_state, unpack_state))
    return _JIT_CACHE[key][1]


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
        theta_terms: Include the Θ offsets of eq. (46) in the shaping (§5.1 values).
        backend: ``"jax"`` (jitted float64 step) or ``"numpy"`` (reference).
        name: Policy name.

    """

    name = "drpsc"

    def __init__(self, law: str = "drpsc", trigger: str = "memory", shaped: bool | None = None,
                 paper_initial_estimates: bool = True, broadcast_state: bool = False,
                 ptso: dict | None = None, theta_terms: bool = True, backend: str = "jax",
                 name: str | None = None) -> None:
        if law not in LAWS:
            raise ValueError(f"law: expected one of {LAWS}, got {law!r}")
        if trigger not in TRIGGERS:
            raise ValueError(f"trigger: expected one of {TRIGGERS}, got {trigger!r}")
        if backend not in BACKENDS:
            raise ValueError(f"backend: expected one of {BACKENDS}, got {backend!r}")
        self.law, self.trigger_kind, self.backend = law, trigger, backend
        self.shaped = shaped
        self.paper_initial = paper_initial_estimates
        self.broadcast_state = broadcast_state
        self.ptso, self.theta_terms = ptso, theta_terms
        if name is not None:
            self.name = name
        self.controller: TeamController | None = None
        self._spec = None
        self._state = self._flat_state = None

    # ------------------------------------------------------------------ reset
    def reset(self, env: Any, seed: int | None) -> None:
        """Check the scenario (models, leader, spanning tree) and build the components."""
        spec = env.spec_core
        check_scenario(spec, self.name)
        if self.controller is None or self._spec is not spec:  # same env: keep the compile
            self.controller = team_controller(spec, self.law, self.trigger_kind, self.shaped,
                                              self.paper_initial, self.ptso,
                                              self.theta_terms)
        self._spec, self._dt = spec, spec.dt
        self._size = action_size(env)
        self._rng = np.random.default_rng(None if seed is None else seed + SEED_OFFSET)
        self._packed = jitted_step(self.controller) if self.backend == "jax" else None
        self._state = self._flat_state = None
        self._agents = [name for g in spec.groups for name in g.agent_names]
        self._flag = 1.0 if self.broadcast_state else -1.0

    @property
    def state(self) -> Any:
        """The ``ControllerState`` after the last ``act`` (``None`` before the first)."""
        if self._state is None and self._flat_state is not None:
            import jax

            with jax.enable_x64(True):
                self._state = self._packed.unpack_state(self._flat_state)
        return self._state

    # ------------------------------------------------------------------ act
    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Actions (held actuator commands / limits, and the transmit flag) for all agents."""
        spec = self._spec
        n = spec.n_followers
        step = next(iter(views.values())).step
        positions = np.zeros((n, 3))
        leader = np.zeros((n, 8))
        valid = np.zeros(n, bool)
        for view in views.values():
            i = view.index
            positions[i] = view.position
            msgs = view.messages["state"]
            from_leader = (msgs.senders == 0) & msgs.valid
            if from_leader.any():
                j = int(from_leader.argmax())
                row = msgs.payload[j]
                leader[i, :4] = row[_LEADER_POS] + msgs.age_steps[j] * self._dt * row[_LEADER_VEL]
                leader[i, 4:] = row[_LEADER_VEL]
                valid[i] = True
        xs = tuple(np.stack([views[a].state for a in g.agent_names]) for g in spec.groups)
        noise = sample_channel_noise(self._rng, n + 1)
        first = self._state is None and self._flat_state is None
        initial = (self.controller.init(leader[np.argmax(valid)] if valid.any() else np.zeros(8))
                   if first else None)
        if self._packed is None:
            state = initial if first else self._state
            self._state = self.controller.step(state, step, positions, leader, valid, xs, noise)
            fractions = np.concatenate(self.controller.actions(self._state), axis=0)
        else:
            import jax

            flat = self._packed.pack_state(initial) if first else self._flat_state
            with jax.enable_x64(True):
                self._flat_state, fractions = self._packed.call(
                    flat, step, pack_inputs(positions, leader, valid, xs, noise))
            self._state = None
        out = np.zeros((n, self._size), dtype=np.float32)
        out[:, :3] = np.asarray(fractions)
        out[:, -1] = self._flag
        return {agent: out[i] for i, agent in enumerate(self._agents)}

    # ------------------------------------------------------------------ accessors
    @property
    def estimate(self) -> np.ndarray:
        """(N, 8) current PTSO estimates."""
        return np.asarray(self.state.observer.estimate)

    def held(self) -> np.ndarray:
        """(N, 3) commands the actuators hold (τ_E) [N, N·m]."""
        return np.concatenate([np.asarray(t.held) for t in self.state.trigger], axis=0)

    def errors(self) -> np.ndarray:
        """(N, 3) tracking errors of the last step (see ``ControllerState.errors``)."""
        return np.concatenate([np.asarray(e) for e in self.state.errors], axis=0)

    # ------------------------------------------------------------------ stats
    def stats(self) -> dict[str, Any]:
        """Per-channel actuator transmissions, minimum inter-event times, PTSO messages."""
        out: dict[str, Any] = {"transmissions": {}, "min_inter_event_s": {}}
        if self.state is None:
            return out
        for grp, trig in zip(self.controller.groups, self.state.trigger):
            names = grp.spec.model.input_names
            count = np.asarray(trig.count)
            gaps = grp.trigger.min_inter_event_s(trig)
            for k, agent in enumerate(grp.spec.agent_names):
                out["transmissions"][agent] = {c: int(count[k, j]) for j, c in enumerate(names)}
                out["min_inter_event_s"][agent] = {
                    c: float(gaps[k, j]) for j, c in enumerate(names)}
        out["ptso_messages"] = int(np.sum(np.asarray(self.state.observer.channel.transmissions)))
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
