"""Train shared event-trigger (or control) policies with PPO (stable-baselines3 or RLlib).

``auv-marl train CONFIG`` reads a :class:`TrainConfig` YAML (``configs/train/``) and trains
one PPO policy shared by all agents of the team (parameter sharing). ``engine: rllib`` (or
``--engine rllib``) trains the same task with Ray RLlib instead, see
:mod:`auv_marl.training.rllib_engine`. The SB3 engine (default) runs through either

- ``adapter: jax`` — :class:`~auv_marl.training.jax_vec_env.JaxFormationVecEnv`: every agent
  of every batched JAX env copy is one row; in trigger mode the base controller runs inside
  the jitted step (the train config's ``base_controller``, a pure controller of
  ``baselines.pure``: ``formation_pd`` by default, ``drpsc``, ``ftsmc``, ``smc``), or
- ``adapter: supersuit`` — the standard PettingZoo route: SuperSuit's
  ``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1`` over FormationEnv.

Outputs in ``log_dir``: TensorBoard logs, ``monitor.csv`` (episode returns: the learning
curve), ``checkpoints/ppo_<steps>_steps.zip`` every ``checkpoint_every`` steps, ``final.zip``.
``resume`` continues from a checkpoint: the step count, learning-rate schedule and logs go
on from where it stopped.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from auv_marl.baselines.pure import list_pure_controllers, make_pure_controller
from auv_marl.config import ConfigError, from_mapping, load_yaml
from auv_marl.scenario import load_scenario


@dataclass(frozen=True)
class PPOConfig:
    """PPO hyper-parameters (SB3 names)."""

    learning_rate: float = 3e-4
    n_steps: int = 64  # steps per row per rollout (rows = envs × agents)
    batch_size: int = 2048
    n_epochs: int = 5
    gamma: float = 0.97
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.01
    net_arch: tuple[int, ...] = (64, 64)


@dataclass(frozen=True)
class RLlibConfig:
    """Settings of the RLlib engine only (``engine: rllib``)."""

    num_env_runners: int = 1  # Ray actors sampling episodes (0: sample in the driver)
    num_envs_per_env_runner: int = 1  # FormationEnv copies per sampling actor
    train_batch_size: int = 4096  # agent-steps per PPO iteration

    def __post_init__(self) -> None:
        if self.num_env_runners < 0:
            raise ValueError(f"rllib.num_env_runners: expected >= 0, got {self.num_env_runners}")
        for name in ("num_envs_per_env_runner", "train_batch_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"rllib.{name}: expected >= 1, got {getattr(self, name)}")


ENGINES = ("sb3", "rllib")


@dataclass(frozen=True)
class TrainConfig:
    """One training run."""

    scenario: str = "training_small"
    action_mode: str = "trigger"  # "trigger" (Discrete transmit decision) or "control"
    base_controller: str = "formation_pd"  # trigger mode, jax adapter: a pure controller
    adapter: str = "jax"  # "jax" (native batched VecEnv) or "supersuit"
    engine: str = "sb3"  # "sb3" (stable-baselines3) or "rllib" (Ray RLlib)
    n_envs: int = 128
    total_timesteps: int = 1_000_000
    seed: int = 0
    checkpoint_every: int = 200_000
    log_dir: str = "runs/trigger_training_small"
    ppo: PPOConfig = PPOConfig()
    rllib: RLlibConfig = RLlibConfig()
    overrides: dict = field(default_factory=dict)  # scenario overrides

    def __post_init__(self) -> None:
        if self.action_mode not in ("trigger", "control"):
            raise ValueError(f"action_mode: expected trigger or control, got {self.action_mode!r}")
        if self.adapter not in ("jax", "supersuit"):
            raise ValueError(f"adapter: expected jax or supersuit, got {self.adapter!r}")
        if self.base_controller not in list_pure_controllers():
            raise ValueError(f"base_controller: expected one of {list_pure_controllers()}, "
                             f"got {self.base_controller!r}")
        if self.engine not in ENGINES:
            raise ValueError(f"engine: expected one of {ENGINES}, got {self.engine!r}")
        for name in ("n_envs", "total_timesteps", "checkpoint_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: expected >= 1, got {getattr(self, name)}")


def rollout_timesteps(config: TrainConfig) -> int:
    """Timesteps one SB3 PPO rollout collects: ``n_steps`` × rows (copies × agents)."""
    agents = load_scenario(config.scenario, **config.overrides).n_followers
    return config.ppo.n_steps * config.n_envs * agents


def trained_timesteps(config: TrainConfig) -> int:
    """``total_timesteps`` rounded up to whole rollouts: what SB3 PPO actually trains."""
    rollout = rollout_timesteps(config)
    return -(-config.total_timesteps // rollout) * rollout


def load_train_config(path: str | Path, **overrides: Any) -> TrainConfig:
    """Load a TrainConfig YAML (bundled name under configs/train/ or a path)."""
    candidate = Path(path)
    if not candidate.exists():
        bundled = Path(__file__).resolve().parent.parent / "configs" / "train" / f"{path}.yaml"
        if not bundled.exists():
            raise ConfigError(f"train config {str(path)!r}: no such file or bundled config")
        candidate = bundled
    data = load_yaml(candidate) or {}
    try:
        config = from_mapping(TrainConfig, data, "")
        return dataclasses.replace(config, **overrides) if overrides else config
    except (ConfigError, ValueError, TypeError) as error:
        raise ConfigError(f"{candidate}: {error}") from error


def make_vec_env(config: TrainConfig):
    """The training VecEnv of ``config`` (rows = agents of all env copies)."""
    from stable_baselines3.common.vec_env import VecMonitor

    if config.adapter == "jax":
        from auv_marl.training.jax_vec_env import JaxFormationVecEnv

        base = (make_pure_controller(config.base_controller)
                if config.action_mode == "trigger" else None)
        vec = JaxFormationVecEnv(config.scenario, n_envs=config.n_envs, seed=config.seed,
                                 action_mode=config.action_mode, base_controller=base,
                                 **config.overrides)
    else:
        vec = supersuit_vec_env(config.scenario, config.n_envs, config.action_mode,
                                config.seed, **config.overrides)
    return VecMonitor(vec, filename=str(Path(config.log_dir) / "monitor.csv"))


def supersuit_vec_env(scenario: str, n_envs: int, action_mode: str, seed: int,
                      **overrides: Any):
    """FormationEnv through SuperSuit's standard PettingZoo → SB3 route."""
    import supersuit as ss
    from stable_baselines3.common.vec_env import VecEnvWrapper

    import auv_marl

    class SeededSuperSuit(VecEnvWrapper):
        """SuperSuit's SB3 wrapper, with a working ``seed`` (3.x calls a missing method)."""

        def reset(self):
            return self.venv.reset()

        def step_wait(self):
            return self.venv.step_wait()

        def seed(self, seed: int | None = None):
            # Seed the inner PettingZoo envs through a seeded reset; their RNGs carry on.
            self.venv.venv.reset(seed=seed)
            return [seed] * self.num_envs

    env = auv_marl.make_env(scenario, action_mode=action_mode, **overrides)
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    vec = SeededSuperSuit(ss.concat_vec_envs_v1(vec, n_envs, num_cpus=0,
                                                base_class="stable_baselines3"))
    vec.seed(seed)
    return vec


def train(config: TrainConfig, resume: str | None = None, device: str = "auto",
          progress: bool = True, address: str | None = None) -> Path:
    """Train PPO on ``config``; returns the path of the final model.

    With ``config.engine == "rllib"`` this runs :func:`~auv_marl.training.rllib_engine.
    train_rllib` and returns its final checkpoint directory (use ``train_rllib`` directly for
    the full result summary).

    Args:
        config: The run.
        resume: Checkpoint (.zip; RLlib: checkpoint directory) to continue from (step count
            and schedules continue).
        device: Torch device ("auto", "cpu", "cuda").
        progress: Show a progress bar (tqdm + rich; RLlib: one line per iteration).
        address: RLlib only: the Ray cluster to join (default: a local instance).
    """
    if config.engine == "rllib":
        from auv_marl.training.rllib_engine import train_rllib

        summary = train_rllib(config, resume=resume, device=device, progress=progress,
                              address=address)
        return Path(summary["checkpoint"])
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CheckpointCallback

    log_dir = Path(config.log_dir)
    log_dir.mkdir(parents=True, exist_ok=True)
    vec = make_vec_env(config)
    ppo = config.ppo
    if resume is not None:
        model = PPO.load(resume, env=vec, device=device)
    else:
        model = PPO(
            "MlpPolicy", vec, learning_rate=ppo.learning_rate, n_steps=ppo.n_steps,
            batch_size=ppo.batch_size, n_epochs=ppo.n_epochs, gamma=ppo.gamma,
            gae_lambda=ppo.gae_lambda, clip_range=ppo.clip_range, ent_coef=ppo.ent_coef,
            policy_kwargs={"net_arch": list(ppo.net_arch)}, seed=config.seed,
            tensorboard_log=str(log_dir / "tb"), device=device, verbose=0,
        )
    checkpoint = CheckpointCallback(
        save_freq=max(config.checkpoint_every // vec.num_envs, 1),
        save_path=str(log_dir / "checkpoints"), name_prefix="ppo",
    )
    # PPO stops only after whole rollouts: ask for that count, so the bar ends at its total
    model.learn(total_timesteps=trained_timesteps(config), callback=checkpoint,
                reset_num_timesteps=resume is None, progress_bar=progress,
                tb_log_name="ppo")
    final = log_dir / "final.zip"
    model.save(final)
    return final
