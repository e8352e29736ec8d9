"""PPO training throughput: SuperSuit over FormationEnv, the native JAX VecEnv, compiled PPO.

Same scenario (training_small, trigger mode), same number of env copies, measured in one
process, in agent-steps per second (SB3 rows = agents × copies): SB3 PPO's ``model.learn``
through SuperSuit (the reference) and through the native JAX VecEnv, the median of REPEATS
runs each after one warm-up run (JIT compile excluded); then the fully compiled PPO of
``auv_marl.training.jax_ppo`` (env, base controller and update in one jitted program; the
median of REPEATS timed runs after the compiling one) with the ``formation_pd`` base
controller on training_small and the [DRPSC] team controller on drpsc_auv_usv.

Usage: python bench/train_throughput.py [--timesteps 12288] [--n-envs 16] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

from auv_marl.training.jax_ppo import JaxPPOConfig, make_train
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


def compiled_rate(scenario: str, base: str, n_envs: int, repeats: int) -> float:
    """Agent-steps/s of the compiled PPO (median of ``repeats`` runs after the compile)."""
    import jax

    from auv_marl import functional

    config = JaxPPOConfig(scenario=scenario, base_controller=base, n_envs=n_envs, n_steps=32,
                          n_updates=8, n_epochs=2)
    train = jax.jit(make_train(config))
    key = jax.random.PRNGKey(0)
    jax.block_until_ready(train(key))
    agents = functional.build(scenario).n_followers
    steps = config.n_updates * config.n_steps * n_envs * agents
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        jax.block_until_ready(train(key))
        rates.append(steps / (time.perf_counter() - start))
    return statistics.median(rates)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=12288)
    parser.add_argument("--n-envs", type=int, default=16)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    supersuit = rate("supersuit", args.n_envs, args.timesteps, args.repeats)
    native = rate("jax", args.n_envs, args.timesteps, args.repeats)
    compiled = compiled_rate("training_small", "formation_pd", args.n_envs, args.repeats)
    drpsc = compiled_rate("drpsc_auv_usv", "drpsc", args.n_envs, args.repeats)
    print(f"SuperSuit + FormationEnv (reference)  {supersuit:10.0f} agent-steps/s")
    print(f"native JAX VecEnv                      {native:10.0f} agent-steps/s")
    print(f"native / SuperSuit                     {native / supersuit:10.2f}x")
    print(f"compiled PPO, formation_pd base        {compiled:10.0f} agent-steps/s "
          f"({compiled / supersuit:.1f}x SuperSuit)")
    print(f"compiled PPO, drpsc base (drpsc_auv_usv) {drpsc:8.0f} agent-steps/s")


if __name__ == "__main__":
    main()
