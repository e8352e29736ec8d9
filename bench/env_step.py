"""Environment step throughput, with references measured in the same process.

Prints (median of REPEATS timed windows each):
  1. single-env steps/s of FormationEnv (numpy and jax backends) on training_small and
     stress_hetero_16, next to mpe2 simple_spread (N = 3), all with the same random-action loop
     (``action_space(agent).sample()`` for every agent, then ``step``; reset when done);
  2. numpy env steps/s of the EMPC scenarios (empc_obstacles, empc_obstacle_free) in the loop a
     scripted controller runs: ``local_views()``, the ``formation_pd`` policy, ``step``
     (env time only: the policy's own time is left out);
  3. batched JAX agent-steps/s of BatchedFormationEnv at N_ENVS envs (default rbg keys, and
     with threefry keys for reference) next to a dynamics-only jitted RK4 loop of the same
     vehicles (same count, same dt), i.e. the cost of the physics alone, and, when vmas is
     installed, VMAS ``navigation`` at the same envs and agents (3) on the CPU.

Usage: python bench/env_step.py [--seconds 1.0] [--repeats 5] [--n-envs 4096]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def random_action_loop(env, seconds: float) -> float:
    """Steps per second of a reset-when-done random-action loop."""
    env.reset(seed=0)
    for agent in env.possible_agents:
        env.action_space(agent).seed(0)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        if not env.agents:
            env.reset()
        env.step({a: env.action_space(a).sample() for a in env.agents})
        steps += 1
    return steps / (time.perf_counter() - start)


def policy_loop(env, policy, seconds: float) -> float:
    """Env steps per second of env time (``local_views`` + ``step``) under a scripted policy."""
    env_time, steps, start = 0.0, 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        if not env.agents:
            env.reset(seed=0)
            policy.reset(env, 0)
        t0 = time.perf_counter()
        views = env.local_views()
        t1 = time.perf_counter()
        actions = policy.act(views)
        t2 = time.perf_counter()
        env.step(actions)
        env_time += (t1 - t0) + (time.perf_counter() - t2)
        steps += 1
    return steps / env_time


def median_policy_rate(scenario: str, seconds: float, repeats: int) -> float:
    import auv_marl
    from auv_marl.baselines.policy import make_policy

    env, policy = auv_marl.make_env(scenario), make_policy("formation_pd")
    env.reset(seed=0)
    policy.reset(env, 0)
    policy_loop(env, policy, 0.2)
    return statistics.median(policy_loop(env, policy, seconds) for _ in range(repeats))


def median_rate(make, seconds: float, repeats: int) -> float:
    env = make()
    random_action_loop(env, 0.2)  # warm-up (and JIT compile for the jax backend)
    return statistics.median(random_action_loop(env, seconds) for _ in range(repeats))


def batched_rates(n_envs: int, seconds: float, repeats: int,
                  key_impl: str = "rbg") -> tuple[float, float]:
    import jax
    import jax.numpy as jnp

    from auv_marl.dynamics import integrate
    from auv_marl.envs.vector import BatchedFormationEnv

    env = BatchedFormationEnv("training_small", n_envs=n_envs, seed=0, key_impl=key_impl)
    env.reset()
    rng = np.random.default_rng(0)
    actions = jnp.asarray(
        rng.uniform(-1, 1, (n_envs, env.n_agents, env.action_dim)), dtype=jnp.float32
    )
    jax.block_until_ready(env.step(actions)[0])

    def env_window() -> float:
        calls, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            obs = env.step(actions)[0]
            calls += 1
        jax.block_until_ready(obs)
        return calls * n_envs * env.n_agents / (time.perf_counter() - start)

    group = env.spec.groups[0]
    model, params = group.model, group.params_nominal
    n_vehicles = n_envs * env.n_agents
    dt, substeps, method = env.spec.dt, env.spec.substeps, env.spec.method
    limit = jnp.asarray(group.input_limit)

    @jax.jit
    def physics(x, tau):
        dist = jnp.zeros((n_vehicles, model.disturbance_dim))
        current = jnp.zeros((n_vehicles, 3))
        return integrate(
            model.derivative,
            x,
            dt,
            substeps,
            method,
            jnp.clip(tau, -limit, limit),
            dist,
            current,
            params,
            jnp,
        )

    x = jnp.asarray(rng.normal(size=(n_vehicles, model.state_dim)))
    tau = jnp.asarray(rng.uniform(-1, 1, (n_vehicles, model.input_dim))) * limit
    jax.block_until_ready(physics(x, tau))

    def physics_window() -> float:
        nonlocal x
        calls, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            x = physics(x, tau)
            calls += 1
        jax.block_until_ready(x)
        return calls * n_vehicles / (time.perf_counter() - start)

    env_rate = statistics.median(env_window() for _ in range(repeats))
    physics_rate = statistics.median(physics_window() for _ in range(repeats))
    return env_rate, physics_rate


def vmas_navigation_rate(n_envs: int, n_agents: int, seconds: float, repeats: int):
    """Agent-steps/s of VMAS ``navigation`` (torch, CPU) at ``n_envs`` × ``n_agents``, or
    None when vmas is not installed."""
    try:
        import torch
        import vmas
    except ImportError:
        return None
    env = vmas.make_env("navigation", num_envs=n_envs, device="cpu", continuous_actions=True,
                        n_agents=n_agents, seed=0)
    env.reset()
    generator = torch.Generator().manual_seed(0)
    actions = [torch.rand(n_envs, 2, generator=generator) * 2 - 1 for _ in env.agents]
    env.step(actions)

    def window() -> float:
        calls, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            env.step(actions)
            calls += 1
        return calls * n_envs * n_agents / (time.perf_counter() - start)

    return statistics.median(window() for _ in range(repeats))


def mpe_simple_spread():
    """The newest ``simple_spread_vN`` module of the installed mpe2 (v3 until 1.1, v4 in 1.2)."""
    import importlib
    import pkgutil

    import mpe2

    versions = sorted(
        int(m.name.rsplit("_v", 1)[1])
        for m in pkgutil.iter_modules(mpe2.__path__)
        if m.name.startswith("simple_spread_v")
    )
    if not versions:
        raise ImportError(f"mpe2 {getattr(mpe2, '__version__', '?')} has no simple_spread_vN")
    return importlib.import_module(f"mpe2.simple_spread_v{versions[-1]}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--n-envs", type=int, default=4096)
    args = parser.parse_args()

    import auv_marl

    simple_spread = mpe_simple_spread()
    mpe = median_rate(
        lambda: simple_spread.parallel_env(N=3, max_cycles=25), args.seconds, args.repeats
    )
    name = simple_spread.__name__.rsplit(".", 1)[1]
    print(f"mpe2 {name} N=3 (reference)        {mpe:10.0f} env-steps/s")
    for scenario in ("training_small", "stress_hetero_16"):
        for backend in ("numpy", "jax"):
            rate = median_rate(
                lambda s=scenario, b=backend: auv_marl.make_env(s, backend=b),
                args.seconds,
                args.repeats,
            )
            print(
                f"FormationEnv {scenario:18s} {backend:5s}   {rate:10.0f} env-steps/s"
                f"   {rate / mpe:5.2f}x mpe2"
            )
    for scenario in ("empc_obstacles", "empc_obstacle_free"):
        rate = median_policy_rate(scenario, args.seconds, args.repeats)
        print(
            f"FormationEnv {scenario:18s} numpy   {rate:10.0f} env-steps/s"
            f"   {rate / mpe:5.2f}x mpe2  (formation_pd: local_views + step)"
        )
    vmas_rate = vmas_navigation_rate(args.n_envs, 3, args.seconds, args.repeats)  # before JAX
    threefry_rate, _ = batched_rates(args.n_envs, args.seconds, args.repeats, "threefry2x32")
    env_rate, physics_rate = batched_rates(args.n_envs, args.seconds, args.repeats)
    print(f"BatchedFormationEnv training_small x{args.n_envs}  {env_rate:12.0f} agent-steps/s"
          f"  (rbg keys; threefry keys {threefry_rate:.0f}, {env_rate / threefry_rate:.2f}x)")
    print(f"dynamics-only jitted RK4, same vehicles    {physics_rate:12.0f} vehicle-steps/s")
    print(f"batched env / dynamics-only                {env_rate / physics_rate:12.1%}")
    if vmas_rate is None:
        print("VMAS navigation: vmas not installed (pip install vmas)")
    else:
        print(f"VMAS navigation x{args.n_envs}, 3 agents (torch CPU) {vmas_rate:9.0f} "
              f"agent-steps/s   batched env {env_rate / vmas_rate:.2f}x VMAS")


if __name__ == "__main__":
    main()
