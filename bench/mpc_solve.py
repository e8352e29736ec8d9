"""Benchmark: per-OCP solve time of the EMPC follower problem (N = 20) and MPC/EMPC wall time.

Prints the median and p95 solve time, failures per 1000 solves (over every solve of one
scenario-A episode of MPC, which re-solves every sample), and the MPC/EMPC whole-run wall-time
ratio, all measured in this one process.  Solver: IPOPT (expand=True, primal-dual warm start),
see docs/baselines/empc.md.  Usage: ``python bench/mpc_solve.py [--steps 250]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import auv_marl
import auv_marl.baselines.empc  # noqa: F401
from auv_marl.baselines import make_policy
from auv_marl.cli import run_episode


def main() -> None:
    """Run MPC then EMPC on scenario A and print the figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=250)
    parser.add_argument("--scenario", default="empc_obstacle_free")
    args = parser.parse_args()
    walls = {}
    times, failures = [], 0
    for name in ("mpc", "empc"):
        env = auv_marl.make_env(args.scenario)
        policy = make_policy(name, horizon_steps=20)
        start = time.perf_counter()
        metrics = run_episode(env, policy, 0, steps=args.steps)
        walls[name] = time.perf_counter() - start
        stats = metrics["policy_stats"]
        if name == "mpc":
            for series in stats["solve_times_s"].values():
                times += series
            failures = sum(stats["failures"].values())
    t = np.asarray(times) * 1e3
    print(f"scenario {args.scenario}, {args.steps} steps, N = 20, IPOPT (expand, warm start)")
    print(f"OCP solves           {t.size}")
    print(f"median solve [ms]    {np.median(t):.2f}")
    print(f"p95 solve [ms]       {np.percentile(t, 95):.2f}")
    print(f"failures per 1000    {1000.0 * failures / max(t.size, 1):.1f}")
    print(f"wall MPC / EMPC      {walls['mpc']:.2f} s / {walls['empc']:.2f} s = "
          f"{walls['mpc'] / walls['empc']:.2f}x")


if __name__ == "__main__":
    main()
