"""Record, or compare against a recording, episodes of every bundled scenario.

The bit-identity check for refactors of the closed loop: before a change, record every
scenario under seeded random actions and under its paper controller; after it, compare. Each
episode stores per step the observations, rewards, the full core state (leader, every group,
applied inputs, current) and the transmit flags.

Usage::

    python bench/record_episodes.py record DIR [--steps N]
    python bench/record_episodes.py compare DIR [--steps N]

``compare`` prints, per scenario and policy, the largest absolute difference of each recorded
array (``0`` means bit-identical) and exits 1 if any differs beyond ``--tolerance``
(default 0).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from auv_marl import make_env
from auv_marl.baselines import make_policy

PAPER_POLICY = {
    "coop_path_following": "coop_path_following",
    "drpsc_auv_usv": "drpsc",
    "empc_obstacle_free": "empc",
    "empc_obstacles": "empc",
    "lmi_spiral_delay": "lmi_consensus",
    "lmi_spiral_delay_auv5": "lmi_consensus",
    "point_stabilization_auv5": "point_stabilization",
    "pt_adrc_spiral_dive": "pt_adrc",
    "stress_hetero_16": "formation_pd",
    "tracking_single": "clf_cbf",
    "training_small": "formation_pd",
}
JITTERED = {"initial_position_jitter": 0.5}  # one more episode per scenario, jitter drawn
SEED = 3


def record_episode(
    scenario: str, policy_name: str, steps: int, **overrides
) -> dict[str, np.ndarray]:
    """Arrays of one seeded episode of ``scenario`` under ``policy_name`` ("random": actions)."""
    env = make_env(scenario, **overrides)
    rng = np.random.default_rng(SEED)
    obs, _ = env.reset(seed=SEED)
    policy = None if policy_name == "random" else make_policy(policy_name, env)
    if policy is not None:
        policy.reset(env, SEED)
    rows: dict[str, list] = {k: [] for k in ("obs", "reward", "leader", "groups", "applied",
                                             "current", "transmit")}
    for _ in range(steps):
        if not env.agents:
            break
        if policy is None:
            actions = {a: rng.uniform(-1, 1, env.action_space(a).shape).astype(np.float32)
                       for a in env.agents}
        else:
            actions = policy.act(env.local_views())
        obs, rewards, _, _, infos = env.step(actions)
        state = env.core_state
        rows["obs"].append(np.stack([obs[a] for a in env.possible_agents if a in obs]))
        rows["reward"].append(np.array([rewards[a] for a in rewards]))
        rows["leader"].append(np.asarray(state.leader))
        rows["groups"].append(np.concatenate([np.ravel(x) for x in state.groups]))
        rows["applied"].append(np.concatenate([np.ravel(u) for u in state.applied]))
        rows["current"].append(np.asarray(state.current))
        rows["transmit"].append(np.array([i.get("transmitted", False) for i in infos.values()]))
    return {k: np.asarray(v) for k, v in rows.items()}


def _episodes(steps: int):
    for scenario, paper in PAPER_POLICY.items():
        for policy in ("random", paper):
            yield scenario, policy, record_episode(scenario, policy, steps)
        yield scenario, "random_jittered", record_episode(scenario, "random", steps, **JITTERED)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; see the module docstring."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("record", "compare"))
    parser.add_argument("directory", type=Path)
    parser.add_argument("--steps", type=int, default=150)
    parser.add_argument("--tolerance", type=float, default=0.0)
    args = parser.parse_args(argv)
    args.directory.mkdir(parents=True, exist_ok=True)
    worst = 0.0
    for scenario, policy, arrays in _episodes(args.steps):
        path = args.directory / f"{scenario}__{policy}.npz"
        if args.mode == "record":
            np.savez(path, **arrays)
            print(f"{scenario:24s} {policy:20s} {len(arrays['reward'])} steps -> {path}")
            continue
        reference = np.load(path)
        diffs = {}
        for key, value in arrays.items():
            ref = reference[key]
            if ref.shape != value.shape:
                diffs[key] = float("inf")
            elif value.size:
                diffs[key] = float(np.max(np.abs(value.astype(float) - ref.astype(float))))
            else:
                diffs[key] = 0.0
        largest = max(diffs.values())
        worst = max(worst, largest)
        detail = " ".join(f"{k}={v:.1e}" for k, v in diffs.items() if v)
        print(f"{scenario:24s} {policy:20s} max |diff| {largest:.3g} {detail}")
    if args.mode == "compare":
        print(f"largest difference over all episodes: {worst:.3g}")
        return 0 if worst <= args.tolerance else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
