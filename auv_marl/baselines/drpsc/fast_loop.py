"""The DRPSC closed loop (controller + plant + networks) as one jitted ``jax.lax.scan``.

Runs exactly what ``FormationEnv`` + :class:`~auv_marl.baselines.drpsc.policy.SlidingModeFormation`
run, step for step, but in one compiled program: per step the pure
:meth:`TeamController.step` (the policy's own code, ``xp = jax.numpy``) reads what the
agents' LocalViews would show (own state, position, the leader's held message on the env's
``state`` channel advanced by its age), its held commands go through the same float32
action cast and ``[−1, 1] · input_limit`` scaling as the env, and ``envs.core.transition``
(the env's own pure transition) advances plant, leader and networks. The parity test
(``tests/baselines/test_drpsc.py``) checks the two paths give the same trajectory.

Disturbance levels are a traced factor on each group's disturbance (the scenario's
disturbance is linear in its ``scale``), so several levels run in one compile; a traced
factor on the plant's inputs gives the do-nothing negative control (0) from the same
compile. Initial states always come from the env's ``reset(seed)``, so the scenario's
``initial_position_jitter`` reaches the loop. :func:`simulate_batch` runs a list of
:class:`Start` runs (env seed, level, input factor) side by side (``vmap``) or one after
another through :func:`simulate`'s compiled chunk.

Randomness: the network noise (loss and delay draws) comes from ``jax.random`` here and
from numpy generators in the env/policy; on channels without random loss or delay (such as
``drpsc_auv_usv``) the noise is unused and the paths agree sample for sample.

Float64 throughout (``jax.enable_x64``).
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import numpy as np

from auv_marl.baselines.drpsc.controller import TeamController
from auv_marl.baselines.drpsc.observer import LEADER_POS, LEADER_VEL, _wrap, _wrap_heading
from auv_marl.comm.noise import sample_channel_noise_jax
from auv_marl.envs import core


class Trace(NamedTuple):
    """Per-step records of one run (leading axis: step; after ``vmap``: level, step).

    Attributes:
        errors: (N, 3) tracking errors after the step against the *true* leader: USV
            x, y, ψ [m, rad]; AUV ρ = ‖p − p_d‖ [m] and the controller's θ_L, φ_L [rad].
        commands: (N, 3) actuator-held commands τ_E [N, N·m].
        estimate_error: (N,) ‖χ̂ − χ_L‖ of the PTSO after the step.

    """

    errors: Any
    commands: Any
    estimate_error: Any


class _ScaledDisturbance:
    """``factor`` × a disturbance model (the scenario disturbances are linear in scale)."""

    def __init__(self, base: Any, factor: Any) -> None:
        self.base, self.factor = base, factor

    def value(self, t: Any, xp: Any) -> Any:
        return self.factor * self.base.value(t, xp)


def held_leader(spec: Any, state: core.CoreState, xp: Any) -> tuple[Any, Any]:
    """((N, 8) leader message held per follower on ``state``, advanced by its age; (N,) valid).

    The same quantities the policy extracts from ``LocalView.messages["state"]``.
    """
    index = [c.name for c in spec.channels].index("state")
    channel, chan_state = spec.channels[index], state.channels[index]
    sent = chan_state.held_send_step[1:, 0]
    row = chan_state.held_payload[1:, 0]
    valid = (sent >= 0) & xp.asarray(np.asarray(channel.graph.pinning) > 0)
    age = xp.where(valid, state.step - sent, 0) * spec.dt
    pos = xp.stack([row[:, j] for j in LEADER_POS], axis=1)
    vel = xp.stack([row[:, j] for j in LEADER_VEL], axis=1)
    leader = xp.concatenate([pos + age[:, None] * vel, vel], axis=1)
    return xp.where(valid[:, None], leader, 0.0), valid


def _errors(spec: Any, state: core.CoreState, controller_errors: tuple, xp: Any) -> Any:
    """(N, 3) evaluation errors of ``state`` against the true leader (see :class:`Trace`)."""
    lead = state.leader
    n = spec.n_followers
    offsets = core.formation_offsets(spec, state.step * spec.dt, xp.full((n,), lead[3]), xp)
    rows = []
    for group, x, ce in zip(spec.groups, state.groups, controller_errors):
        off = offsets[group.start:group.start + group.count]
        if group.model.has_depth:  # AUV: 3-D distance; USV: x, y and heading errors
            d = x[:, :3] - lead[:3] - off
            rows.append(xp.concatenate([xp.sqrt(xp.sum(d * d, axis=1))[:, None], ce[:, 1:]], 1))
        else:
            rows.append(xp.stack([x[:, 0] - lead[0] - off[:, 0], x[:, 1] - lead[1] - off[:, 1],
                                  _wrap(x[:, 2] - lead[3])], axis=1))
    return xp.concatenate(rows, axis=0)


def _closed_loop(controller: TeamController, steps: int):
    """Pure ``one(env_state, params, ctrl_state, scale, gain, key) -> (final states, Trace)``.

    ``scale`` multiplies every group's disturbance; ``gain`` multiplies the actuator inputs
    the plant receives (1: the controller; 0: a do-nothing negative control whose
    controller still runs, observer and triggers included).
    """
    import jax
    import jax.numpy as jnp

    _register()
    spec = controller.spec
    n = spec.n_followers
    n_channels = len(spec.channels)

    def one(env_state, params, ctrl_state, scale, gain, key):
        groups = tuple(
            g if g.disturbance is None
            else dataclasses.replace(g, disturbance=_ScaledDisturbance(g.disturbance, scale))
            for g in spec.groups)
        scaled = dataclasses.replace(spec, groups=groups)

        def body(carry, _):
            state, cst = carry
            k = state.step
            keys = jax.random.split(jax.random.fold_in(key, k), n_channels + 1)
            leader, valid = held_leader(spec, state, jnp)
            positions = core.positions(spec, state, jnp)
            cst = controller.step(cst, k, positions, leader, valid, state.groups,
                                  sample_channel_noise_jax(keys[0], n + 1), jnp)
            fractions = controller.actions(cst, jnp)
            controls = tuple(
                gain * (f.astype(jnp.float32).astype(jnp.float64) * jnp.asarray(g.input_limit))
                for f, g in zip(fractions, spec.groups))
            noise = core.CoreNoise(
                channels=tuple(sample_channel_noise_jax(keys[1 + c], n + 1)
                               for c in range(n_channels)),
                current=jnp.zeros(3))
            state = core.transition(scaled, state, params, controls, jnp.zeros(n, bool), noise,
                                    jnp)
            diff = _wrap_heading(cst.observer.estimate - state.leader[None, :], jnp)
            trace = Trace(
                errors=_errors(spec, state, cst.errors, jnp),
                commands=jnp.concatenate([t.held for t in cst.trigger], axis=0),
                estimate_error=jnp.sqrt(jnp.sum(diff * diff, axis=1)))
            return (state, cst), trace

        return jax.lax.scan(body, (env_state, ctrl_state), None, length=steps)

    return one


def make_runner(controller: TeamController, steps: int, batched: bool = False):
    """Jitted ``run(env_state, params, ctrl_state, scale, key) -> (final states, Trace)``.

    ``scale`` is the disturbance factor (traced: one compile serves every level); with
    ``batched`` it is an (L,) array of factors run side by side (vmapped). ``env_state``,
    ``params``, ``ctrl_state`` are the unbatched initial values shared by all levels.
    """
    import jax

    one = _closed_loop(controller, steps)

    def run(env_state, params, ctrl_state, scale, key):
        return one(env_state, params, ctrl_state, scale, 1.0, key)

    if batched:
        return jax.jit(jax.vmap(run, in_axes=(None, None, None, 0, None)))
    return jax.jit(run)


def make_batch_runner(controller: TeamController, steps: int):
    """Jitted, vmapped ``run(env_states, params, ctrl_states, scales, gains, keys)``.

    Every argument has a leading batch axis (one entry per :class:`Start`); returns the
    batched final states and a :class:`Trace` with axes (batch, step, …).
    """
    import jax

    return jax.jit(jax.vmap(_closed_loop(controller, steps)))


def _register() -> None:
    from auv_marl.comm import register_jax_pytrees as register_comm
    from auv_marl.dynamics import register_jax_pytrees as register_dynamics

    register_dynamics()
    register_comm()


def to_device(tree: Any) -> Any:
    """Numpy pytree → jax arrays (call under ``jax.enable_x64(True)``)."""
    import jax
    import jax.numpy as jnp

    _register()
    return jax.tree_util.tree_map(jnp.asarray, tree)


def initial_leader(spec: Any, state: core.CoreState) -> np.ndarray:
    """The leader message the policy uses for χ̂(0) when no initial estimate is given."""
    leader, valid = held_leader(spec, state, np)
    return leader[np.argmax(valid)] if valid.any() else np.zeros(8)


CHUNK = 100
"""Steps per compiled scan; longer runs call it repeatedly (one compile serves any length)."""

_RUNNERS: dict[tuple, Any] = {}


def _runner(controller: TeamController, steps: int, batched: bool = False):
    """Cached jitted ``run(env_state, params, ctrl_state, scale, gain, key)``.

    Vmapped over a leading batch axis if ``batched``; building one for another controller
    drops the previous controller's.
    """
    import jax

    key = (id(controller), steps, batched)
    if key not in _RUNNERS:
        for old in [k for k in _RUNNERS if k[0] != id(controller)]:
            del _RUNNERS[old]
        run = (make_batch_runner(controller, steps) if batched
               else jax.jit(_closed_loop(controller, steps)))
        _RUNNERS[key] = (controller, run)
    return _RUNNERS[key][1]


def simulate(env: Any, controller: TeamController, steps: int, scale: float = 1.0,
             seed: int = 0, gain: float = 1.0) -> tuple[Any, Trace]:
    """Reset ``env`` with ``seed`` and run ``steps`` closed-loop steps.

    The loop runs in compiled chunks of ``CHUNK`` steps (plus one shorter chunk if ``steps``
    is not a multiple), cached per controller: further runs and disturbance levels of the
    same controller reuse them.

    Args:
        env: A FormationEnv of the scenario with disturbance scale 1 (only its reset is
            used: model-uncertainty draw and initial state).
        controller: The team controller (``policy.team_controller``) built on ``env``.
        steps: Steps to run.
        scale: Disturbance factor.
        seed: Env seed (and the JAX key for network noise).
        gain: Factor on the inputs the plant receives (0: do-nothing negative control).

    Returns:
        (final (env state, controller state), numpy :class:`Trace` with a leading step axis).

    """
    import jax

    env.reset(seed=seed)
    state = env.core_state
    params = env.episode_params
    with jax.enable_x64(True):
        carry = (to_device(state), to_device(controller.init(initial_leader(controller.spec,
                                                                            state))))
        params, factor, key = to_device(params), jax.numpy.asarray(float(scale)), \
            jax.random.PRNGKey(seed)
        gain = jax.numpy.asarray(float(gain))
        parts = []
        done = 0
        while done < steps:
            n = min(CHUNK, steps - done)
            carry, trace = _runner(controller, n)(carry[0], params, carry[1], factor, gain,
                                                  key)
            parts.append(trace)
            done += n
        final = jax.device_get(carry)
        trace = Trace(*(np.concatenate([np.asarray(getattr(p, f)) for p in parts])
                        for f in Trace._fields))
    return final, trace


class Start(NamedTuple):
    """One run of a batch (:func:`simulate_batch`).

    Attributes:
        env: FormationEnv of the scenario at disturbance scale 1 whose ``reset(seed=seed)``
            gives the initial state and the model-uncertainty draw (so the scenario's
            ``initial_position_jitter`` applies). Starts may use different envs of the same
            scenario (e.g. with and without jitter).
        seed: Env seed (and the JAX key for network noise).
        scale: Disturbance factor.
        gain: Factor on the inputs the plant receives (0: do-nothing negative control).

    """

    env: Any
    seed: int
    scale: float = 1.0
    gain: float = 1.0


def simulate_batch(controller: TeamController, starts: Any, steps: int,
                   vectorize: bool = True) -> tuple[Any, Trace]:
    """Run every :class:`Start` of ``starts`` for ``steps`` steps.

    Each start is what :func:`simulate` runs for its env, seed and scale (same initial
    states from ``env.reset``, same controller initial state), with the plant inputs
    multiplied by ``gain``. With ``vectorize`` the starts run side by side (``jax.vmap``,
    compiled in chunks of ``CHUNK`` steps per controller and batch size); without, one
    after another through :func:`simulate`'s compiled chunk, which is cheaper to compile
    and shared with :func:`simulate` (docs/baselines/drpsc.md compares the two).

    Returns:
        (final (env states, controller states) with a leading batch axis, numpy
        :class:`Trace` with axes (start, step, …)).

    """
    import jax
    import jax.numpy as jnp

    starts = list(starts)
    if not starts:
        raise ValueError("simulate_batch: no starts")
    if not vectorize:
        runs = [simulate(s.env, controller, steps, s.scale, s.seed, s.gain) for s in starts]
        stack = lambda *xs: np.stack([np.asarray(x) for x in xs])  # noqa: E731
        final = _tree_map(stack, *[r[0] for r in runs])
        return final, Trace(*(np.stack([getattr(r[1], f) for r in runs])
                              for f in Trace._fields))
    states, params, ctrls = [], [], []
    with jax.enable_x64(True):
        for s in starts:
            if s.env.spec_core.n_followers != controller.spec.n_followers:
                raise ValueError("simulate_batch: a start's env is not the controller's "
                                 "scenario")
            s.env.reset(seed=s.seed)
            state = s.env.core_state
            states.append(to_device(state))
            params.append(to_device(s.env.episode_params))
            ctrls.append(to_device(controller.init(initial_leader(controller.spec, state))))
        stack = lambda xs: jax.tree_util.tree_map(lambda *a: jnp.stack(a), *xs)  # noqa: E731
        carry = (stack(states), stack(ctrls))
        params = stack(params)
        scales = jnp.asarray([float(s.scale) for s in starts])
        gains = jnp.asarray([float(s.gain) for s in starts])
        keys = jnp.stack([jax.random.PRNGKey(s.seed) for s in starts])
        parts, done = [], 0
        while done < steps:
            n = min(CHUNK, steps - done)
            carry, trace = _runner(controller, n, batched=True)(carry[0], params, carry[1],
                                                                scales, gains, keys)
            parts.append(jax.device_get(trace))
            done += n
        final = jax.device_get(carry)
    trace = Trace(*(np.concatenate([np.asarray(getattr(p, f)) for p in parts], axis=1)
                    for f in Trace._fields))
    return final, trace


def _tree_map(fn: Any, *trees: Any) -> Any:
    """``jax.tree_util.tree_map`` with the package's pytrees registered."""
    import jax

    _register()
    return jax.tree_util.tree_map(fn, *trees)
