"""Tiny end-to-end training runs: the native JAX VecEnv, SuperSuit route, PPO, resume."""

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO  # noqa: E402

import auv_marl  # noqa: E402
from auv_marl.baselines.pure import FormationPDController  # noqa: E402
from auv_marl.training.jax_vec_env import JaxFormationVecEnv  # noqa: E402
from auv_marl.training.train import (  # noqa: E402
    PPOConfig,
    TrainConfig,
    load_train_config,
    make_vec_env,
    supersuit_vec_env,
    train,
)


def _vec(n_envs=2, max_steps=6):
    return JaxFormationVecEnv("training_small", n_envs=n_envs, seed=0, action_mode="trigger",
                              base_controller=FormationPDController(), max_steps=max_steps)


def test_jax_vec_env_rows_truncation_and_terminal_observation():
    vec = _vec()
    obs = vec.reset()
    assert vec.num_envs == 2 * 3 and obs.shape == (6, vec.observation_space.shape[0])
    for step in range(6):
        vec.step_async(np.ones(6, dtype=int))
        obs, rewards, dones, infos = vec.step_wait()
        assert rewards.shape == (6,) and np.all(np.isfinite(rewards))
        if step < 5:
            assert not dones.any()
    assert dones.all(), "max_steps=6 truncates every copy at the 6th step"
    for info in infos:
        assert info["TimeLimit.truncated"] is True, "a timeout must bootstrap"
        assert info["terminal_observation"].shape == obs.shape[1:]
    assert not np.allclose(infos[0]["terminal_observation"], obs[0]), "next obs is the reset one"


def test_paper_controller_as_the_jitted_base_controller(tmp_path):
    """``base_controller: drpsc`` in a train config: the [DRPSC] team controller runs inside
    the jitted trigger-mode step, its state (PTSO, METM counters) restarts with each episode."""
    config = TrainConfig(scenario="drpsc_auv_usv", base_controller="drpsc", n_envs=2,
                         log_dir=str(tmp_path), overrides={"max_steps": 30})
    vec = make_vec_env(config)
    vec.reset()
    batched = vec.venv.batched
    for step in range(30):
        vec.step_async(np.zeros(vec.num_envs, dtype=int))
        obs, rewards, dones, _ = vec.step_wait()
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rewards))
        if step == 28:
            counts = [np.asarray(t.count) for t in batched.base_controller_state.trigger]
    assert dones.all(), "max_steps = 30 ends every copy"
    assert all(c.sum() > 0 for c in counts), "the actuator triggers fired during the episode"
    fresh = [np.asarray(t.count) for t in batched.base_controller_state.trigger]
    assert all(not c.any() for c in fresh), "the auto-reset restarts the base controller"
    with pytest.raises(ValueError, match="base_controller: expected one of"):
        TrainConfig(base_controller="pt_adrc_typo")


def test_jax_vec_env_team_reward_is_shared_and_transmission_matters():
    vec = _vec(max_steps=200)
    vec.reset()
    totals = {}
    for value in (0, 1):
        vec.seed(3)
        vec.reset()
        total = np.zeros(6)
        for _ in range(120):
            vec.step_async(np.full(6, value))
            total += vec.step_wait()[1]
        totals[value] = total
    shared = totals[1].reshape(2, 3)
    assert np.allclose(shared, shared[:, :1]), "team_share = 1: every agent gets the team reward"
    assert totals[1].sum() > totals[0].sum(), "never transmitting must cost formation accuracy"


def test_ppo_trains_saves_and_resumes_step_count(tmp_path):
    config = TrainConfig(n_envs=2, total_timesteps=192, checkpoint_every=96,
                         log_dir=str(tmp_path), ppo=PPOConfig(n_steps=16, batch_size=48,
                                                              n_epochs=1),
                         overrides={"max_steps": 20})
    final = train(config, progress=False)
    assert final.exists() and (tmp_path / "monitor.csv").exists()
    assert sorted(p.name for p in (tmp_path / "checkpoints").iterdir())
    model = PPO.load(final)
    assert model.num_timesteps == 192
    resumed = train(config, resume=str(final), progress=False)
    assert PPO.load(resumed).num_timesteps == 384, "resume continues the step count"


def test_ppo_learned_control_baseline_trains_continuous_actions(tmp_path):
    config = load_train_config("control_training_small", n_envs=2, total_timesteps=96,
                               log_dir=str(tmp_path), overrides={"max_steps": 20},
                               ppo=PPOConfig(n_steps=16, batch_size=32, n_epochs=1))
    assert config.action_mode == "control"
    final = train(config, progress=False)
    model = PPO.load(final)
    assert model.num_timesteps == 96  # one rollout: 2 copies x 3 agents x 16 steps
    assert model.action_space.shape == (5,), "4 kinematic inputs + transmit decision"
    env = auv_marl.make_env("training_small", max_steps=5)
    obs, _ = env.reset(seed=2)
    action, _ = model.predict(obs["auv_1"], deterministic=True)
    assert env.action_space("auv_1").contains(np.clip(action, -1, 1).astype(np.float32))
    from auv_marl.training.learned import LearnedTrigger

    with pytest.raises(ValueError, match=r"expected a Discrete\(2\) trigger policy, got .*Box"):
        LearnedTrigger(final)


def test_supersuit_route_steps_formation_env():
    vec = supersuit_vec_env("training_small", 2, "trigger", seed=0, max_steps=10)
    obs = vec.reset()
    assert obs.shape[0] == 2 * 3
    obs, rewards, dones, infos = vec.step(np.ones(6, dtype=int))
    assert rewards.shape == (6,) and np.all(np.isfinite(rewards))


def test_ppo_trains_through_the_supersuit_route(tmp_path):
    config = TrainConfig(adapter="supersuit", n_envs=2, total_timesteps=96, log_dir=str(tmp_path),
                         ppo=PPOConfig(n_steps=16, batch_size=48, n_epochs=1),
                         overrides={"max_steps": 20})
    final = train(config, progress=False)
    assert PPO.load(final).num_timesteps == 96


def test_bundled_train_config_loads_and_rejects_unknown_keys(tmp_path):
    config = load_train_config("trigger_training_small")
    assert config.scenario == "training_small" and config.action_mode == "trigger"
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenario: training_small\nlearning_rat: 0.1\n")
    with pytest.raises(ValueError, match=r"bad\.yaml.*learning_rat"):
        load_train_config(bad)


def test_learned_trigger_policy_runs_in_formation_env(tmp_path):
    from auv_marl.rollout import run_episode
    from auv_marl.training.learned import LearnedTrigger

    config = TrainConfig(n_envs=2, total_timesteps=64, log_dir=str(tmp_path),
                         ppo=PPOConfig(n_steps=16, batch_size=32, n_epochs=1))
    final = train(config, progress=False)
    env = auv_marl.make_env("training_small", max_steps=15)
    metrics = run_episode(env, LearnedTrigger(final), seed=1)
    assert metrics["steps"] == 15
    assert metrics["transmissions"] == metrics["policy_stats"]["trigger_transmissions"]
    with pytest.raises(ValueError, match="does not exist"):
        LearnedTrigger(tmp_path / "missing.zip")


def test_a_directory_is_read_as_an_rllib_checkpoint_and_needs_the_extra(tmp_path, monkeypatch):
    import sys

    from auv_marl.training.learned import LearnedTrigger

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray → ImportError
    monkeypatch.setitem(sys.modules, "ray.rllib", None)
    with pytest.raises(ValueError, match="neither an RLlib algorithm checkpoint"):
        LearnedTrigger(tmp_path)  # any folder: named as not a checkpoint, ray never asked for
    (tmp_path / "module_state.pkl").write_bytes(b"")
    with pytest.raises(ImportError, match=r"auv_marl\[distributed\]"):
        LearnedTrigger(tmp_path)  # shaped like an RLModule checkpoint: needs the extra


def test_bundled_trigger_saves_messages_without_losing_the_formation():
    """The shipped policy must sit on the trade-off: far fewer messages, similar accuracy."""
    from auv_marl.baselines.broadcast_triggers import TriggeredPolicy
    from auv_marl.rollout import run_episode
    from auv_marl.training.learned import BUNDLED_TRIGGER, LearnedTrigger

    assert BUNDLED_TRIGGER.exists()
    learned, always = [], []
    for seed in (100_000, 100_001):
        env = auv_marl.make_env("training_small")
        learned.append(run_episode(env, LearnedTrigger(), seed))
        always.append(run_episode(env, TriggeredPolicy("always"), seed))
    rate = np.mean([m["transmission_rate"] for m in learned])
    rmse = np.mean([m["formation_rmse"] for m in learned])
    reference = np.mean([m["formation_rmse"] for m in always])
    assert rate < 0.4
    assert rmse < 1.15 * reference
    again = run_episode(auv_marl.make_env("training_small"), LearnedTrigger(), 100_000)
    assert again["transmissions"] == learned[0]["transmissions"], "seeded sampling"


def test_pettingzoo_docs_supersuit_recipe_trains_without_a_monitor():
    """PettingZoo's SB3 tutorial, unmodified: SuperSuit vec env + PPO("MlpPolicy"), no VecMonitor.

    SB3 reads ``info["episode"]["r"]`` whenever an ``"episode"`` key is present; the env used
    to put its metrics there and PPO died with ``KeyError: 'r'`` at its first log dump.
    """
    import supersuit as ss
    from stable_baselines3 import PPO

    env = auv_marl.make_env("training_small", max_steps=8)
    env = ss.pettingzoo_env_to_vec_env_v1(env)
    env = ss.concat_vec_envs_v1(env, 2, num_cpus=0, base_class="stable_baselines3")
    model = PPO("MlpPolicy", env, n_steps=16, batch_size=32, n_epochs=1, verbose=0)
    model.learn(total_timesteps=2 * 16 * 6)  # episodes end inside every rollout
    assert model.num_timesteps >= 192
    env.close()


def test_record_episode_statistics_over_the_gymnasium_views():
    import gymnasium

    for env_id in ("auv_marl/Tracking-v0", "auv_marl/Centralized-v0"):
        env = gymnasium.wrappers.RecordEpisodeStatistics(
            gymnasium.make(env_id, max_steps=5))
        env.reset(seed=0)
        for _ in range(5):
            _, _, terminated, truncated, info = env.step(env.action_space.sample())
            if terminated or truncated:
                break
        assert info["episode"]["l"] == 5 and "formation_rmse" in info["episode_metrics"]


def test_jax_vec_env_follows_the_sb3_vecenv_contract(recwarn):
    vec = _vec(n_envs=2)
    assert not [w for w in recwarn.list if "render_mode" in str(w.message)], \
        "SB3 must find render_mode (None) instead of warning"
    vec.reset()
    with pytest.raises(ValueError, match=r"indices=\[0\].*share one batched env"):
        vec.env_method("reset", indices=[0])
    assert len(vec.env_method("reset")) == vec.num_envs
    images = vec.get_images()
    assert len(images) == vec.num_envs and images[0].dtype == np.uint8 and images[0].ndim == 3
    assert not np.array_equal(images[0], images[vec.n_agents]), "each copy is drawn from its state"


def test_trained_timesteps_are_whole_rollouts():
    from auv_marl.training.train import TrainConfig, rollout_timesteps, trained_timesteps

    config = TrainConfig(n_envs=2, total_timesteps=100)
    assert rollout_timesteps(config) == config.ppo.n_steps * 2 * 3
    assert trained_timesteps(config) == rollout_timesteps(config)
    exact = TrainConfig(n_envs=2, total_timesteps=3 * rollout_timesteps(config))
    assert trained_timesteps(exact) == exact.total_timesteps


def test_compiled_ppo_runs_end_to_end_and_updates_the_policy():
    """The PureJaxRL-style trainer: env, base controller and PPO in one jitted program."""
    import jax

    from auv_marl.training.jax_ppo import JaxPPOConfig, init_network, make_train

    config = JaxPPOConfig(n_envs=4, n_steps=8, n_updates=3, n_epochs=2, n_minibatches=2)
    params, rewards = jax.jit(make_train(config))(jax.random.PRNGKey(0))
    assert rewards.shape == (3,) and np.all(np.isfinite(np.asarray(rewards)))
    start = init_network(config, auv_marl.make_env("training_small").spec_core.obs_dim,
                         jax.random.split(jax.random.PRNGKey(0), 3)[0])
    moved = [float(np.max(np.abs(np.asarray(a) - np.asarray(b))))
             for a, b in zip(jax.tree_util.tree_leaves(params), jax.tree_util.tree_leaves(start))]
    assert max(moved) > 1e-4, "PPO must change the network"
    with pytest.raises(ValueError, match="n_minibatches = 3 must divide"):
        JaxPPOConfig(n_envs=4, n_steps=8, n_minibatches=3)
