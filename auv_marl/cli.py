"""The ``auv-marl`` command line.

``auv-marl scenarios`` lists the bundled scenarios; ``auv-marl rollout SCENARIO --policy P``
runs one episode with a registered policy and prints the episode metrics (``--json`` for one
JSON object, ``--plot`` for a trajectory/error figure, ``--video`` for an animated GIF);
``auv-marl reproduce PAPER`` runs a paper's reproduction and prints its tables.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import math
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from auv_marl.config import ConfigError
from auv_marl.evaluation.spread import PerturbedStarts
from auv_marl.rollout import FrameRecorder, TrajectoryRecorder, run_episode
from auv_marl.scenario import parse_override

REPRODUCTIONS = {
    "empc": "auv_marl.evaluation.reproduce_empc",
    "lmi": "auv_marl.evaluation.reproduce_lmi",
    "pt-adrc": "auv_marl.evaluation.reproduce_pt_adrc",
    "drpsc": "auv_marl.evaluation.reproduce_drpsc",
    "lyap-opt": "auv_marl.evaluation.reproduce_lyap_opt",
}
"""``auv-marl reproduce NAME`` → module with ``reproduce(quick, plots_dir, seed, starts)`` and
``format_report(result)``; ``starts`` is an ``evaluation.spread.PerturbedStarts``."""


DEFAULT_EVALUATE_POLICIES = "learned,always,periodic:4,et:0.1"


def available_reproductions() -> list[str]:
    """Reproduction names whose module is installed."""
    return [name for name, module in REPRODUCTIONS.items() if importlib.util.find_spec(module)]


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def _plot(record: dict, scenario: str, path: str) -> None:
    """Trajectories with obstacles and start/end markers; formation error; clearances."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from auv_marl.envs.render import draw_obstacles

    positions = np.asarray(record["positions"])
    leader = np.asarray(record["leader"])
    t = np.asarray(record["time"])
    fig = plt.figure(figsize=(13, 5))
    ax = fig.add_subplot(1, 3, 1, projection="3d")
    draw_obstacles(ax, record["obstacles"])
    ax.plot(leader[:, 0], leader[:, 1], leader[:, 2], "r--", label="leader")
    for i, name in enumerate(record["agents"]):
        (line,) = ax.plot(positions[:, i, 0], positions[:, i, 1], positions[:, i, 2], lw=1,
                          label=name)
        ax.scatter(*positions[0, i], color=line.get_color(), marker="o", s=18)
        ax.scatter(*positions[-1, i], color=line.get_color(), marker="s", s=18)
    ax.scatter([], [], [], color="k", marker="o", s=18, label="start")
    ax.scatter([], [], [], color="k", marker="s", s=18, label="end")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(scenario)
    ax.legend(loc="upper left", fontsize=7)
    ax2 = fig.add_subplot(1, 3, 2)
    ax2.semilogy(t, np.maximum(record["max_error"], 1e-6))
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("max formation error [m]")
    ax2.grid(True, which="both", alpha=0.3)
    ax3 = fig.add_subplot(1, 3, 3)
    clearance = np.asarray(record["clearance"], float)
    if np.isfinite(clearance).any():
        ax3.plot(t, clearance, label="min obstacle clearance")
        ax3.axhline(record["vehicle_radius"], color="C0", ls=":", lw=1,
                    label=f"vehicle radius {record['vehicle_radius']:g} m")
    ax3.plot(t, record["vehicle_distance"], color="C1", label="min inter-vehicle distance")
    ax3.axhline(record["collision_radius"], color="C1", ls=":", lw=1,
                label=f"collision radius {record['collision_radius']:g} m")
    ax3.set_xlabel("t [s]")
    ax3.set_ylabel("distance [m]")
    ax3.grid(True, alpha=0.3)
    ax3.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _print_metrics(metrics: dict[str, Any]) -> None:
    print(f"scenario {metrics['scenario']}  policy {metrics['policy']}")
    for key in (
        "steps",
        "time_s",
        "formation_rmse",
        "final_formation_error",
        "convergence_time_s",
        "min_clearance",
        "min_inter_vehicle_distance",
        "collisions",
        "transmissions",
        "transmission_rate",
        "control_effort",
        "saturated_fraction",
        "wall_time_s",
        "policy_wall_time_s",
    ):
        value = metrics[key]
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        print(f"  {key:28s} {text}")
    lengths = metrics["path_length"]
    print(f"  {'path_length [m]':28s} " + ", ".join(f"{k} {v:.2f}" for k, v in lengths.items()))
    stats = {k: v for k, v in metrics.get("policy_stats", {}).items() if np.isscalar(v)}
    if stats:
        print(f"  {'policy stats':28s} " + ", ".join(
            f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in stats.items()))
    if metrics["numerical_failure"]:
        print(f"  numerical failure: {metrics['numerical_failure']}")


class UsageError(Exception):
    """A mistake in the command line or its inputs: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """``ArgumentParser`` whose errors are one line (``auv-marl rollout: error: …``), exit 2."""

    def error(self, message: str):  # noqa: D102 (argparse API)
        raise UsageError(f"{self.prog}: error: {message}")


def _seed(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"seeds are integers >= 0, got {value}")
    return value


def _output_path(text: str) -> str:
    """An output file whose folder exists and is writable, checked before a run starts."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a directory, expected a file path")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise argparse.ArgumentTypeError(f"{text!r}: folder {str(folder)!r} is not writable")
    return text


def _device(text: str) -> str:
    if text == "auto":
        return text
    import torch

    try:
        torch.device(text)
    except (RuntimeError, ValueError) as error:
        raise argparse.ArgumentTypeError(f"unknown torch device {text!r}: {error}") from error
    return text


def _check_policy_fits(env: Any, policy: Any, seed: int, what: str) -> None:
    """Reset ``policy`` on ``env``: a scenario it cannot drive is a user error, not a crash."""
    env.reset(seed=seed)
    try:
        policy.reset(env, seed)
    except ValueError as error:
        raise UsageError(f"{what} does not fit scenario {env.scenario.name!r}: {error}") from error


def _build_parser() -> argparse.ArgumentParser:
    from auv_marl.baselines import list_policies

    parser = _Parser(prog="auv-marl", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("scenarios", help="list the bundled scenarios")
    roll = sub.add_parser("rollout", help="run one episode and print its metrics")
    roll.add_argument("scenario", help="bundled scenario name or YAML path")
    roll.add_argument("--policy", default="formation_pd", choices=list_policies(),
                      help="registered policy (each paper's controllers fit its own scenarios: "
                      "empc/mpc/backstepping -> empc_*, pt_adrc/adrc/fixed_time -> "
                      "pt_adrc_spiral_dive, drpsc/ftsmc/smc -> drpsc_auv_usv, lmi_consensus "
                      "-> lmi_spiral_delay*; formation_pd, zero and random fit any)")
    roll.add_argument("--steps", type=int, default=None, help="default: the scenario's max_steps")
    roll.add_argument("--seed", type=_seed, default=None, help="default: the scenario's seed")
    roll.add_argument("--plot", type=_output_path, default=None,
                      help="write a trajectory/error PNG here")
    roll.add_argument("--video", type=_output_path, default=None,
                      help="write an animated GIF here")
    roll.add_argument("--json", action="store_true", help="print one JSON object")
    roll.add_argument("--set", dest="overrides", action="append", default=[],
                      metavar="PATH=VALUE", type=_override,
                      help="scenario override, repeatable, VALUE as YAML "
                      "(e.g. --set comm.channels[0].loss.p=0.2 --set team[0].count=4)")
    rep = sub.add_parser("reproduce", help="reproduce a paper's results and print its tables")
    rep.add_argument("paper", choices=available_reproductions())
    rep.add_argument("--json", action="store_true", help="print one JSON object")
    rep.add_argument("--plots", default=None, help="write the paper's figures into this folder")
    rep.add_argument("--quick", action="store_true", help="shortened runs (seconds)")
    rep.add_argument("--seed", type=_seed, default=0, help="first seed of the perturbed starts")
    rep.add_argument("--starts", type=int, default=None,
                     help="number of perturbed starts each figure is measured over "
                     "(default: 10, --quick: 2)")
    rep.add_argument("--jitter", type=float, default=1e-6,
                     help="[m] half-width of the uniform initial-position perturbation")
    tr = sub.add_parser("train", help="train a shared PPO policy from a training config")
    tr.add_argument("config", help="bundled config name (configs/train) or YAML path")
    tr.add_argument("--seed", type=_seed, default=None, help="default: the config's seed")
    tr.add_argument("--device", type=_device, default="auto",
                    help="torch device: auto, cpu, cuda, cuda:N")
    tr.add_argument("--resume", default=None, help="checkpoint .zip to continue from")
    tr.add_argument("--total-timesteps", type=int, default=None,
                    help="override the config's total_timesteps (e.g. 2048 for a quick run)")
    tr.add_argument("--log-dir", default=None, help="default: the config's log_dir")
    tr.add_argument("--no-progress", action="store_true", help="no progress bar")
    tr.add_argument("--engine", choices=("sb3", "rllib"), default=None,
                    help="training engine (default: the config's, sb3); rllib needs the "
                    "distributed extra")
    tr.add_argument("--address", default=None,
                    help="rllib: Ray cluster to join (e.g. auto, HOST:6379); default local")
    ev = sub.add_parser("evaluate", help="compare broadcast triggers on held-out seeds")
    ev.add_argument("scenario", help="bundled scenario name or YAML path")
    ev.add_argument("--policies", default=None,
                    help="comma-separated: learned[:PATH], always, periodic:K, et:EPS "
                    f"(default: {DEFAULT_EVALUATE_POLICIES})")
    ev.add_argument("--policy", action="append", default=[], dest="policy_list",
                    metavar="SPEC", help="one more policy, not split at commas (e.g. "
                    "learned:PATH whose PATH has a comma); repeatable")
    ev.add_argument("--episodes", type=int, default=10, help="episodes per policy (>= 2)")
    ev.add_argument("--seed", type=_seed, default=0, help="base of the held-out seeds")
    ev.add_argument("--json", action="store_true", help="print one JSON object")
    ev.add_argument("--plot", type=_output_path, default=None,
                    help="write the Pareto plot (sweeps scripted triggers)")
    ev.add_argument("--engine", choices=("serial", "ray"), default="serial",
                    help="ray: episodes in parallel Ray tasks (needs the distributed extra)")
    ev.add_argument("--address", default=None,
                    help="ray: cluster to join (e.g. auto, HOST:6379); default a local instance")
    return parser


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("auv-marl")
    except PackageNotFoundError:
        return "unknown"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``auv-marl`` console script; user errors: one line, exit status 2."""
    try:
        return _run(_build_parser().parse_args(argv))
    except (UsageError, ConfigError) as error:
        print(f"auv-marl: error: {error}" if not str(error).startswith("auv-marl")
              else str(error), file=sys.stderr)
        return 2


def _run(args: argparse.Namespace) -> int:
    import auv_marl
    from auv_marl.baselines import make_policy

    if args.command == "train":
        return _train(args)
    if args.command == "evaluate":
        return _evaluate(args)
    if args.command == "reproduce":
        return _reproduce(args)
    if args.command == "scenarios":
        for name in auv_marl.list_scenarios():
            scenario = auv_marl.load_scenario(name)
            print(f"{name:24s} {scenario.n_followers:3d} agents  {scenario.paper}")
        return 0

    if args.steps is not None and args.steps < 1:
        raise UsageError(f"--steps must be >= 1, got {args.steps}")
    env = auv_marl.make_env(args.scenario, render_mode="rgb_array" if args.video else None,
                            **dict(args.overrides))
    seed = env.scenario.seed if args.seed is None else args.seed
    policy = make_policy(args.policy)
    _check_policy_fits(env, policy, seed, f"policy {args.policy!r}")
    trajectory = TrajectoryRecorder(env) if args.plot else None
    frames = FrameRecorder() if args.video else None
    metrics = run_episode(env, policy, seed, args.steps,
                          [hook for hook in (trajectory, frames) if hook is not None])
    if args.plot:
        _plot(trajectory.data, env.scenario.name, args.plot)
    if args.video:
        from auv_marl.envs.render import write_gif

        write_gif(frames.frames, args.video, fps=max(1, int(round(1.0 / env.scenario.dt))))
    if args.json:
        print(json.dumps(_jsonable(metrics), sort_keys=True))
    else:
        _print_metrics(metrics)
    return 0


def _train(args: argparse.Namespace) -> int:
    from auv_marl.training.train import load_train_config, train, trained_timesteps

    if args.total_timesteps is not None and args.total_timesteps < 1:
        raise UsageError(f"--total-timesteps must be >= 1, got {args.total_timesteps}")
    if args.resume is not None and not Path(args.resume).exists():
        raise UsageError(f"--resume {args.resume!r}: no such checkpoint")
    changes = {k: v for k, v in (("seed", args.seed), ("total_timesteps",
               args.total_timesteps), ("log_dir", args.log_dir),
               ("engine", args.engine)) if v is not None}
    config = load_train_config(args.config, **changes)
    if config.engine == "rllib":
        from auv_marl.training.ray_cluster import require
        from auv_marl.training.rllib_engine import format_summary, train_rllib

        try:
            require("ray.rllib")
        except ImportError as error:
            raise UsageError(str(error)) from error
        summary = train_rllib(config, resume=args.resume, device=args.device,
                              progress=not args.no_progress, address=args.address)
        print(format_summary(summary))
        return 0
    if args.address is not None:
        raise UsageError("--address needs --engine rllib (or engine: rllib in the config)")
    if args.resume is not None and not Path(args.resume).is_file():
        raise UsageError(f"--resume {args.resume!r}: expected an SB3 checkpoint .zip file")
    if config.adapter == "jax":
        _note("compiling the batched JAX env and its base controller (the first PPO rollout "
              "waits for it; about a minute on a 2-core CPU)")
    final = train(config, resume=args.resume, device=args.device,
                  progress=not args.no_progress)
    steps = trained_timesteps(config)
    rounded = "" if steps == config.total_timesteps else (
        f" (requested {config.total_timesteps}, rounded up to whole PPO rollouts)")
    print(f"trained {steps} steps{rounded}; model: {final}")
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    import auv_marl
    from auv_marl.evaluation.triggers import (
        episode_seeds,
        evaluate,
        format_table,
        make_trigger_policy,
        pareto_plot,
    )

    if args.episodes < 2:
        raise UsageError(f"--episodes must be >= 2 for confidence intervals, got {args.episodes}")
    listed = args.policies
    if listed is None and not args.policy_list:
        listed = DEFAULT_EVALUATE_POLICIES
    specs = [s.strip() for s in (listed or "").split(",") if s.strip()] + args.policy_list
    if listed is not None and not [s for s in listed.split(",") if s.strip()]:
        raise UsageError(f"--policies {listed!r}: names no policy")
    if args.address is not None and args.engine != "ray":
        raise UsageError("--address needs --engine ray")
    if args.engine == "ray":
        from auv_marl.training.ray_cluster import require

        try:
            require("ray")
        except ImportError as error:
            raise UsageError(str(error)) from error
    env = auv_marl.make_env(args.scenario)
    for spec in specs:
        try:
            policy = make_trigger_policy(spec)
        except ValueError as error:
            raise UsageError(f"--policies: {error}") from error
        _check_policy_fits(env, policy, episode_seeds(1, args.seed)[0], f"policy {spec!r}")
    result = evaluate(args.scenario, specs, args.episodes, args.seed,
                      sweep=args.plot is not None, engine=args.engine,
                      address=args.address, progress=_progress_line())
    if args.plot:
        pareto_plot(result, args.plot)
    print(json.dumps(_jsonable(result), sort_keys=True) if args.json else format_table(result))
    return 0


def _override(text: str) -> tuple[str, Any]:
    """``--set PATH=VALUE`` → ``(path, value)`` (argparse type; errors exit 2 in one line)."""
    try:
        return parse_override(text)
    except ConfigError as error:
        raise argparse.ArgumentTypeError(str(error)) from error


def _note(message: str) -> None:
    """One status line on stderr (stdout stays the result, e.g. for ``--json``)."""
    print(f"auv-marl: {message}", file=sys.stderr, flush=True)


def _progress_line():
    """``progress(name, done, total)`` redrawing one stderr line, or None when not a TTY."""
    if not sys.stderr.isatty():
        return None

    def progress(name: str, done: int, total: int) -> None:
        end = "\n" if done == total else ""
        print(f"\rauv-marl: {name}: episode {done}/{total}", end=end, file=sys.stderr,
              flush=True)

    return progress


def _reproduce(args: argparse.Namespace) -> int:
    module = importlib.import_module(REPRODUCTIONS[args.paper])
    n_starts = args.starts if args.starts is not None else (2 if args.quick else 10)
    try:
        starts = PerturbedStarts(n=n_starts, jitter=args.jitter, first_seed=args.seed)
    except ValueError as error:
        raise UsageError(str(error)) from error
    if args.plots:
        try:
            Path(args.plots).mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise UsageError(f"--plots {args.plots!r}: {error}") from error
    _note(f"reproduce {args.paper}: {starts.n} perturbed start(s) per figure"
          f"{' (quick)' if args.quick else ''}; jitted loops compile on their first call")
    result = module.reproduce(quick=args.quick, plots_dir=args.plots, seed=args.seed,
                              starts=starts)
    if args.json:
        print(json.dumps(_jsonable(result), sort_keys=True))
    else:
        print(module.format_report(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
