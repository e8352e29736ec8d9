"""Train a broadcast-trigger policy with PPO, fully jitted (env, controller, PPO in one program).

Usage: python examples/purejaxrl_trigger.py [--scenario training_small] [--base formation_pd]
       [--n-envs 64] [--n-steps 64] [--updates 50]

Prints the compile time, the throughput of the compiled run (env-steps/s and agent-steps/s)
and the mean reward per agent-step at the first and last updates.
"""

from __future__ import annotations

import argparse

from auv_marl.training.jax_ppo import JaxPPOConfig, run


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="training_small")
    parser.add_argument("--base", default="formation_pd", help="pure base controller")
    parser.add_argument("--n-envs", type=int, default=64)
    parser.add_argument("--n-steps", type=int, default=64)
    parser.add_argument("--updates", type=int, default=50)
    args = parser.parse_args()
    config = JaxPPOConfig(scenario=args.scenario, base_controller=args.base,
                          n_envs=args.n_envs, n_steps=args.n_steps, n_updates=args.updates)
    result = run(config)
    rewards = result["mean_reward_per_update"]
    print(f"scenario {config.scenario}, base controller {config.base_controller}, "
          f"{config.n_envs} envs x {config.n_steps} steps x {config.n_updates} updates")
    print(f"compile + first run   {result['compile_and_first_run_s']:.1f} s")
    print(f"compiled run          {result['run_s']:.2f} s")
    print(f"env-steps/s           {result['env_steps_per_s']:,.0f}")
    print(f"agent-steps/s         {result['agent_steps_per_s']:,.0f}")
    print(f"mean reward/agent-step: first update {rewards[0]:.4f}, last {rewards[-1]:.4f}")


if __name__ == "__main__":
    main()
