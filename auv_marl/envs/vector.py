"""BatchedFormationEnv: ``n_envs`` copies of a scenario stepped together in JAX.

A thin shell over ``auv_marl.functional``: ``jax.vmap`` of ``functional.reset`` and
``functional.step_controls`` (the very code the numpy ``FormationEnv`` runs), jitted, one key
per copy. Episodes auto-reset with ``functional.auto_reset``, called (jitted) only on steps
where some copy ended; the observation that ended an episode is returned in
``final_observation``. Every episode draws its own initial states, current and model
uncertainty from its key. There is no rendering and no LocalView (use FormationEnv for
scripted policies).

Float precision follows JAX's default (float32) unless ``jax_enable_x64`` is on.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_marl import functional
from auv_marl.baselines.pure import PureController, list_pure_controllers
from auv_marl.envs.build import build_core_spec
from auv_marl.scenario import Scenario, load_scenario


class BatchedFormationEnv:
    """``n_envs`` copies of a scenario stepped together in JAX (control mode).

    Args:
        scenario: Bundled name, YAML path or Scenario.
        n_envs: Number of copies.
        seed: Base seed; copy ``e`` uses ``jax.random.fold_in`` of its key with ``e``.
        **overrides: Scenario overrides (see ``load_scenario``).

        action_mode: ``"control"`` or ``"trigger"``.
        base_controller: Trigger mode: the ``baselines.pure.PureController`` that computes
            the control inside the jitted step (its state is reset with each episode).
        key_impl: JAX PRNG implementation (``functional.KEY_IMPL`` by default).

    Shapes: observations ``(n_envs, N, obs_dim)`` float32; actions ``(n_envs, N, m + 1)``
    in [-1, 1] (last component: transmit if > 0) in control mode, ``(n_envs, N, 1)`` with
    values 0/1 (transmit) in trigger mode; rewards ``(n_envs, N)``; ``terminated``
    and ``truncated`` ``(n_envs,)`` bool (episode-level: the whole team ends together).

    """

    render_mode = None  # no rendering: FormationEnv renders an episode

    def __init__(
        self,
        scenario: str | Scenario = "training_small",
        n_envs: int = 64,
        seed: int = 0,
        action_mode: str = "control",
        base_controller: Any = None,
        key_impl: str = functional.KEY_IMPL,
        **overrides: Any,
    ) -> None:
        if n_envs < 1:
            raise ValueError(f"n_envs: expected >= 1, got {n_envs}")
        if action_mode not in ("control", "trigger"):
            raise ValueError(f"action_mode: expected 'control' or 'trigger', got {action_mode!r}")
        if action_mode == "trigger" and not isinstance(base_controller, PureController):
            raise ValueError(
                "action_mode='trigger' needs base_controller, a pure controller "
                f"(auv_marl.baselines.pure: {', '.join(list_pure_controllers())}); got "
                f"{base_controller!r}"
            )
        jax, jnp = functional.jax_namespace()
        self._jax, self._jnp = jax, jnp
        self.action_mode = action_mode
        self.base_controller = base_controller
        self.scenario = load_scenario(scenario, **overrides)
        self.spec = build_core_spec(self.scenario)
        self.n_envs = n_envs
        self.n_agents = self.spec.n_followers
        self.agents = list(self.scenario.agent_names)
        self.obs_dim = self.spec.obs_dim
        self.action_dim = self.spec.max_input_dim + 1 if action_mode == "control" else 1
        self.key_impl = key_impl
        self._key = functional.prng_key(seed, key_impl)
        self._reset_fn = jax.jit(jax.vmap(self._reset_one))
        self._step_fn = jax.jit(jax.vmap(self._step_one))
        self._reset_done_fn = jax.jit(jax.vmap(self._reset_where))
        self._state = None

    def _policy_init(self, state):
        if self.base_controller is None:
            return ()
        return self.base_controller.init(self.spec, state, self._jnp)

    def _reset_one(self, key):
        """One copy's fresh episode: ``((state, base-controller state), obs)``."""
        state, obs = functional.reset(self.spec, key)
        return (state, self._policy_init(state)), obs

    def _reset_where(self, carry, obs, done, key):
        """``functional.auto_reset`` of one copy, the base controller restarted with it."""
        state, policy_state = carry
        state, obs = functional.auto_reset(self.spec, state, obs, done, key)
        fresh = self._policy_init(state)
        policy_state = self._jax.tree_util.tree_map(
            lambda new, old: self._jnp.where(done, new, old), fresh, policy_state)
        return (state, policy_state), obs

    def _step_one(self, carry, key, actions):
        """One copy's step: ``(carry, obs, reward, terminated, truncated)``.

        The carry is ``(functional.EnvState, base-controller state)``.
        """
        state, policy_state = carry
        spec, jnp = self.spec, self._jnp
        if self.action_mode == "trigger":
            key, control_key = self._jax.random.split(key)
            controls, _, policy_state = self.base_controller.act(
                spec, state, policy_state, control_key, jnp)
            transmit = actions[..., 0] > 0.5
        else:
            controls, transmit = functional.split_actions(spec, actions, jnp)
        state, obs, reward, terminated, truncated, _ = functional.step_controls(
            spec, state, controls, transmit, key
        )
        return (state, policy_state), obs, reward, terminated, truncated

    # ---------------------------------------------------------------- public API
    def reset(self, seed: int | None = None):
        """Reset every copy; returns observations (n_envs, N, obs_dim) as a JAX array."""
        jax = self._jax
        if seed is not None:
            self._key = functional.prng_key(seed, self.key_impl)
        self._key, sub = jax.random.split(self._key)
        keys = jax.vmap(lambda e: jax.random.fold_in(sub, e))(self._jnp.arange(self.n_envs))
        self._state, obs = self._reset_fn(keys)
        return obs

    def step(self, actions):
        """Step every copy (auto-reset). Returns ``(obs, reward, terminated, truncated, info)``.

        ``info["final_observation"]`` holds each copy's last observation of the step (the
        terminal one where the copy just ended).
        """
        jax, jnp = self._jax, self._jnp
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        actions = jnp.asarray(actions, dtype=jnp.float32)
        expected = (self.n_envs, self.n_agents, self.action_dim)
        if actions.shape != expected:
            raise ValueError(f"actions: shape {actions.shape}, expected {expected}")
        if not bool(jnp.all(jnp.isfinite(actions))):
            raise ValueError("actions: contain NaN or inf")
        if self.action_mode == "trigger" and not bool(jnp.all((actions == 0) | (actions == 1))):
            bad = np.argwhere(~np.isin(np.asarray(actions), (0.0, 1.0)))[0]
            raise ValueError(
                f"actions: trigger actions must be 0 or 1, got "
                f"{float(np.asarray(actions)[tuple(bad)])} at (env, agent) = "
                f"({bad[0]}, {bad[1]})"
            )
        self._key, k_step, k_reset = jax.random.split(self._key, 3)
        keys = jax.random.split(k_step, self.n_envs)
        state, final_obs, reward, terminated, truncated = self._step_fn(self._state, keys, actions)
        done = np.asarray(terminated) | np.asarray(truncated)
        obs = final_obs
        if done.any():  # auto-reset only when some copy ended: most steps skip this work
            reset_keys = jax.random.split(k_reset, self.n_envs)
            state, obs = self._reset_done_fn(state, final_obs, jnp.asarray(done), reset_keys)
        self._state = state
        return obs, reward, terminated, truncated, {"final_observation": final_obs}

    @property
    def state(self):
        """The batched core state (``CoreState`` pytree with a leading env axis)."""
        return None if self._state is None else self._state[0].core

    @property
    def episode_state(self):
        """The batched ``functional.EnvState`` (core state and per-episode model parameters)."""
        return None if self._state is None else self._state[0]

    @property
    def base_controller_state(self):
        """The batched state of the trigger-mode base controller (``()`` if none)."""
        return None if self._state is None else self._state[1]
