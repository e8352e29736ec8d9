"""The RLlib engine: one PPO iteration on a local Ray instance, checkpoint, resume, CLI."""

import csv
import dataclasses
import json
import sys

import pytest

from auv_marl.training.train import PPOConfig, RLlibConfig, TrainConfig, load_train_config


def test_engine_is_validated_and_rllib_section_loads(tmp_path):
    with pytest.raises(ValueError, match="engine"):
        TrainConfig(engine="jax")
    with pytest.raises(ValueError, match="rllib.train_batch_size"):
        RLlibConfig(train_batch_size=0)
    path = tmp_path / "run.yaml"
    path.write_text("engine: rllib\nrllib:\n  num_env_runners: 0\n  train_batch_size: 300\n")
    config = load_train_config(path)
    assert config.engine == "rllib" and config.rllib.train_batch_size == 300
    assert load_train_config("trigger_training_small", engine="rllib").engine == "rllib"


def test_missing_ray_names_the_extra(monkeypatch):
    from auv_marl.training.ray_cluster import require

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray → ImportError
    with pytest.raises(ImportError, match=r"auv_marl\[distributed\]"):
        require("ray")


@pytest.mark.slow
def test_rllib_one_iteration_checkpoint_resume_and_cli(tmp_path, capsys):
    ray = pytest.importorskip("ray")
    pytest.importorskip("ray.rllib")
    from auv_marl.cli import main
    from auv_marl.training.ray_cluster import init_ray
    from auv_marl.training.rllib_engine import train_rllib

    init_ray(num_cpus=2)  # one local instance for both runs (train_rllib leaves it running)
    try:
        log_dir = tmp_path / "run"
        yaml_path = tmp_path / "tiny.yaml"
        yaml_path.write_text(
            "scenario: training_small\naction_mode: trigger\nengine: rllib\n"
            "total_timesteps: 300\ncheckpoint_every: 150\nseed: 3\n"
            f"log_dir: {log_dir}\n"
            "ppo: {batch_size: 64, n_epochs: 1, net_arch: [16, 16]}\n"
            "rllib: {num_env_runners: 1, train_batch_size: 150}\n"
            "overrides: {max_steps: 20}\n"
        )
        assert main(["train", str(yaml_path), "--no-progress"]) == 0
        out = capsys.readouterr().out
        assert "RLlib PPO on training_small (trigger, shared policy): 2 iterations" in out
        assert (log_dir / "rllib" / "checkpoints" / "iter_1" / "algorithm_state.pkl").exists()
        final = log_dir / "rllib" / "final"
        assert (final / "algorithm_state.pkl").exists()
        assert (final / "learner_group" / "learner" / "rl_module" / "shared").is_dir(), \
            "one policy shared by all agents"
        with open(log_dir / "rllib" / "progress.csv", encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
        assert len(rows) == 2 and int(rows[1]["agent_steps"]) >= 300
        _check_learned_trigger_reads_the_checkpoint(final, capsys)
        assert int(rows[0]["agent_steps"]) == 3 * int(rows[0]["env_steps"]), "3 agents per env step"

        config = dataclasses.replace(
            load_train_config(yaml_path), total_timesteps=450,
            rllib=RLlibConfig(num_env_runners=0, train_batch_size=150),
            ppo=PPOConfig(batch_size=64, n_epochs=1, net_arch=(16, 16)))
        summary = train_rllib(config, resume=str(final), progress=False, num_cpus=2)
        assert summary["iterations"] == 1, "resumed from 300 agent-steps, one more reaches 450"
        assert summary["agent_steps"] >= 450
        with open(log_dir / "rllib" / "progress.csv", encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
        assert [int(r["iteration"]) for r in rows] == [1, 2, 3], "the resumed run continues"
    finally:
        ray.shutdown()


def _check_learned_trigger_reads_the_checkpoint(final, capsys):
    """The trained RLlib policy drives ``learned`` and ``auv-marl evaluate`` like an SB3 one."""
    import numpy as np
    import torch
    from ray.rllib.core.rl_module.rl_module import RLModule

    import auv_marl
    from auv_marl.cli import main
    from auv_marl.rollout import run_episode
    from auv_marl.training.learned import RLLIB_MODULE_DIR, LearnedTrigger

    module = RLModule.from_checkpoint(str(final / RLLIB_MODULE_DIR / "shared"))
    env = auv_marl.make_env("training_small", max_steps=12)
    observations, _ = env.reset(seed=4)
    batch = np.stack([observations[a] for a in env.agents])
    with torch.no_grad():
        logits = module.forward_inference({"obs": torch.as_tensor(batch)})["action_dist_inputs"]
    expected = torch.softmax(logits, dim=-1)[:, 1].numpy()
    for path in (final, final / RLLIB_MODULE_DIR / "shared"):
        policy = LearnedTrigger(path, deterministic=True)
        np.testing.assert_allclose(policy.transmit_probability(batch), expected, rtol=1e-6)
    metrics = run_episode(env, LearnedTrigger(final), seed=4)
    assert metrics["transmissions"] == metrics["policy_stats"]["trigger_transmissions"]
    capsys.readouterr()
    assert main(["evaluate", "training_small", "--policies", f"learned:{final},always",
                 "--episodes", "2", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["triggers"]) == {f"learned:{final}", "always"}
