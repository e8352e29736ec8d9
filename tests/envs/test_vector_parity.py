"""Parity of the batched JAX core with the numpy reference (same transition code)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import auv_marl
from auv_marl.comm import sample_channel_noise
from auv_marl.envs import core
from auv_marl.envs.vector import BatchedFormationEnv
from auv_marl.functional import EnvState, split_actions, step_from_noise

PARITY_STEPS = 500


def _jitted_core_step(spec, params):
    """jit of ``functional.step_from_noise`` on a core state: ``(core state, observation)``."""

    def core_step(state, actions, noise):
        episode, obs, *_ = step_from_noise(spec, EnvState(state, params),
                                           *split_actions(spec, actions, jnp), noise, jnp)
        return episode.core, obs

    return core_step


def _leaves(tree):
    return [np.asarray(x, dtype=float) for x in jax.tree_util.tree_leaves(tree)]


@pytest.mark.parametrize("scenario", ["drpsc_auv_usv", "lmi_spiral_delay"])
def test_vmapped_jax_core_matches_numpy_for_500_steps(scenario):
    """Two envs stepped by vmap(jit) stay within 1e-5 of the numpy core, given the same noise."""
    with jax.enable_x64(True):
        env = auv_marl.make_env(scenario)
        env.reset(seed=3)
        spec = env.spec_core
        params = env.episode_params
        rng = np.random.default_rng(7)
        states_np = [env.core_state, env.core_state]
        state_j = jax.tree_util.tree_map(
            lambda a, b: jnp.stack([jnp.asarray(a), jnp.asarray(b)]), env.core_state, env.core_state
        )
        step_j = jax.jit(jax.vmap(_jitted_core_step(spec, params)))
        worst = 0.0
        for _ in range(PARITY_STEPS):
            actions = rng.uniform(-1.2, 1.2, (2, spec.n_followers, spec.max_input_dim + 1))
            noises = [
                core.CoreNoise(
                    tuple(sample_channel_noise(rng, spec.n_followers + 1) for _ in spec.channels),
                    rng.standard_normal(3),
                )
                for _ in range(2)
            ]
            for e in range(2):
                controls, transmit = split_actions(spec, actions[e], np)
                states_np[e] = core.transition(
                    spec, states_np[e], params, controls, transmit, noises[e], np
                )
            noise_j = jax.tree_util.tree_map(lambda a, b: jnp.stack([a, b]), *noises)
            state_j, _ = step_j(state_j, jnp.asarray(actions), noise_j)
            for e in range(2):
                mine = _leaves(jax.tree_util.tree_map(lambda x, e=e: x[e], state_j))
                for a, b in zip(_leaves(states_np[e]), mine):
                    worst = max(worst, float(np.max(np.abs(a - b), initial=0.0)))
        assert worst < 1e-5, f"{scenario}: max |numpy − jax| over {PARITY_STEPS} steps = {worst}"
        obs_np = core.observe(spec, states_np[0], np)
        obs_j = np.asarray(core.observe(spec, jax.tree_util.tree_map(lambda x: x[0], state_j), jnp))
        np.testing.assert_allclose(obs_np, obs_j, atol=1e-5)


FLOAT32_STEPS = 100


@pytest.mark.parametrize("scenario", auv_marl.list_scenarios())
def test_float32_jax_core_delivers_the_same_messages_as_numpy(scenario):
    """JAX's default float32 (where policies train) sees the env of the numpy float64 one.

    Same start, actions and channel noise: every integer/bool leaf of the state (message
    send and arrival steps, deliveries, losses, transmissions, burst states) is equal at every
    step, and every float leaf stays within float32 accumulation (relative 1e-4). The random
    controls are mild (±0.3 of the limits) so that no 5-DOF AUV pitches through θ = ±π/2,
    where ψ̇ = r / cos θ amplifies any rounding difference (checked below, so the test cannot
    pass on a trajectory that left the well-conditioned region).
    """
    env = auv_marl.make_env(scenario)
    env.reset(seed=3)
    spec, params = env.spec_core, env.episode_params
    rng = np.random.default_rng(7)
    state_np = env.core_state
    state_j = jax.tree_util.tree_map(jnp.asarray, state_np)
    step_j = jax.jit(_jitted_core_step(spec, params))
    worst_float, worst_obs = 0.0, 0.0
    for k in range(FLOAT32_STEPS):
        actions = rng.uniform(-0.3, 0.3, (spec.n_followers, spec.max_input_dim + 1))
        actions[:, -1] = rng.uniform(-1.0, 1.0, spec.n_followers)  # transmit about half the time
        noise = core.CoreNoise(
            tuple(sample_channel_noise(rng, spec.n_followers + 1) for _ in spec.channels),
            rng.standard_normal(3),
        )
        state_np = core.transition(spec, state_np, params, *split_actions(spec, actions, np),
                                   noise, np)
        state_j, observation = step_j(state_j, jnp.asarray(actions, jnp.float32),
                                      jax.tree_util.tree_map(jnp.asarray, noise))
        assert observation.dtype == jnp.float32
        for path_a, b in zip(jax.tree_util.tree_flatten_with_path(state_np)[0],
                             jax.tree_util.tree_leaves(state_j)):
            path, a = path_a
            a, b = np.asarray(a), np.asarray(b)
            if a.dtype.kind == "f":
                worst_float = max(worst_float,
                                  float(np.max(np.abs(a - b) / (1.0 + np.abs(a)), initial=0.0)))
            else:
                assert np.array_equal(a, b), (
                    f"{scenario} step {k}: {jax.tree_util.keystr(path)} differs "
                    f"(float32 vs float64) at {np.argwhere(a != b)[:3].tolist()}")
        worst_obs = max(worst_obs, float(np.max(np.abs(
            core.observe(spec, state_np, np) - np.asarray(observation)))))
    assert worst_float < 1e-4, f"{scenario}: relative float32 drift {worst_float:.2e}"
    assert worst_obs < 1e-3, f"{scenario}: observation drift {worst_obs:.2e}"
    for group, gspec in zip(state_np.groups, spec.groups):
        if gspec.pose5_index[3] is not None and gspec.model.name != "double_integrator_auv":
            assert np.max(np.abs(np.asarray(group)[:, gspec.pose5_index[3]])) < 1.3


def test_jax_backend_env_reproduces_numpy_env_rollout():
    """FormationEnv(backend='jax') under x64 follows the numpy env step by step."""
    with jax.enable_x64(True):
        envs = [auv_marl.make_env("training_small", backend=b) for b in ("numpy", "jax")]
        [e.reset(seed=11)[0] for e in envs]
        rng = np.random.default_rng(5)
        for _ in range(100):
            actions = {a: rng.uniform(-1, 1, 5).astype(np.float32) for a in envs[0].agents}
            out = [e.step(actions) for e in envs]
            for a in actions:
                np.testing.assert_allclose(out[0][0][a], out[1][0][a], atol=1e-5)
                assert out[0][1][a] == pytest.approx(out[1][1][a], abs=1e-6)


def test_batched_env_auto_resets_and_copies_differ():
    env = BatchedFormationEnv("training_small", n_envs=4, seed=0, max_steps=5)
    obs = np.asarray(env.reset())
    assert obs.shape == (4, 3, env.obs_dim) and obs.dtype == np.float32
    start = np.asarray(env.state.groups[0])
    assert not np.allclose(start[0], start[1]), "copies must start from different random states"
    actions = np.zeros((4, 3, env.action_dim), dtype=np.float32)
    for _k in range(5):
        obs, reward, terminated, truncated, info = env.step(actions)
    assert np.all(np.asarray(truncated)), "max_steps=5 must truncate every copy at step 5"
    assert np.all(np.asarray(env.state.step) == 0), "truncated copies must auto-reset"
    assert not np.allclose(np.asarray(env.state.groups[0]), start), "reset copies redraw states"
    assert np.all(np.isfinite(np.asarray(info["final_observation"])))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((4, 3, 2)))
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.full((4, 3, env.action_dim), np.nan))


def test_batched_trigger_actions_must_be_0_or_1():
    from auv_marl.baselines.pure import FormationPDController

    env = BatchedFormationEnv("training_small", n_envs=2, seed=0, action_mode="trigger",
                              base_controller=FormationPDController())
    env.reset()
    actions = np.ones((2, 3, 1), np.float32)
    actions[1, 2, 0] = 7.0
    with pytest.raises(ValueError, match=r"must be 0 or 1, got 7.0 at \(env, agent\) = \(1, 2\)"):
        env.step(actions)
    env.step(np.ones((2, 3, 1), np.float32))


def test_float32_trace_after_an_x64_trace_of_the_same_spec():
    """Cached numpy gather indices must not reach a float32 trace as int64 arrays.

    JAX keeps the array it made from a numpy constant; one made while ``jax.enable_x64`` was
    on (the DRPSC loop runs under it) is int64 and broke every later float32 step.
    """
    env = auv_marl.make_env("pt_adrc_spiral_dive")
    env.reset(seed=0)
    spec, state = env.spec_core, env.core_state
    messages = lambda s: core.group_messages(spec, s, jnp)  # noqa: E731
    with jax.enable_x64(True):
        wide = jax.jit(messages)(jax.tree_util.tree_map(jnp.asarray, state))
    narrow = jax.jit(messages)(jax.tree_util.tree_map(jnp.asarray, state))
    assert narrow.dtype == jnp.float32
    np.testing.assert_allclose(np.asarray(narrow), np.asarray(wide), rtol=1e-6, atol=1e-5)
