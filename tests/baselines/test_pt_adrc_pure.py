"""The pure PT-ADRC controller: the ``pt_adrc`` Policy's law, on the host and under ``jax.jit``."""

import numpy as np
import pytest

from auv_marl import functional
from auv_marl.baselines.pt_adrc.policy import PTADRC
from auv_marl.baselines.pt_adrc.virtual_point import virtual_point
from auv_marl.baselines.pure import (
    PTADRCController,
    PureController,
    ZeroController,
    list_pure_controllers,
    make_pure_controller,
)
from auv_marl.envs.vector import BatchedFormationEnv
from auv_marl.rollout import scan_episode
from auv_marl.training.train import TrainConfig

SCENARIO = "pt_adrc_spiral_dive"


def _host_parity(episodes, name: str, steps: int) -> None:
    env, policy, state, policy_state, transmit = episodes(SCENARIO, name, name, steps, 0)
    for mine, reference in zip(state.core.groups, env.core_state.groups):
        np.testing.assert_array_equal(mine, reference)
    for mine, reference in zip(policy_state, policy.state):
        for a, b in zip(np.atleast_1d(mine), np.atleast_1d(reference)):
            np.testing.assert_array_equal(a, b)
    assert np.all(transmit) and np.all(policy_state.started)


def test_pure_pt_adrc_is_the_pt_adrc_policy(policy_and_pure_episodes):
    """The pure controller on ``functional.step_controls`` flies the Policy's episode, bit for bit.

    Its τ passes through the float32 action cast a Policy's actions get (the action space is
    float32; the pure controller hands over float64 controls). 600 steps cover the
    saturated transient, the start of the unpinned followers one step late (they hold no
    message at step 0: zero input) and the shortened FxTD sub-steps.
    """
    _host_parity(policy_and_pure_episodes, "pt_adrc", 600)


@pytest.mark.parametrize("name", ["adrc", "fixed_time"])
def test_pure_comparators_are_their_policies(name, policy_and_pure_episodes):
    _host_parity(policy_and_pure_episodes, name, 150)


def test_pt_adrc_pure_controllers_are_registered():
    assert {"pt_adrc", "adrc", "fixed_time"} <= set(list_pure_controllers())
    pure = make_pure_controller("pt_adrc", t_c=12.0)
    assert isinstance(pure, PureController) and isinstance(pure, PTADRCController)
    spec = functional.build(SCENARIO)
    assert pure.config(spec).gains.k_virtual == pytest.approx(
        np.pi / (PTADRC().h * 12.0 * 3.0))
    spec = functional.build("training_small")
    state, _ = functional.reset(spec, np.random.default_rng(0))
    with pytest.raises(ValueError, match="pt_adrc"):
        pure.init(spec, state, np)


def _final_errors(controller, keys, n_steps):
    jax, jnp = functional.jax_namespace()
    spec = functional.build(SCENARIO, initial_position_jitter=0.05)

    def record(state, policy_state, obs, reward, info):
        """The largest virtual-point error ‖η̄_i − δ_i − p_0‖ (the paper's formation error)."""
        t = state.core.step * spec.dt
        x1 = virtual_point(state.core.groups[0], PTADRC().ell, jnp) - spec.formation.offsets(
            t, 0.0, jnp)
        return jnp.max(jnp.linalg.norm(x1 - state.core.leader[:3], axis=-1))

    run = jax.jit(jax.vmap(lambda key: scan_episode(spec, controller, key, n_steps, record)))
    _, policy_state, errors, done = run(keys)
    return np.asarray(errors), np.asarray(done), policy_state




def test_jitted_pt_adrc_reduces_the_formation_error_over_keys():
    """``jax.jit(vmap(scan_episode))`` over 5 keys: finite, and better than zero input."""
    jax, _ = functional.jax_namespace()
    keys = jax.random.split(jax.random.PRNGKey(0), 5)
    n_steps = 1000  # 10 s: past T_p = 6√2 s
    errors, done, policy_state = _final_errors(make_pure_controller("pt_adrc"), keys, n_steps)
    zero, _, _ = _final_errors(ZeroController(), keys, n_steps)
    assert np.all(np.isfinite(errors)) and not np.any(done)
    assert np.all(np.asarray(policy_state.started))
    late = slice(n_steps // 2, None)
    assert np.all(errors[:, late].mean(axis=1) < 0.1 * zero[:, late].mean(axis=1))
    assert np.all(errors[:, int(8.5 / 0.01):] < 0.01), "below 0.01 m after T_p (float32)"


def test_pt_adrc_is_a_trigger_mode_base_controller():
    """``BatchedFormationEnv(action_mode="trigger", base_controller=pt_adrc)`` runs jitted:
    the learned trigger decides who broadcasts; followers start once they hold every
    neighbour's message, and the auto-reset restarts the controller."""
    env = BatchedFormationEnv(SCENARIO, n_envs=2, action_mode="trigger",
                              base_controller=make_pure_controller("pt_adrc"), max_steps=20)
    env.reset(seed=0)
    silent = np.zeros((2, env.n_agents, 1), dtype=np.float32)
    env.step(silent)
    started = np.asarray(env.base_controller_state.started)
    assert started[:, 0].all() and not started[:, 1:].any(), "only the pinned follower starts"
    for _ in range(18):
        obs, reward, terminated, truncated, _ = env.step(np.ones_like(silent))
        assert np.all(np.isfinite(np.asarray(obs))) and np.all(np.isfinite(np.asarray(reward)))
    assert np.asarray(env.base_controller_state.started).all()
    *_, truncated, _ = env.step(np.ones_like(silent))
    assert np.asarray(truncated).all()
    assert not np.asarray(env.base_controller_state.started).any(), "restarted with the episode"
    assert TrainConfig(scenario=SCENARIO, base_controller="pt_adrc").base_controller == "pt_adrc"
