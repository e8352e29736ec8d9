"""The batched JAX core: the same pure transition as FormationEnv, jitted and vmapped.

``BatchedFormationEnv`` steps ``n_envs`` copies of one scenario in a single jitted call
(``jax.vmap`` over the env axis of ``core.transition`` / ``core.observe`` /
``core.step_terms`` / ``core.reward_components`` — the very functions the numpy env runs).
Randomness comes from ``jax.random`` (one key per env); each copy starts from its own seed.
Episodes auto-reset: a copy that terminates or truncates is reset before ``step`` returns
(a second jitted call, made only on steps where some copy ended), and the observation that
ended its episode is returned in ``final_observation``.

Differences from the numpy env, by design: the per-episode model-uncertainty draw is made
once per copy at construction (numpy, seeded) and kept across auto-resets; there is no
rendering and no LocalView (use FormationEnv for scripted policies).

``make_jax_step(spec)`` gives the jitted single-env step used by ``FormationEnv(backend="jax")``.

Float precision follows JAX's default (float32) unless ``jax_enable_x64`` is on; the
numpy/JAX parity test runs with x64 enabled.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from auv_marl.envs import core
from auv_marl.envs.build import CoreSpec, build_core_spec
from auv_marl.scenario import Scenario, load_scenario


def _jax():
    import jax
    import jax.numpy as jnp

    from auv_marl.comm import register_jax_pytrees as register_comm
    from auv_marl.dynamics import register_jax_pytrees as register_dynamics

    register_dynamics()
    register_comm()
    return jax, jnp


class StepOutput(NamedTuple):
    """What one env step produces (single env; leading env axis when batched)."""

    state: Any
    observation: Any  # (N, obs_dim) float32
    reward: Any  # (N,) sum of the reward components
    components: Any  # dict name -> (N,)
    terms: Any  # core.StepTerms
    finite: Any  # () bool: the new state is finite


def _step_output(spec: CoreSpec, state, params, controls, transmit, noise, xp) -> StepOutput:
    new = core.transition(spec, state, params, controls, transmit, noise, xp)
    obs = core.observe(spec, new, xp)
    terms = core.step_terms(spec, new, xp)
    components = core.reward_components(spec, terms, new.applied, transmit, xp)
    reward = core.total_reward(spec, components, xp)
    finite = xp.all(
        xp.stack([xp.all(xp.isfinite(x)) for x in new.groups] + [xp.all(xp.isfinite(new.leader))])
    )
    return StepOutput(new, obs, reward, components, terms, finite)


def make_jax_step(spec: CoreSpec):
    """Jitted single-env ``(state, params, controls, transmit, noise) -> StepOutput``."""
    jax, jnp = _jax()

    def step(state, params, controls, transmit, noise):
        return _step_output(spec, state, params, controls, transmit, noise, jnp)

    return jax.jit(step)


def split_actions(spec: CoreSpec, actions, xp):
    """(…, N, m + 1) control-mode actions → (controls per group in physical units, transmit)."""
    clipped = xp.clip(actions, -1.0, 1.0)
    controls = tuple(
        clipped[..., g.start : g.start + g.count, : g.model.input_dim] * xp.asarray(g.input_limit)
        for g in spec.groups
    )
    return controls, actions[..., -1] > 0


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

    render_mode = None  # no rendering here: ``render_copy`` draws one copy's state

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
        jax, jnp = _jax()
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
        self.params = self._draw_params(seed)
        self._key = jax.random.PRNGKey(seed)
        self._reset_fn = jax.jit(jax.vmap(self._reset_one))
        self._step_fn = jax.jit(jax.vmap(self._step_one))
        self._step_shared = jax.jit(jax.vmap(lambda s, k, a: self._step_one(s, k, None, a)))
        self._reset_done_fn = jax.jit(self._reset_done)
        self._state = None
        self._steps = None

    # ---------------------------------------------------------------- pure pieces
    def _draw_params(self, seed: int):
        from auv_marl.dynamics import perturb_params

        jnp = self._jnp
        rng = np.random.default_rng(seed)
        per_env = []
        for _ in range(self.n_envs):
            per_env.append(
                tuple(
                    perturb_params(g.params_nominal, g.uncertainty, g.count, rng)
                    if g.uncertainty
                    else g.params_nominal
                    for g in self.spec.groups
                )
            )
        if all(g.uncertainty == 0 for g in self.spec.groups):
            return None  # shared nominal params: closed over, not vmapped
        return self._jax.tree_util.tree_map(lambda *xs: jnp.stack(xs), *per_env)

    def _params_or_nominal(self, params):
        return tuple(g.params_nominal for g in self.spec.groups) if params is None else params

    def _initial_state(self, key):
        jax, jnp = self._jax, self._jnp
        spec = self.spec
        keys = jax.random.split(key, len(spec.groups) + 1)
        states = []
        for group, k in zip(spec.groups, keys[1:]):
            if group.initial_states is not None:
                states.append(jnp.asarray(group.initial_states))
            else:
                low, high = jnp.asarray(group.initial_low), jnp.asarray(group.initial_high)
                pose = low + (high - low) * jax.random.uniform(k, (group.count, low.shape[0]))
                vel = jnp.broadcast_to(
                    jnp.asarray(group.initial_velocity),
                    (group.count, group.initial_velocity.shape[0]),
                )
                states.append(jnp.concatenate([pose, vel], axis=1))
        current = jnp.asarray(spec.initial_current)
        if spec.current_model is not None and hasattr(spec.current_model, "sigma"):
            current = current + spec.current_model.sigma * jax.random.normal(
                jax.random.fold_in(keys[0], 1), (3,)
            )
        if spec.scenario.initial_position_jitter > 0:
            jitter_keys = jax.random.split(jax.random.fold_in(keys[0], 2), len(spec.groups))
            draws = tuple(
                jax.random.uniform(k, (g.count, len(g.position_index)), minval=-1.0, maxval=1.0)
                for g, k in zip(spec.groups, jitter_keys)
            )
            states = list(core.jitter_initial_positions(spec, tuple(states), draws, jnp))
        state = core.initial_state(spec, tuple(states), current, self._noise(keys[0]), jnp)
        return state._replace(
            step=jnp.asarray(0, dtype=jnp.int32),
            last_transmit=jnp.asarray(state.last_transmit, dtype=jnp.int32),
        )

    def _noise(self, key):
        from auv_marl.comm import sample_channel_noise_jax

        jax = self._jax
        keys = jax.random.split(key, len(self.spec.channels) + 1)
        return core.CoreNoise(
            channels=tuple(
                sample_channel_noise_jax(k, self.spec.n_followers + 1) for k in keys[1:]
            ),
            current=jax.random.normal(keys[0], (3,)),
        )

    def _reset_one(self, key):
        state = self._initial_state(key)
        return state, core.observe(self.spec, state, self._jnp)

    def _step_one(self, state, key, params, actions):
        jnp = self._jnp
        spec = self.spec
        if self.action_mode == "trigger":
            controls = self.base_controls(spec, state, jnp)
            transmit = actions[..., 0] > 0.5
        else:
            controls, transmit = split_actions(spec, actions, jnp)
        out = _step_output(
            spec,
            state,
            self._params_or_nominal(params),
            controls,
            transmit,
            self._noise(key),
            jnp,
        )
        collided = jnp.any(out.terms.collided) & spec.scenario.terminate_on_collision
        terminated = collided | ~out.finite
        truncated = (~terminated) & (out.state.step >= spec.scenario.max_steps)
        safe_obs = jnp.where(out.finite, out.observation, 0.0).astype(jnp.float32)
        reward = jnp.where(out.finite, out.reward, 0.0)
        return out.state, safe_obs, reward, terminated, truncated

    def _reset_done(self, state, obs, done, keys):
        """Replace the copies flagged ``done`` by fresh episodes (vmapped, jitted)."""
        jnp = self._jnp
        fresh, fresh_obs = self._jax.vmap(self._reset_one)(keys)

        def pick(new, old):
            mask = jnp.reshape(done, done.shape + (1,) * (old.ndim - 1))
            return jnp.where(mask, new, old)

        merged = self._jax.tree_util.tree_map(pick, fresh, state)
        return merged, pick(fresh_obs, obs)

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
        if self.params is None:
            result = self._step_shared(self._state, keys, actions)
        else:
            result = self._step_fn(self._state, keys, self.params, actions)
        state, final_obs, reward, terminated, truncated = result
        done = np.asarray(terminated) | np.asarray(truncated)
        obs = final_obs
        if done.any():  # auto-reset only when some copy ended: most steps skip this work
            reset_keys = jax.random.split(k_reset, self.n_envs)
            state, obs = self._reset_done_fn(state, final_obs, jnp.asarray(done), reset_keys)
        self._state = state
        return obs, reward, terminated, truncated, {"final_observation": final_obs}

    @property
    def state(self):
        """The batched core state (pytree with a leading env axis)."""
        return self._state
