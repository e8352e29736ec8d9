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
from auv_marl.envs.build import build_core_spec
from auv_marl.scenario import Scenario, load_scenario


class BatchedFormationEnv:
    """``n_envs`` copies of a scenario stepped together in JAX (control mode).

    Args:
        scenario: Bundled name, YAML path or Scenario.
        n_envs: Number of copies.
        seed: Base seed; copy ``e`` uses ``jax.random.fold_in(PRNGKey(seed), e)``.
        **overrides: Scenario overrides (see ``load_scenario``).

    Shapes: observations ``(n_envs, N, obs_dim)`` float32; actions ``(n_envs, N, m + 1)``
    in [-1, 1] (last component: transmit if > 0) in control mode, ``(n_envs, N, 1)`` with
    values 0/1 (transmit) in trigger mode, where ``base_controls(spec, state, jnp)`` computes
    the control inside the jitted step; rewards ``(n_envs, N)``; ``terminated``
    and ``truncated`` ``(n_envs,)`` bool (episode-level: the whole team ends together).

    """

    render_mode = None  # no rendering: FormationEnv renders an episode

    def __init__(
        self,
        scenario: str | Scenario = "training_small",
        n_envs: int = 64,
        seed: int = 0,
        action_mode: str = "control",
        base_controls: Any = None,
        **overrides: Any,
    ) -> None:
        if n_envs < 1:
            raise ValueError(f"n_envs: expected >= 1, got {n_envs}")
        if action_mode not in ("control", "trigger"):
            raise ValueError(f"action_mode: expected 'control' or 'trigger', got {action_mode!r}")
        if action_mode == "trigger" and base_controls is None:
            raise ValueError(
                "action_mode='trigger' needs base_controls(spec, state, xp) -> controls per "
                "group (a pure base controller, e.g. "
                "auv_marl.baselines.formation_pd.kinematic_formation_controls)"
            )
        jax, jnp = functional.jax_namespace()
        self._jax, self._jnp = jax, jnp
        self.action_mode = action_mode
        self.base_controls = base_controls
        self.scenario = load_scenario(scenario, **overrides)
        self.spec = build_core_spec(self.scenario)
        self.n_envs = n_envs
        self.n_agents = self.spec.n_followers
        self.agents = list(self.scenario.agent_names)
        self.obs_dim = self.spec.obs_dim
        self.action_dim = self.spec.max_input_dim + 1 if action_mode == "control" else 1
        self._key = jax.random.PRNGKey(seed)
        spec = self.spec
        self._reset_fn = jax.jit(jax.vmap(lambda key: functional.reset(spec, key)))
        self._step_fn = jax.jit(jax.vmap(self._step_one))
        self._reset_done_fn = jax.jit(
            jax.vmap(lambda s, o, d, k: functional.auto_reset(spec, s, o, d, k))
        )
        self._state = None

    def _step_one(self, state, key, actions):
        """One copy's step: ``(state, obs, reward, terminated, truncated)``."""
        spec = self.spec
        if self.action_mode == "trigger":
            controls = self.base_controls(spec, state.core, self._jnp)
            transmit = actions[..., 0] > 0.5
        else:
            controls, transmit = functional.split_actions(spec, actions, self._jnp)
        state, obs, reward, terminated, truncated, _ = functional.step_controls(
            spec, state, controls, transmit, key
        )
        return state, obs, reward, terminated, truncated

    # ---------------------------------------------------------------- public API
    def reset(self, seed: int | None = None):
        """Reset every copy; returns observations (n_envs, N, obs_dim) as a JAX array."""
        jax = self._jax
        if seed is not None:
            self._key = jax.random.PRNGKey(seed)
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
        return None if self._state is None else self._state.core

    @property
    def episode_state(self):
        """The batched ``functional.EnvState`` (core state and per-episode model parameters)."""
        return self._state
