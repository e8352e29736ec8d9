"""Per-agent controller step time of DRPSC, FTSMC, SMC (and PT-ADRC) against the env step.

Two measurements, all in this process (``uptime`` load is printed: the numbers are wall-clock
and move with the machine's load):

1. ``policy.act(views)`` divided by the number of agents, median and p95 over ``--steps``
   steps, for each controller with the jitted JAX step (``backend="jax"``, the default)
   and the numpy reference; next to ``env.step`` and ``env.local_views()`` of the same run
   (DRPSC family on ``drpsc_auv_usv``; PT-ADRC on ``pt_adrc_spiral_dive``).
2. Inside the jitted closed loop (``reproduce_drpsc.make_runner``: ``rollout.scan_from``
   with the pure DRPSC controller, what ``auv-marl reproduce drpsc`` runs): wall time per
   closed-loop step (controller + plant + networks, 5 agents) over ``--loop-steps`` steps,
   median of ``--repeats`` runs, and the same loop with the controller's output replaced
   by zeros (plant + networks only); their difference / 5 is the controller's per-agent
   step.

Usage: python bench/controller_step.py [--steps 300] [--loop-steps 5000] [--repeats 3]
       [--no-loop]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import auv_marl
import auv_marl.baselines.drpsc  # noqa: F401
import auv_marl.baselines.pt_adrc  # noqa: F401
from auv_marl import functional
from auv_marl.baselines.drpsc.policy import team_controller
from auv_marl.baselines.policy import make_policy
from auv_marl.evaluation import reproduce_drpsc

DRPSC_FAMILY = ("drpsc", "ftsmc", "smc")


def _row(label: str, xs) -> str:
    xs = np.asarray(xs) * 1e6
    return f"{label:34}{np.median(xs):12.1f}{np.percentile(xs, 95):12.1f}"


def time_policy(name: str, scenario: str, steps: int, **kwargs) -> list[str]:
    """Rows for ``name``'s act / agent, env.step and env.local_views (same run)."""
    env = auv_marl.make_env(scenario)
    policy = make_policy(name, **kwargs)
    env.reset(seed=0)
    policy.reset(env, 0)
    n = len(env.possible_agents)
    env.step(policy.act(env.local_views()))  # compile / warm up
    act, step, views_t = [], [], []
    for _ in range(steps):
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
    tag = f"{name}[{kwargs['backend']}]" if "backend" in kwargs else name
    return [_row(f"{tag} act / agent", act), _row("  env.step (whole team)", step),
            _row("  env.local_views (whole team)", views_t)]


def time_loop(law: str, trigger: str, steps: int, repeats: int) -> tuple[float, float]:
    """(s per closed-loop step, s per plant-only step) of the jitted loop, medians."""
    jax, _ = functional.jax_namespace()
    env = auv_marl.make_env("drpsc_auv_usv", max_steps=steps)
    team = team_controller(env.spec_core, law, trigger)
    out = []
    for zero in (False, True):
        if zero:  # same loop, controller output replaced by zeros (plant + networks only)
            team.actions = lambda state, xp=np: tuple(
                xp.zeros_like(t.held) for t in state.trigger)
            team.step = lambda state, *args, **kw: state
        with jax.enable_x64(True):
            run = reproduce_drpsc.make_runner(team, steps)
            args = reproduce_drpsc.start_carry(team, env.spec_core, reproduce_drpsc.Start(0))
            compiled = run.lower(*args).compile()
            walls = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                jax.block_until_ready(compiled(*args))
                walls.append((time.perf_counter() - t0) / steps)
        out.append(float(np.median(walls)))
    return out[0], out[1]


def main() -> None:
    """Print both tables."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--loop-steps", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-loop", action="store_true")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    print(f"{'policy.act per agent [us]':34}{'median':>12}{'p95':>12}")
    for name in DRPSC_FAMILY:
        for backend in ("jax", "numpy"):
            print("\n".join(time_policy(name, "drpsc_auv_usv", args.steps, backend=backend)))
    print("\n".join(time_policy("pt_adrc", "pt_adrc_spiral_dive", args.steps)))
    if args.no_loop:
        return
    print(f"\njitted closed loop, {args.loop_steps} steps, median of {args.repeats} [us]")
    print(f"{'controller':12}{'loop/step':>12}{'plant/step':>12}{'ctrl/agent':>12}")
    for law, trigger in (("drpsc", "memory"), ("ftsmc", "relative"), ("smc", "relative")):
        loop, plant = time_loop(law, trigger, args.loop_steps, args.repeats)
        print(f"{law:12}{loop * 1e6:12.1f}{plant * 1e6:12.1f}{(loop - plant) / 5 * 1e6:12.1f}")
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
