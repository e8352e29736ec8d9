"""A native stable-baselines3 VecEnv over the batched JAX core (parameter sharing).

Every agent of every env copy is one row: ``num_envs = n_envs × N``, so one shared SB3
policy acts for the whole team (parameter sharing). Episodes end for the whole team at once;
each row of an ended copy gets ``done = True``, its ``terminal_observation`` (the observation
that ended the episode) in ``infos``, and ``TimeLimit.truncated = True`` when the episode hit
``max_steps`` without terminating — SB3 then bootstraps the value of that final observation
(timeouts bootstrap, terminals do not). The next observation of that row is already the reset
one (auto-reset inside the jitted step).

In ``action_mode="trigger"`` the action is Discrete(2) and the base controller runs inside
the jitted step (``base_controller``, a ``baselines.pure.PureController``), so training never
leaves JAX per step.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from auv_marl.envs.render import Renderer
from auv_marl.envs.vector import BatchedFormationEnv


class JaxFormationVecEnv(VecEnv):
    """SB3 ``VecEnv`` whose rows are the agents of ``n_envs`` batched FormationEnv copies.

    Args:
        scenario: Bundled scenario name, path or Scenario.
        n_envs: Number of env copies (rows = n_envs × agents).
        seed: Seed of the batched env (copy e uses its own key derived from it).
        action_mode: ``"trigger"`` (Discrete(2), needs ``base_controller``) or ``"control"``.
        base_controller: The pure base controller of trigger mode.
        **overrides: Scenario overrides.
    """

    def __init__(self, scenario: Any = "training_small", n_envs: int = 64, seed: int = 0,
                 action_mode: str = "trigger", base_controller: Any = None,
                 **overrides: Any) -> None:
        self.batched = BatchedFormationEnv(scenario, n_envs=n_envs, seed=seed,
                                           action_mode=action_mode,
                                           base_controller=base_controller,
                                           **overrides)
        self.n_copies = n_envs
        self.n_agents = self.batched.n_agents
        clip = self.batched.scenario.sensing.clip
        observation_space = gymnasium.spaces.Box(-clip, clip, (self.batched.obs_dim,), np.float32)
        if action_mode == "trigger":
            action_space: gymnasium.spaces.Space = gymnasium.spaces.Discrete(2)
        else:
            action_space = gymnasium.spaces.Box(-1.0, 1.0, (self.batched.action_dim,), np.float32)
        super().__init__(n_envs * self.n_agents, observation_space, action_space)
        self.action_mode = action_mode
        self._actions: np.ndarray | None = None
        self._seed = seed

    def _rows(self, array: Any) -> np.ndarray:
        array = np.array(array)  # a writable copy (torch refuses read-only buffers)
        return array.reshape((self.num_envs,) + array.shape[2:])

    def reset(self) -> np.ndarray:
        """Reset every copy (seeded at construction or by :meth:`seed`)."""
        seed = self._seeds[0] if getattr(self, "_seeds", None) else None
        obs = self.batched.reset(seed if seed is not None else None)
        self._seeds = []
        return self._rows(obs)

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions (one row per agent of each copy)."""
        self._actions = np.asarray(actions)

    def step_wait(self):
        """Step all copies; returns (obs, rewards, dones, infos) with one entry per row."""
        if self._actions is None:
            raise RuntimeError("step_async() must be called before step_wait()")
        if self.action_mode == "trigger":
            actions = self._actions.reshape(self.n_copies, self.n_agents, 1).astype(np.float32)
        else:
            actions = self._actions.reshape(self.n_copies, self.n_agents, -1)
        obs, reward, terminated, truncated, info = self.batched.step(actions)
        terminated, truncated = np.asarray(terminated), np.asarray(truncated)
        done_copies = terminated | truncated
        dones = np.repeat(done_copies, self.n_agents)
        final = self._rows(info["final_observation"]) if done_copies.any() else None
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        for row in np.flatnonzero(dones):
            copy = row // self.n_agents
            infos[row] = {
                "terminal_observation": final[row],
                "TimeLimit.truncated": bool(truncated[copy] and not terminated[copy]),
            }
        self._actions = None
        return self._rows(obs), self._rows(reward).astype(np.float32), dones, infos

    def seed(self, seed: int | None = None):
        """Use ``seed`` at the next reset."""
        self._seeds = [seed]
        return [seed] * self.num_envs

    def close(self) -> None:
        """Nothing to release."""

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        """Attributes of the underlying batched env, repeated per row."""
        return [getattr(self.batched, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        """Setting attributes per row is not supported (rows share one batched env)."""
        raise AttributeError(
            f"JaxFormationVecEnv: cannot set {attr_name!r} per row; rows share one batched env"
        )

    def env_method(self, method_name: str, *method_args, indices: Any = None,
                   **method_kwargs) -> list[Any]:
        """Call a method of the batched env once (all rows), result repeated per row.

        Raises:
            ValueError: ``indices`` names a subset of the rows: every row shares the one
                batched env, so e.g. ``reset`` cannot act on some rows only.
        """
        rows = list(self._get_indices(indices))
        if sorted(rows) != list(range(self.num_envs)):
            raise ValueError(
                f"JaxFormationVecEnv.env_method({method_name!r}, indices={indices!r}): rows "
                f"share one batched env of {self.n_copies} copies, so a method acts on all "
                f"{self.num_envs} rows; call it without indices"
            )
        result = getattr(self.batched, method_name)(*method_args, **method_kwargs)
        return [result] * len(rows)

    def get_images(self) -> list[np.ndarray]:
        """One RGB frame per row: the row's copy drawn by the FormationEnv renderer."""
        import jax

        if self.batched.state is None:
            raise RuntimeError("call reset() before get_images()")
        renderer = Renderer(self.batched.spec)
        frames = []
        for copy in range(self.n_copies):
            state = jax.tree_util.tree_map(lambda x, c=copy: np.asarray(x[c]),
                                           self.batched.state)
            renderer.clear_trails()
            frames.extend([renderer.draw(state)] * self.n_agents)
        return frames

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        """No gymnasium wrappers inside."""
        return [False] * len(self._get_indices(indices))
