"""Views: the agents' onboard information batched over agents; LocalView is its slice."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import auv_marl
from auv_marl import functional
from auv_marl.envs import core
from auv_marl.envs.views import batched_views, link_tables


@pytest.mark.parametrize("scenario", ["lmi_spiral_delay", "empc_obstacles", "stress_hetero_16"])
def test_local_views_are_slices_of_the_batched_views(scenario, helpers):
    env = auv_marl.make_env(scenario)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(15):
        env.step(helpers.sample_actions(env, rng))
    views = batched_views(env.spec_core, env.core_state, env._obs)
    for view in env.local_views().values():
        i = view.index
        np.testing.assert_array_equal(view.position, views.positions[i])
        np.testing.assert_array_equal(view.desired_position, views.desired_position[i])
        np.testing.assert_array_equal(view.desired_velocity, views.desired_velocity[i])
        assert view.leader_heading == views.leader_heading[i]
        assert view.steps_since_transmit == views.steps_since_transmit[i]
        for held, messages in zip(views.messages, view.messages.values()):
            k = len(messages.senders)
            np.testing.assert_array_equal(messages.payload, held.payload[i, :k])
            np.testing.assert_array_equal(messages.age_steps, held.age_steps[i, :k])


def test_batched_views_trace_under_jit():
    """The same function under jax.jit (x64) gives the numpy views."""
    spec = functional.build("lmi_spiral_delay")
    state, obs = functional.reset(spec, np.random.default_rng(3))
    expected = batched_views(spec, state.core, obs)
    links = link_tables(spec)
    with jax.enable_x64(True):
        traced = jax.jit(lambda s, o: batched_views(spec, s, o, core.perceive(spec, s, jnp),
                                                    links, jnp))(
            jax.tree_util.tree_map(jnp.asarray, state.core), jnp.asarray(obs))
        for a, b in zip(jax.tree_util.tree_leaves(expected), jax.tree_util.tree_leaves(traced)):
            np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-12, atol=1e-12)
