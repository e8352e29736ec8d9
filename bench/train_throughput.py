"""PPO training throughput: native JAX VecEnv adapter vs SuperSuit over FormationEnv.

Same scenario (training_small, trigger mode), same PPO settings, same number of env copies,
measured in one process: environment steps (rows = agents × copies) per second of
``model.learn``, the median of REPEATS runs each, after one warm-up run per adapter (JIT
compile excluded).

Usage: python bench/train_throughput.py [--timesteps 12288] [--n-envs 16] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

from auv_marl.training.train import PPOConfig, TrainConfig, make_vec_env


def rate(adapter: str, n_envs: int, timesteps: int, repeats: int) -> float:
    from stable_baselines3 import PPO

    ppo = PPOConfig(n_steps=32, batch_size=512, n_epochs=2)
    with tempfile.TemporaryDirectory() as log_dir:
        config = TrainConfig(adapter=adapter, n_envs=n_envs, log_dir=log_dir, ppo=ppo)
        vec = make_vec_env(config)
        model = PPO("MlpPolicy", vec, n_steps=ppo.n_steps, batch_size=ppo.batch_size,
                    n_epochs=ppo.n_epochs, seed=0, device="cpu", verbose=0)
        model.learn(total_timesteps=vec.num_envs * ppo.n_steps)  # warm-up, JIT compile
        rates = []
        for _ in range(repeats):
            start = time.perf_counter()
            model.learn(total_timesteps=timesteps, reset_num_timesteps=False)
            rates.append(timesteps / (time.perf_counter() - start))
    return statistics.median(rates)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=12288)
    parser.add_argument("--n-envs", type=int, default=16)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    supersuit = rate("supersuit", args.n_envs, args.timesteps, args.repeats)
    native = rate("jax", args.n_envs, args.timesteps, args.repeats)
    print(f"SuperSuit + FormationEnv (reference)  {supersuit:10.0f} env-steps/s")
    print(f"native JAX VecEnv                      {native:10.0f} env-steps/s")
    print(f"native / SuperSuit                     {native / supersuit:10.2f}x")


if __name__ == "__main__":
    main()
