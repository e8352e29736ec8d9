"""Per-agent controller step time of DRPSC, FTSMC and SMC against the env step (same run).

Prints median and p95 of ``policy.act(views)`` divided by the number of agents, and of
``env.step`` and ``env.local_views()``, on ``drpsc_auv_usv``, all measured in this process.

Usage: python bench/controller_step.py [--steps 300]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import auv_marl
import auv_marl.baselines.drpsc  # noqa: F401
from auv_marl.baselines.policy import make_policy


def main() -> None:
    """Time each controller for ``--steps`` steps and print the table."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=300)
    args = parser.parse_args()
    print(f"{'what':22}{'median [us]':>14}{'p95 [us]':>12}")
    for name in ("drpsc", "ftsmc", "smc"):
        env = auv_marl.make_env("drpsc_auv_usv")
        policy = make_policy(name)
        env.reset(seed=0)
        policy.reset(env, 0)
        n = len(env.possible_agents)
        act, step, views_t = [], [], []
        for _ in range(args.steps):
            t0 = time.perf_counter()
            views = env.local_views()
            t1 = time.perf_counter()
            actions = policy.act(views)
            t2 = time.perf_counter()
            env.step(actions)
            t3 = time.perf_counter()
            views_t.append(t1 - t0)
            act.append((t2 - t1) / n)
            step.append(t3 - t2)
        for label, xs in ((f"{name} act / agent", act), ("env.step", step),
                          ("env.local_views", views_t)):
            xs = np.asarray(xs) * 1e6
            print(f"{label:22}{np.median(xs):14.0f}{np.percentile(xs, 95):12.0f}")


if __name__ == "__main__":
    main()
