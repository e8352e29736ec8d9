"""The functional formation environment: one pure episode, under numpy and under JAX.

In the style of gymnax / JaxMARL / Brax, and the single source of truth for an episode of
every shell (``FormationEnv``, ``BatchedFormationEnv``, the SB3 ``JaxFormationVecEnv``)::

    spec = build("training_small")
    state, obs = reset(spec, key)
    state, obs, reward, terminated, truncated, info = step(spec, state, actions, key)

``key`` picks the array namespace. A JAX PRNG key runs everything in ``jax.numpy`` (float32
unless ``jax_enable_x64``); ``reset`` and ``step`` then work under ``jax.jit``, ``jax.vmap``
and ``lax.scan``. A ``numpy.random.Generator`` runs the float64 numpy reference; it is
consumed in a fixed order (the draws of :func:`sample_reset` and :func:`sample_step_noise`),
so a seeded generator gives the same episode as ``FormationEnv.reset(seed=...)``.

All randomness of an episode comes from the key: the initial vehicle states (uniform boxes
of the scenario's team groups), the model uncertainty (drawn once per episode, kept in the
state), the initial ocean current (the current model's stationary draw), the initial
position jitter, and, at every step, the network's delay and loss draws and the current's
Gauss–Markov noise. The deterministic part of the step is :func:`step_from_noise`.

Actions are control-mode arrays ``(N, m + 1)`` in [−1, 1] (inputs scaled by each vehicle's
limits, padding ignored, last component: transmit if > 0); :func:`step_controls` takes
physical controls per group and the transmit flags instead (trigger mode with a pure base
controller). Episodes end as in ``FormationEnv``: ``terminated`` on any collision (if the
scenario says so) or when the new state leaves the float32 range (``info.finite`` False; the
observation and reward are then zeros), ``truncated`` at ``max_steps``. :func:`auto_reset`
replaces finished episodes by fresh ones (the auto-reset wrapper of vectorized training).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from auv_marl.comm import register_jax_pytrees as register_comm
from auv_marl.comm import sample_channel_noise
from auv_marl.dynamics import perturb_params
from auv_marl.dynamics import register_jax_pytrees as register_dynamics
from auv_marl.envs import core
from auv_marl.envs.build import CoreSpec, build_core_spec
from auv_marl.scenario import Scenario, load_scenario

FLOAT32_MAX = float(np.finfo(np.float32).max)
KEY_IMPL = "rbg"
"""PRNG implementation of :func:`prng_key` (XLA's RngBitGenerator). On CPU it gives the
batched step 1.8× the throughput of JAX's default threefry, whose per-step channel draws
are then about a third of the step (``bench/env_step.py`` prints both)."""


class EnvState(NamedTuple):
    """State of one episode (a pytree under JAX).

    Attributes:
        core: The simulation state (``envs.core.CoreState``).
        params: Per group, this episode's model parameters (model uncertainty applied); None
            when no group is uncertain (the nominal parameters of the spec are used).

    """

    core: core.CoreState
    params: tuple | None


class StepInfo(NamedTuple):
    """What a step computed besides the observation and reward (arrays of shape (N,) …)."""

    components: dict  # named reward terms, each (N,)
    terms: core.StepTerms  # true per-agent terms of the new state
    perception: core.Perception  # onboard information of the new state
    transmit: Any  # (N,) bool, the transmit decisions of the step
    finite: Any  # () bool: the new state is within the float32 range


class JaxRandom:
    """The part of ``numpy.random.Generator`` the episode draws from, over a JAX PRNG key.

    Every draw splits the key, so a sequence of draws is a pure function of the first key
    (usable under ``jit`` and ``vmap``).
    """

    def __init__(self, key: Any) -> None:
        import jax

        self._random = jax.random
        self._key = key

    def _next(self):
        self._key, sub = self._random.split(self._key)
        return sub

    def random(self, size=()):
        """Uniform draws on [0, 1) of shape ``size``."""
        return self._random.uniform(self._next(), _shape(size))

    def uniform(self, low=0.0, high=1.0, size=()):
        """Uniform draws on [low, high) of shape ``size`` (low, high broadcast)."""
        return self._random.uniform(self._next(), _shape(size), minval=low, maxval=high)

    def standard_normal(self, size=()):
        """Standard normal draws of shape ``size``."""
        return self._random.normal(self._next(), _shape(size))


def _shape(size) -> tuple:
    return (size,) if isinstance(size, int) else tuple(size)


def jax_namespace():
    """``(jax, jax.numpy)``, with every params and channel class registered as a pytree.

    JAX is imported here, on first use, so that numpy-only users of the env never import it.
    """
    import jax
    import jax.numpy as jnp

    register_dynamics()
    register_comm()
    return jax, jnp


def prng_key(seed: int, impl: str = KEY_IMPL):
    """A typed JAX PRNG key of ``impl`` (``"rbg"``, ``"threefry2x32"``, …) for ``seed``."""
    jax, _ = jax_namespace()
    return jax.random.key(seed, impl=impl)


def random_and_namespace(key: Any):
    """``(generator, xp)`` for a key.

    A numpy Generator gives itself and numpy; a JAX key (or a :class:`JaxRandom` over one)
    gives a JaxRandom and jax.numpy.
    """
    if isinstance(key, np.random.Generator):
        return key, np
    _, jnp = jax_namespace()
    return (key if isinstance(key, JaxRandom) else JaxRandom(key)), jnp


def build(scenario: str | Scenario, **overrides: Any) -> CoreSpec:
    """The static spec of a scenario (bundled name, YAML path or Scenario) for reset/step."""
    return build_core_spec(load_scenario(scenario, **overrides))


def sample_step_noise(spec: CoreSpec, random) -> core.CoreNoise:
    """One step's random draws: per channel its delay/loss uniforms, then the current's normals."""
    return core.CoreNoise(
        channels=tuple(
            sample_channel_noise(random, spec.n_followers + 1) for _ in spec.channels
        ),
        current=random.standard_normal(3),
    )


def sample_reset(spec: CoreSpec, random, xp) -> tuple:
    """Draw an episode start: ``(params per group or None, group states, current)``.

    Order of the draws: per group, its model uncertainty (``perturb_params``) then its initial
    pose box; then the initial current; then the initial position jitter.
    """
    params, states = [], []
    for group in spec.groups:
        if group.uncertainty > 0:
            params.append(perturb_params(group.params_nominal, group.uncertainty, group.count,
                                         random))
        else:
            params.append(group.params_nominal)
        if group.initial_states is not None:
            states.append(xp.array(group.initial_states))
        else:
            pose = random.uniform(group.initial_low, group.initial_high,
                                  (group.count, len(group.initial_low)))
            velocity = xp.broadcast_to(xp.asarray(group.initial_velocity),
                                       (group.count, len(group.initial_velocity)))
            states.append(xp.concatenate([pose, velocity], axis=1))
    current = xp.asarray(spec.initial_current)
    if spec.current_model is not None and hasattr(spec.current_model, "initial"):
        current = spec.current_model.initial(random, xp)
    if spec.scenario.initial_position_jitter > 0:
        draws = tuple(random.uniform(-1.0, 1.0, (g.count, len(g.position_index)))
                      for g in spec.groups)
        states = list(core.jitter_initial_positions(spec, tuple(states), draws, xp))
    uncertain = any(g.uncertainty > 0 for g in spec.groups)
    return (tuple(params) if uncertain else None), tuple(states), current


def reset(spec: CoreSpec, key: Any):
    """Start an episode: ``(EnvState, observations (N, obs_dim) float32)``."""
    random, xp = random_and_namespace(key)
    params, states, current = sample_reset(spec, random, xp)
    state = core.initial_state(spec, states, current, sample_step_noise(spec, random), xp)
    if xp is not np:  # fixed integer dtypes, so that the state is a lax.scan carry
        state = state._replace(step=xp.asarray(0, dtype=xp.int32),
                               last_transmit=xp.asarray(state.last_transmit, dtype=xp.int32))
    return EnvState(state, params), core.observe(spec, state, xp)


def episode_params(spec: CoreSpec, state: EnvState) -> tuple:
    """Per group, the model parameters of this episode."""
    if state.params is None:
        return tuple(g.params_nominal for g in spec.groups)
    return state.params


def split_actions(spec: CoreSpec, actions, xp):
    """(…, N, m + 1) control-mode actions → (controls per group in physical units, transmit)."""
    clipped = xp.minimum(xp.maximum(actions, -1.0), 1.0)
    controls = tuple(
        clipped[..., g.start : g.start + g.count, : g.model.input_dim] * xp.asarray(g.input_limit)
        for g in spec.groups
    )
    return controls, actions[..., -1] > 0


def step_from_noise(spec: CoreSpec, state: EnvState, controls: tuple, transmit, noise, xp):
    """The deterministic step: ``(state, obs, reward, terminated, truncated, StepInfo)``.

    Args:
        spec: Static scenario structure.
        state: Episode state at step k.
        controls: Per group, (n_g, input_dim_g) inputs in physical units (before saturation).
        transmit: (N,) bool, followers that broadcast at step k.
        noise: The step's ``core.CoreNoise`` (see :func:`sample_step_noise`).
        xp: Array namespace.

    """
    params = episode_params(spec, state)
    new = core.transition(spec, state.core, params, controls, transmit, noise, xp)
    perception = core.perceive(spec, new, xp)
    obs = core.observe(spec, new, xp, perception)
    terms = core.step_terms(spec, new, xp, perception)
    components = core.reward_components(spec, terms, new.applied, transmit, xp)
    reward = core.total_reward(spec, components, xp)
    finite = within_float32(new, xp)
    collided = xp.logical_and(xp.any(terms.collided), spec.scenario.terminate_on_collision)
    terminated = xp.logical_or(collided, xp.logical_not(finite))
    truncated = xp.logical_and(xp.logical_not(terminated), new.step >= spec.scenario.max_steps)
    obs = xp.where(finite, obs, xp.zeros_like(obs))
    reward = xp.where(finite, reward, xp.zeros_like(reward))
    info = StepInfo(components, terms, perception, transmit, finite)
    return EnvState(new, state.params), obs, reward, terminated, truncated, info


def step_controls(spec: CoreSpec, state: EnvState, controls: tuple, transmit, key: Any):
    """:func:`step_from_noise` with the step's noise drawn from ``key``."""
    random, xp = random_and_namespace(key)
    return step_from_noise(spec, state, controls, transmit, sample_step_noise(spec, random), xp)


def step(spec: CoreSpec, state: EnvState, actions, key: Any):
    """One step with control-mode actions (N, m + 1): see the module docstring."""
    _, xp = random_and_namespace(key)
    controls, transmit = split_actions(spec, xp.asarray(actions), xp)
    return step_controls(spec, state, controls, transmit, key)


def within_float32(state: core.CoreState, xp):
    """() bool: every vehicle and the leader state is finite in float32."""
    checks = [xp.all(xp.abs(x) <= FLOAT32_MAX) for x in state.groups]
    checks.append(xp.all(xp.abs(state.leader) <= FLOAT32_MAX))
    return xp.all(xp.stack(checks))


def auto_reset(spec: CoreSpec, state: EnvState, obs, done, key: Any):
    """Replace the episode by a fresh one from the JAX ``key`` where ``done``: ``(state, obs)``.

    ``done`` is a () bool; under ``jax.vmap`` every copy decides for itself. (A numpy loop
    simply calls :func:`reset` when an episode ends.)
    """
    jax, jnp = jax_namespace()
    fresh, fresh_obs = reset(spec, key)

    def pick(new, old):
        return jnp.where(jnp.reshape(done, (1,) * jnp.ndim(old)), new, old)

    return jax.tree_util.tree_map(pick, fresh, state), pick(fresh_obs, obs)


__all__ = [
    "EnvState",
    "JaxRandom",
    "StepInfo",
    "auto_reset",
    "build",
    "episode_params",
    "jax_namespace",
    "prng_key",
    "random_and_namespace",
    "reset",
    "sample_reset",
    "sample_step_noise",
    "split_actions",
    "step",
    "step_controls",
    "step_from_noise",
    "within_float32",
]
