"""The closed loop: env + network + controller, one engine for every caller.

Two loops over the same functional env (``auv_marl.functional``):

- :func:`run_episode`, the host loop: any :class:`~auv_marl.baselines.policy.Policy` (scripted,
  solver-backed or learned) acts on the agents' LocalViews of a ``FormationEnv``; hooks
  record what the caller needs after every step (:class:`TrajectoryRecorder` for plots,
  :class:`FrameRecorder` for videos).
- :func:`scan_episode` / :func:`scan_from`, the compiled loop: a pure controller
  (``baselines.pure.PureController``) and the env step
  run inside one ``jax.lax.scan`` (jit and vmap it over keys to run many episodes at once);
  a pure ``record(state, policy_state, obs, reward, info)`` gives the per-step outputs.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from auv_marl import functional
from auv_marl.envs import core

StepHook = Callable[[Any, dict], None]
"""Called as ``hook(env, infos)`` after every step of :func:`run_episode`."""


def run_episode(
    env: Any,
    policy: Any,
    seed: int,
    steps: int | None = None,
    hooks: Sequence[StepHook] = (),
) -> dict[str, Any]:
    """Run one episode of ``env`` under ``policy``; returns the episode metrics.

    Args:
        env: A FormationEnv in control mode.
        policy: A Policy (reset here on ``env`` and ``seed``, after the env).
        seed: Episode seed.
        steps: Stop after this many steps (default: until the episode ends).
        hooks: Called as ``hook(env, infos)`` after every step.

    Returns:
        ``env.episode_metrics()`` plus ``wall_time_s`` (the loop), ``policy_wall_time_s`` (inside
        ``policy.act``), ``policy``, ``policy_stats`` and ``scenario``.

    """
    env.reset(seed=seed)
    policy.reset(env, seed)
    limit = env.scenario.max_steps if steps is None else steps
    start = time.perf_counter()
    acting = 0.0
    for _ in range(limit):
        if not env.agents:
            break
        views = env.local_views()
        before = time.perf_counter()
        actions = policy.act(views)
        acting += time.perf_counter() - before
        _, _, _, _, infos = env.step(actions)
        for hook in hooks:
            hook(env, infos)
    metrics = env.episode_metrics()
    metrics["wall_time_s"] = time.perf_counter() - start
    metrics["policy_wall_time_s"] = acting
    metrics["policy"] = policy.name
    metrics["policy_stats"] = policy.stats()
    metrics["scenario"] = env.scenario.name
    return metrics


class TrajectoryRecorder:
    """Step hook keeping what a trajectory plot shows, per step after it.

    ``data`` holds lists ``positions`` (N, 3), ``leader`` (3,), ``max_error``, ``time``,
    ``clearance`` (smallest obstacle clearance over the team) and ``vehicle_distance``
    (smallest inter-vehicle distance), and the static ``obstacles``, ``vehicle_radius``,
    ``collision_radius`` and ``agents`` of the env.
    """

    def __init__(self, env: Any) -> None:
        self.data: dict[str, Any] = {
            "positions": [], "leader": [], "max_error": [], "time": [], "clearance": [],
            "vehicle_distance": [], "obstacles": env.spec_core.obstacles.obstacles,
            "vehicle_radius": env.scenario.vehicle_radius,
            "collision_radius": env.scenario.collision_radius,
            "agents": list(env.possible_agents),
        }

    def __call__(self, env: Any, infos: dict) -> None:
        """Append the state after this step."""
        state = env.core_state
        data = self.data
        data["positions"].append(core.positions(env.spec_core, state, np))
        data["leader"].append(np.asarray(state.leader[:3]))
        data["time"].append(state.step * env.scenario.dt)
        live = [i for i in infos.values() if "formation_error" in i]  # none after a failure
        data["max_error"].append(max((i["formation_error"] for i in live), default=np.nan))
        data["clearance"].append(min((i["obstacle_clearance"] for i in live), default=np.nan))
        data["vehicle_distance"].append(
            min((i["vehicle_distance"] for i in live), default=np.nan))


class FrameRecorder:
    """Step hook appending ``env.render()`` (env in ``rgb_array`` mode) to ``frames``."""

    def __init__(self) -> None:
        self.frames: list[np.ndarray] = []

    def __call__(self, env: Any, infos: dict) -> None:
        """Append the frame after this step."""
        self.frames.append(env.render())


def scan_episode(
    spec: Any,
    controller: Any,
    key: Any,
    n_steps: int,
    record: Callable[..., Any] | None = None,
):
    """One episode of ``n_steps`` in ``jax.lax.scan`` (call under ``jax.jit``/``jax.vmap``).

    Resets from ``key`` and runs :func:`scan_from`.

    Args:
        spec: ``functional.build(...)`` of the scenario.
        controller: A ``baselines.pure.PureController`` (traced with ``xp = jax.numpy``).
        key: JAX PRNG key of the episode (reset, every step's noise and the controller's).
        n_steps: Steps to run (static).
        record: See :func:`scan_from`.

    Returns:
        ``(final EnvState, final policy state, outputs stacked over steps, done per step)``.

    """
    jax, jnp = functional.jax_namespace()
    reset_key, key = jax.random.split(key)
    state, _ = functional.reset(spec, reset_key)
    return scan_from(spec, controller, state, controller.init(spec, state, jnp), key, n_steps,
                     record)


def scan_from(
    spec: Any,
    controller: Any,
    state: Any,
    policy_state: Any,
    key: Any,
    n_steps: int,
    record: Callable[..., Any] | None = None,
):
    """``n_steps`` closed-loop steps from a given episode and controller state, in one scan.

    Args:
        spec: ``functional.build(...)`` of the scenario (traced values inside it are fine,
            e.g. a disturbance scaled by a traced factor).
        controller: A ``baselines.pure.PureController``.
        state: The ``functional.EnvState`` to start from (e.g. a numpy env's reset, as JAX
            arrays).
        policy_state: The controller's state at ``state``.
        key: JAX PRNG key of every step's noise and the controller's.
        n_steps: Steps to run (static). Steps after the episode ended leave both states as
            they were (``done`` stays True in the outputs).
        record: ``record(state, policy_state, obs, reward, info) -> pytree`` of per-step
            outputs after each step; default the reward.

    Returns:
        ``(final EnvState, final policy state, outputs stacked over steps, done per step)``.

    """
    jax, jnp = functional.jax_namespace()
    record = record or (lambda state, policy_state, obs, reward, info: reward)

    def body(carry, step_key):
        state, policy_state, done = carry
        act_key, env_key = jax.random.split(step_key)
        controls, transmit, new_policy_state = controller.act(spec, state, policy_state,
                                                              act_key, jnp)
        new_state, obs, reward, terminated, truncated, info = functional.step_controls(
            spec, state, controls, transmit, env_key
        )
        out = record(new_state, new_policy_state, obs, reward, info)
        keep = lambda new, old: jnp.where(done, old, new)  # noqa: E731
        new_state = jax.tree_util.tree_map(keep, new_state, state)
        new_policy_state = jax.tree_util.tree_map(keep, new_policy_state, policy_state)
        done = done | terminated | truncated
        return (new_state, new_policy_state, done), (out, done)

    carry = (state, policy_state, jnp.asarray(False))
    (state, policy_state, _), (outputs, done) = jax.lax.scan(
        body, carry, jax.random.split(key, n_steps)
    )
    return state, policy_state, outputs, done


__all__ = [
    "FrameRecorder",
    "StepHook",
    "TrajectoryRecorder",
    "run_episode",
    "scan_episode",
    "scan_from",
]
