"""Cost of ``rollout --video``: the episode with frames and the GIF, against the bare episode.

Same scenario, policy and seed, measured in one process, median of REPEATS interleaved runs:
the episode alone, the episode rendering every step (``FrameRecorder``), and writing the GIF;
prints their ratio (the video's cost in multiples of the run).

Usage: python bench/video.py [--repeats 3] [--steps 250]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import auv_marl
from auv_marl.baselines import make_policy
from auv_marl.envs.render import write_gif
from auv_marl.rollout import FrameRecorder, run_episode

CASES = (("empc_obstacle_free", "empc"), ("empc_obstacles", "empc"),
         ("training_small", "formation_pd"))


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--steps", type=int, default=250)
    args = parser.parse_args()
    for scenario, policy in CASES:
        bare, video = [], []
        for _ in range(args.repeats):
            start = time.perf_counter()
            run_episode(auv_marl.make_env(scenario), make_policy(policy), 0, args.steps)
            bare.append(time.perf_counter() - start)
            start = time.perf_counter()
            frames = FrameRecorder()
            env = auv_marl.make_env(scenario, render_mode="rgb_array")
            run_episode(env, make_policy(policy), 0, args.steps, hooks=[frames])
            with tempfile.TemporaryDirectory() as folder:
                write_gif(frames.frames, Path(folder) / "run.gif")
            video.append(time.perf_counter() - start)
        b, v = statistics.median(bare), statistics.median(video)
        print(f"{scenario:20s} {policy:13s} run {b:6.2f} s   with video {v:6.2f} s   "
              f"{v / b:5.2f}x  ({len(frames.frames)} frames)")


if __name__ == "__main__":
    main()
