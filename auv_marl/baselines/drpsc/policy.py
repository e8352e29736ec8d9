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

from typing import Any

import numpy as np

from auv_marl.baselines.drpsc.controller import LAWS, TRIGGERS, TeamController
from auv_marl.baselines.drpsc.observer import LEADER_POS, LEADER_VEL, SEED_OFFSET
from auv_marl.baselines.drpsc.params import PAPER_INITIAL_ESTIMATES
from auv_marl.baselines.policy import action_size, register_policy
from auv_marl.comm import sample_channel_noise

BACKENDS = ("jax", "numpy")


def check_scenario(spec: Any, name: str) -> None:
    """Raise ``ValueError`` saying what DRPSC needs if ``spec`` does not provide it."""
    for group in spec.groups:
        if group.model.name not in ("auv5", "usv3"):
            raise ValueError(
                f"{name}: group of {group.model.name!r} vehicles "
                f"({', '.join(group.agent_names)}) is not supported; DRPSC needs "
                "underactuated 'auv5' AUVs and/or 'usv3' surface vessels"
            )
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


def jitted_step(controller: TeamController):
    """``jax.jit`` of ``controller.step`` with ``xp = jax.numpy`` (call under x64)."""
    key = id(controller)
    if key not in _JIT_CACHE:
        import jax
        import jax.numpy as jnp

        from auv_marl.comm import register_jax_pytrees

        register_jax_pytrees()

        def step(state, k, positions, leader, valid, xs, noise):
            new = controller.step(state, k, positions, leader, valid, xs, noise, jnp)
            return new, controller.actions(new, jnp)

        _JIT_CACHE.clear()  # one live controller at a time keeps memory bounded
        _JIT_CACHE[key] = (controller, jax.jit(step))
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
        self.state = None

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
        self._step_fn = jitted_step(self.controller) if self.backend == "jax" else None
        self.state = None
        self._agents = [name for g in spec.groups for name in g.agent_names]
        self._flag = 1.0 if self.broadcast_state else -1.0

    # ------------------------------------------------------------------ act
    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Actions (held actuator commands / limits, and the transmit flag) for all agents."""
        spec = self._spec
        n = spec.n_followers
        any_view = next(iter(views.values()))
        step = any_view.step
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
        xs = tuple(np.stack([views[a].state for a in g.agent_names]) for g in spec.groups)
        noise = sample_channel_noise(self._rng, n + 1)
        if self.state is None:
            self.state = self.controller.init(leader[np.argmax(valid)] if valid.any()
                                              else np.zeros(8))
        if self._step_fn is None:
            self.state = self.controller.step(self.state, step, positions, leader, valid, xs,
                                              noise)
            fractions = self.controller.actions(self.state)
        else:
            import jax

            with jax.enable_x64(True):
                self.state, fractions = self._step_fn(self.state, step, positions, leader,
                                                      valid, xs, noise)
        rows = np.concatenate([np.asarray(f) for f in fractions], axis=0)
        out = np.zeros((n, self._size), dtype=np.float32)
        out[:, :3] = rows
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
