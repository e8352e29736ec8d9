"""Benchmark: per-OCP solve time of the EMPC follower problem (N = 20) and MPC/EMPC wall time.

Prints, all measured in this one process:

- the median and p95 solve time, failures per 1000 solves and the NLP iterations per solve,
  over every solve of the scenario-A MPC episodes (MPC re-solves every sample);
- per scenario (A = ``empc_obstacle_free``, B = ``empc_obstacles``), the whole-run time of
  MPC and EMPC (median over ``--repeats`` interleaved repeats) and their ratio, split into
  the policy's share (the time inside ``policy.act``) and the environment's (the rest:
  ``env.step`` and ``env.local_views``); and per policy the CPU time and NLP
  iterations per solve, the retries and the solves started without the compatibility
  constraint (its pre-checks), from the first repeat.

Times are wall clock and process CPU time (``time.process_time``): on a shared,
oversubscribed machine the wall figure mostly measures the scheduler, the CPU figure what the
work costs.  The OCP is built (and, with ``--jit``, compiled) once before the timed episodes.
Solver choice and options: docs/baselines/empc.md, "Solver".

Usage: ``python bench/mpc_solve.py [--repeats 3] [--scenarios A,B] [--solver fatrop|ipopt]
[--jit]``.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import auv_marl
import auv_marl.baselines.empc  # noqa: F401
from auv_marl.baselines import make_policy

SCENARIOS = {"A": "empc_obstacle_free", "B": "empc_obstacles"}


def _timed_episode(scenario: str, policy: object) -> dict:
    """One seeded episode: wall and CPU s of the whole run and of the time inside ``act``."""
    env = auv_marl.make_env(scenario)
    env.reset(seed=0)
    policy.reset(env, 0)
    act_wall = act_cpu = 0.0
    wall, cpu = time.perf_counter(), time.process_time()
    while env.agents:
        views = env.local_views()
        acting, acting_cpu = time.perf_counter(), time.process_time()
        step_actions = policy.act(views)
        act_wall += time.perf_counter() - acting
        act_cpu += time.process_time() - acting_cpu
        env.step(step_actions)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return {"wall": wall, "cpu": cpu, "policy_wall": act_wall, "policy_cpu": act_cpu,
            "env_wall": wall - act_wall, "env_cpu": cpu - act_cpu, "stats": policy.stats()}


def _series(stats: dict, key: str) -> np.ndarray:
    return np.concatenate([np.asarray(v, dtype=float) for v in stats[key].values()])


def main() -> None:
    """Run the timed episodes and print the figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scenarios", default="A,B")
    parser.add_argument("--solver", default="fatrop", choices=("fatrop", "ipopt"))
    parser.add_argument("--jit", action="store_true", help="compile the NLP functions (gcc)")
    args = parser.parse_args()
    options = {"horizon_steps": 20, "solver": args.solver, "jit": args.jit}
    labels = args.scenarios.split(",")
    build = time.perf_counter()
    for label in labels:  # builds the shared OCP (once per obstacle-slot layout)
        make_policy("mpc", auv_marl.make_env(SCENARIOS[label]), **options)
    build = time.perf_counter() - build
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"N = 20, {args.solver} (jit {args.jit}), build {build:.1f} s, {args.repeats} "
          f"repeats, load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} on "
          f"{os.cpu_count()} CPUs")
    runs: dict = {label: {"mpc": [], "empc": []} for label in labels}
    for _ in range(args.repeats):
        for label in labels:
            for name in ("mpc", "empc"):
                runs[label][name].append(_timed_episode(SCENARIOS[label],
                                                        make_policy(name, **options)))
    if "A" in runs:
        mpc = runs["A"]["mpc"]
        wall = np.concatenate([_series(r["stats"], "solve_times_s") for r in mpc]) * 1e3
        cpu = np.concatenate([_series(r["stats"], "solve_cpu_times_s") for r in mpc]) * 1e3
        iters = np.concatenate([_series(r["stats"], "solve_iterations") for r in mpc])
        failures = sum(sum(r["stats"]["failures"].values()) for r in mpc)
        print(f"OCP solves (scenario A, MPC, all repeats)  {wall.size}")
        print(f"median solve [ms]    wall {np.median(wall):.2f}   cpu {np.median(cpu):.2f}")
        print(f"p95 solve [ms]       wall {np.percentile(wall, 95):.2f}   "
              f"cpu {np.percentile(cpu, 95):.2f}")
        print(f"iterations           median {np.median(iters):.0f}, "
              f"p95 {np.percentile(iters, 95):.0f}")
        print(f"failures per 1000    {1000.0 * failures / max(wall.size, 1):.1f}")
    for label, per in runs.items():
        solves = {n: sum(per[n][0]["stats"]["ocp_solves"].values()) for n in per}
        med = {n: {k: float(np.median([r[k] for r in per[n]]))
                   for k in ("wall", "cpu", "env_wall", "env_cpu", "policy_wall", "policy_cpu")}
               for n in per}
        ratios = [m["wall"] / e["wall"] for m, e in zip(per["mpc"], per["empc"])]
        policy_ratios = [m["policy_wall"] / e["policy_wall"]
                         for m, e in zip(per["mpc"], per["empc"])]
        print(f"scenario {label} ({SCENARIOS[label]}): OCP solves MPC {solves['mpc']}, "
              f"EMPC {solves['empc']} ({solves['mpc'] / max(solves['empc'], 1):.1f}x)")
        for kind, key in (("wall", "solve_times_s"), ("cpu", "solve_cpu_times_s")):
            m, e = med["mpc"], med["empc"]
            solve = {n: float(np.median([_series(r["stats"], key).sum() for r in per[n]]))
                     for n in per}
            print(f"  {kind:4s} MPC {m[kind]:.2f} s (env {m['env_' + kind]:.2f}, policy "
                  f"{m['policy_' + kind]:.2f} of which solves {solve['mpc']:.2f}) / "
                  f"EMPC {e[kind]:.2f} s (env {e['env_' + kind]:.2f}, policy "
                  f"{e['policy_' + kind]:.2f} of which solves {solve['empc']:.2f}) = "
                  f"{m[kind] / e[kind]:.2f}x whole run, "
                  f"{m['policy_' + kind] / e['policy_' + kind]:.1f}x policy")
        print(f"  wall ratio per repeat {', '.join(f'{r:.2f}' for r in ratios)}x "
              f"(median {np.median(ratios):.2f}x); policy only "
              f"{', '.join(f'{r:.1f}' for r in policy_ratios)}x "
              f"(median {np.median(policy_ratios):.1f}x)")
        for name in ("mpc", "empc"):  # per solve (one event: all its attempts), first repeat
            stats = per[name][0]["stats"]
            times = _series(stats, "solve_cpu_times_s") * 1e3
            iters = _series(stats, "solve_iterations")
            print(f"  {name:4s} per solve: cpu median {np.median(times):.2f} ms, mean "
                  f"{np.mean(times):.2f} ms; iterations median {np.median(iters):.0f}, mean "
                  f"{np.mean(iters):.1f}; retries {sum(stats['retries'].values())}, compatibility "
                  f"dropped before solving {sum(stats['compat_conflicts'].values())}, failures "
                  f"{sum(stats['failures'].values())}")


if __name__ == "__main__":
    main()
