"""The closed-loop engine: the host loop with hooks and the compiled lax.scan loop."""

import jax
import jax.numpy as jnp
import numpy as np

import auv_marl
from auv_marl import functional
from auv_marl.baselines import make_policy
from auv_marl.baselines.pure import FormationPDController, ZeroController
from auv_marl.rollout import FrameRecorder, TrajectoryRecorder, run_episode, scan_episode


def test_host_loop_hooks_see_every_step():
    env = auv_marl.make_env("training_small", render_mode="rgb_array")
    trajectory, frames = TrajectoryRecorder(env), FrameRecorder()
    metrics = run_episode(env, make_policy("formation_pd"), seed=2, steps=12,
                          hooks=[trajectory, frames])
    assert metrics["steps"] == 12
    assert 0 < metrics["policy_wall_time_s"] < metrics["wall_time_s"]
    assert len(trajectory.data["positions"]) == 12 and len(frames.frames) == 12
    assert trajectory.data["time"][-1] == 12 * env.scenario.dt
    np.testing.assert_array_equal(trajectory.data["positions"][-1][0],
                                  env.core_state.groups[0][0, :3])
    assert frames.frames[0].ndim == 3 and frames.frames[0].dtype == np.uint8


_pd = FormationPDController()




_zero = ZeroController()


def _final_error(spec, act, keys, steps):
    def one(key):
        _, _, errors, done = scan_episode(
            spec, act, key, steps,
            record=lambda state, policy_state, obs, reward, info: jnp.mean(
                info.terms.formation_error))
        return errors[-1], done

    return jax.jit(jax.vmap(one))(keys)


def test_scan_loop_runs_a_pure_controller_over_many_episodes():
    """Ten perturbed episodes in one compiled call: the PD closes the formation in each, a
    zero controller in none (so the measured claim depends on the controller)."""
    spec = functional.build("training_small")
    keys = jax.random.split(jax.random.PRNGKey(0), 10)
    pd_error, _ = _final_error(spec, _pd, keys, 150)
    zero_error, _ = _final_error(spec, _zero, keys, 150)
    pd_error, zero_error = np.asarray(pd_error), np.asarray(zero_error)
    assert np.mean(pd_error < 0.5 * zero_error) >= 0.9, (pd_error, zero_error)


def test_scan_loop_freezes_the_state_after_the_episode_ends():
    spec = functional.build("training_small", max_steps=5)
    state, _, rewards, done = jax.jit(
        lambda k: scan_episode(spec, _pd, k, 8))(jax.random.PRNGKey(1))
    assert np.asarray(done).tolist() == [False] * 4 + [True] * 4
    assert int(state.core.step) == 5
