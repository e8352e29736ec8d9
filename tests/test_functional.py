"""The functional env (auv_marl.functional): one reset and step under numpy and JAX."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import auv_marl
from auv_marl import functional
from auv_marl.baselines.formation_pd import kinematic_formation_controls


class RecordingRandom:
    """A numpy Generator that keeps every draw it makes, in order."""

    def __init__(self, seed):
        self._rng = np.random.default_rng(seed)
        self.draws = []

    def _keep(self, value):
        self.draws.append(np.asarray(value))
        return value

    def random(self, size=()):
        return self._keep(self._rng.random(size))

    def uniform(self, low=0.0, high=1.0, size=()):
        return self._keep(self._rng.uniform(low, high, size))

    def standard_normal(self, size=()):
        return self._keep(self._rng.standard_normal(size))


class ReplayRandom(functional.JaxRandom):
    """A JaxRandom that hands out recorded numpy draws (as jnp arrays) in order."""

    def __init__(self, draws):
        super().__init__(jax.random.PRNGKey(0))
        self._draws = list(draws)

    def _take(self, size):
        value = self._draws.pop(0)
        expected = (size,) if isinstance(size, int) else tuple(size)
        assert value.shape == expected, f"draw order differs: {value.shape} vs {expected}"
        return value

    def random(self, size=()):
        return self._take(size)

    def uniform(self, low=0.0, high=1.0, size=()):
        return self._take(size)

    def standard_normal(self, size=()):
        return self._take(size)


def _numpy_reset_draws(spec, seed):
    recorder = RecordingRandom(seed)
    params, states, current = functional.sample_reset(spec, recorder, np)
    functional.sample_step_noise(spec, recorder)
    return recorder.draws


@pytest.mark.parametrize("scenario", auv_marl.list_scenarios())
def test_reset_is_one_code_under_numpy_and_jax(scenario):
    """Given the same draws, the JAX reset gives the numpy reset: states, current, params.

    The draws are recorded from the numpy reset of seed 5 (with position jitter, so that draw
    is exercised too) and replayed into ``functional.reset`` under jax.numpy with x64.
    """
    spec = functional.build(scenario, initial_position_jitter=0.25)
    state_np, obs_np = functional.reset(spec, np.random.default_rng(5))
    draws = _numpy_reset_draws(spec, 5)
    with jax.enable_x64(True):

        def replayed_reset(draws):
            replay = ReplayRandom(draws)
            out = functional.reset(spec, replay)
            assert not replay._draws, "the JAX reset made fewer draws than the numpy one"
            return out

        state_j, obs_j = jax.jit(replayed_reset)(draws)
        leaves_np = jax.tree_util.tree_leaves(state_np)
        leaves_j = jax.tree_util.tree_leaves(state_j)
        assert len(leaves_np) == len(leaves_j)
        for a, b in zip(leaves_np, leaves_j):
            np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.asarray(obs_j), obs_np, atol=1e-6)
    uncertain = any(g.uncertainty > 0 for g in spec.groups)
    assert (state_np.params is not None) == uncertain


def test_jax_reset_draws_uncertainty_and_clipped_current_per_episode():
    """Each key is one episode: its own model uncertainty and a current within max_speed."""
    spec = functional.build("stress_hetero_16")
    keys = jax.random.split(jax.random.PRNGKey(0), 64)
    states, _ = jax.jit(jax.vmap(lambda k: functional.reset(spec, k)))(keys)
    speed = np.linalg.norm(np.asarray(states.core.current), axis=-1)
    limit = spec.current_model.max_speed
    assert np.all(speed <= limit * (1 + 1e-6)), f"max current speed {speed.max()} > {limit}"
    mass = np.asarray(jax.tree_util.tree_leaves(states.params[0])[0])
    assert mass.shape[0] == 64 and np.unique(mass[:, 0]).size == 64, "one draw per episode"
    # with σ = 0.05 and max_speed = 0.5 the clip rarely binds: the draws must spread
    assert np.std(np.asarray(states.core.current)[:, 0]) > 0.02


def _scan_rollout(spec, n_steps):
    def episode(key):
        key, reset_key = jax.random.split(key)
        state, obs = functional.reset(spec, reset_key)

        def body(carry, step_key):
            state, obs = carry
            action_key, env_key = jax.random.split(step_key)
            actions = jax.random.uniform(
                action_key, (spec.n_followers, spec.max_input_dim + 1), minval=-1, maxval=1
            )
            state, obs, reward, terminated, truncated, _ = functional.step(
                spec, state, actions, env_key
            )
            return (state, obs), (reward, terminated | truncated)

        (state, obs), (rewards, done) = jax.lax.scan(
            body, (state, obs), jax.random.split(key, n_steps)
        )
        return state, rewards, done

    return episode


def test_step_jits_vmaps_and_scans():
    """``lax.scan`` over ``step`` inside ``vmap`` inside ``jit``; the same key repeats exactly."""
    spec = functional.build("training_small")
    episodes = jax.jit(jax.vmap(_scan_rollout(spec, 30)))
    keys = jax.random.split(jax.random.PRNGKey(1), 4)
    state, rewards, done = episodes(keys)
    assert rewards.shape == (4, 30, spec.n_followers)
    assert np.all(np.asarray(state.core.step) == 30)
    assert np.all(np.isfinite(np.asarray(rewards)))
    assert not np.allclose(np.asarray(rewards)[0], np.asarray(rewards)[1]), "copies differ"
    again = episodes(keys)[1]
    np.testing.assert_array_equal(np.asarray(again), np.asarray(rewards))


def test_numpy_step_is_the_env_step():
    """``functional.step`` with a seeded Generator is ``FormationEnv`` with that seed."""
    env = auv_marl.make_env("lmi_spiral_delay")
    obs, _ = env.reset(seed=4)
    spec = env.spec_core
    rng = np.random.default_rng(4)
    state, obs_f = functional.reset(spec, rng)
    np.testing.assert_array_equal(obs_f, np.stack([obs[a] for a in env.possible_agents]))
    actions_rng = np.random.default_rng(0)
    for _ in range(40):
        actions = actions_rng.uniform(-1, 1, (spec.n_followers, spec.max_input_dim + 1))
        obs, rewards, *_ = env.step({a: actions[i] for i, a in enumerate(env.possible_agents)})
        state, obs_f, reward_f, terminated, truncated, _ = functional.step(spec, state, actions,
                                                                           rng)
        np.testing.assert_array_equal(obs_f, np.stack([obs[a] for a in env.possible_agents]))
        np.testing.assert_array_equal(reward_f, [rewards[a] for a in env.possible_agents])


def test_episode_ends_inside_jit():
    """Collision termination, truncation at max_steps and auto-reset, all traced."""
    spec = functional.build("training_small", max_steps=3)
    step = jax.jit(lambda s, a, k: functional.step(spec, s, a, k))
    auto = jax.jit(lambda s, o, d, k: functional.auto_reset(spec, s, o, d, k))
    state, obs = functional.reset(spec, jax.random.PRNGKey(0))
    zeros = jnp.zeros((spec.n_followers, spec.max_input_dim + 1))
    for k in range(3):
        state, obs, _, terminated, truncated, _ = step(state, zeros, jax.random.PRNGKey(k + 1))
    assert bool(truncated) and not bool(terminated)
    fresh, fresh_obs = auto(state, obs, truncated, jax.random.PRNGKey(9))
    assert int(fresh.core.step) == 0
    kept, _ = auto(state, obs, jnp.asarray(False), jax.random.PRNGKey(9))
    assert int(kept.core.step) == 3


def test_nonfinite_state_terminates_with_zero_observation():
    """A state beyond float32 ends the episode inside the step; obs and reward are zeros."""
    spec = functional.build("training_small")
    state, _ = functional.reset(spec, np.random.default_rng(0))
    groups = (np.full_like(state.core.groups[0], 1e39),) + state.core.groups[1:]
    state = state._replace(core=state.core._replace(groups=groups))
    actions = np.zeros((spec.n_followers, spec.max_input_dim + 1))
    with np.errstate(all="ignore"):
        _, obs, reward, terminated, truncated, info = functional.step(
            spec, state, actions, np.random.default_rng(1)
        )
    assert not info.finite and terminated and not truncated
    assert not obs.any() and not reward.any()


def test_pure_base_controller_in_jitted_trigger_step():
    """Trigger mode inside jit: the pure formation PD computes the control in the step."""
    spec = functional.build("training_small")

    def trigger_step(state, transmit, key):
        controls = kinematic_formation_controls(spec, state.core, jnp)
        return functional.step_controls(spec, state, controls, transmit, key)

    step = jax.jit(trigger_step)
    state, _ = functional.reset(spec, jax.random.PRNGKey(3))
    first = None
    for k in range(50):
        state, _, reward, *_ = step(state, jnp.ones(spec.n_followers, bool),
                                    jax.random.PRNGKey(k))
        first = reward if first is None else first
    assert float(jnp.mean(reward)) > float(jnp.mean(first)), "the PD closes the formation"
