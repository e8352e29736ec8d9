"""Single-agent Gymnasium views over FormationEnv (the same pure core, no second physics).

Two views, registered as Gymnasium ids when ``auv_marl`` is imported:

- ``auv_marl/Tracking-v0`` → :class:`TrackingEnv`: one vehicle tracking a reference among
  obstacles (the bundled ``tracking_single`` scenario, or any single-follower scenario);
- ``auv_marl/Centralized-v0`` → :class:`CentralizedEnv`: the whole team of any scenario
  controlled as one agent (concatenated observations and actions, team-summed reward).

Both wrap a :class:`~auv_marl.envs.FormationEnv` in control mode and forward seeds to it, so
``reset(seed=s)`` gives the same episode as ``FormationEnv.reset(seed=s)`` of that scenario.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from auv_marl.envs.formation_env import FormationEnv


def _seed_inner(env: gymnasium.Env, seed: int | None) -> int | None:
    """Seed for the inner FormationEnv: ``seed`` itself, else None (it keeps its own RNG).

    The first unseeded reset draws a seed from the view's ``np_random`` so that
    ``gymnasium.Env``'s RNG and the inner env's RNG stay in step.
    """
    if seed is not None:
        return int(seed)
    if getattr(env, "_inner_seeded", False):
        return None
    return int(env.np_random.integers(0, 2**31 - 1))


class TrackingEnv(gymnasium.Env):
    """One vehicle tracks a moving reference past obstacles (Gymnasium, v0).

    A thin view of :class:`~auv_marl.envs.FormationEnv` over a single-follower scenario
    (default ``tracking_single``: one kinematic AUV, virtual leader on a descending helix,
    offset ``[0, 0, 0]``, two spheres and a cylinder beside the path, episode ends on
    collision, 300 steps of 0.1 s).

    - **Observation**: the agent's FormationEnv observation (``Box(-clip, clip, (obs_dim,),
      float32)``; index table in FormationEnv's docstring; the same space object).
    - **Action**: the agent's control-mode action, ``Box(-1, 1, (m + 1,), float32)``:
      normalized inputs scaled by the vehicle's limits, then the transmit component (the
      agent has no neighbours; in ``tracking_single`` the comm weight is 0, so it is free).
      Finite out-of-range values are clipped; NaN/inf raise ``ValueError``.
    - **Reward**: the agent's FormationEnv reward (formation, obstacle, collision, comm,
      effort terms; each term in ``info["reward_terms"]``).
    - **Episode end**: ``terminated`` on a collision (``terminate_on_collision``) or a
      numerical failure (``info["numerical_failure"] is True``); ``truncated`` at
      ``max_steps``. ``info`` is the agent's FormationEnv info dict (with
      ``"episode_metrics"`` at the end; ``"episode"`` is left to Gymnasium's
      ``RecordEpisodeStatistics`` and SB3's ``Monitor``, which reserve it). Stepping a
      finished episode raises ``RuntimeError``; call reset.
    - ``reset(seed=s)`` seeds the inner env (same seed, same episode); ``options`` is
      accepted and ignored.

    Version history: v0 — first release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(self, scenario: Any = "tracking_single", render_mode: str | None = None,
                 **overrides: Any) -> None:
        """Create the view.

        Args:
            scenario: A single-follower scenario: bundled name, YAML path or Scenario.
            render_mode: None, ``"rgb_array"`` or ``"human"``.
            **overrides: Scenario field overrides (e.g. ``max_steps=100``).

        Raises:
            ValueError: If the scenario has more than one follower.

        """
        self.env = FormationEnv(scenario, render_mode=render_mode, **overrides)
        if len(self.env.possible_agents) != 1:
            raise ValueError(
                f"TrackingEnv: scenario {self.env.scenario.name!r} has "
                f"{len(self.env.possible_agents)} followers, expected 1 "
                "(use CentralizedEnv for teams)"
            )
        self.agent = self.env.possible_agents[0]
        self.render_mode = render_mode
        self.observation_space = self.env.observation_space(self.agent)
        self.action_space = self.env.action_space(self.agent)
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.env.scenario.dt))}
        self._inner_seeded = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode; returns ``(observation, info)``."""
        super().reset(seed=seed)
        inner_seed = _seed_inner(self, seed)
        self._inner_seeded = True
        observations, infos = self.env.reset(seed=inner_seed, options=options)
        return observations[self.agent].copy(), dict(infos[self.agent])

    def step(self, action: Any):
        """Apply ``action``; returns ``(obs, reward, terminated, truncated, info)``."""
        observations, rewards, terminations, truncations, infos = self.env.step(
            {self.agent: action}
        )
        a = self.agent
        return (
            observations[a].copy(),
            float(rewards[a]),
            bool(terminations[a]),
            bool(truncations[a]),
            dict(infos[a]),
        )

    def render(self):
        """Render the inner env: an RGB frame (``rgb_array``) or a window (``human``)."""
        return self.env.render()

    def close(self) -> None:
        """Release the renderer (safe to call twice)."""
        self.env.close()


class CentralizedEnv(gymnasium.Env):
    """The whole team of a scenario as one Gymnasium agent (v0).

    For centralised single-agent RL and for sanity checks of MARL results.

    - **Observation**: the concatenation, in ``possible_agents`` order, of every agent's
      FormationEnv observation: ``Box`` of shape ``(N · obs_dim,)``, float32, with the
      per-agent bounds concatenated. Block ``i`` is agent ``possible_agents[i]``.
    - **Action**: the concatenation of every agent's control-mode action:
      ``Box(-1, 1, (N · (m + 1),), float32)``; block ``i`` (length ``m + 1``) goes to agent
      ``i`` (normalized inputs, then transmit). Out-of-range finite values are clipped;
      NaN/inf or a wrong shape raise ``ValueError``.
    - **Reward**: the team **sum** of the agents' rewards; ``info["reward_terms"]`` holds the
      team sum of each named term.
    - **Episode end**: when the parallel env's episode ends: ``terminated`` if the agents
      terminated (collision with ``terminate_on_collision``, or numerical failure),
      ``truncated`` at ``max_steps``.
    - ``info``: ``"agents"`` (the per-agent info dicts), ``"reward_terms"``,
      ``"numerical_failure"`` (bool), and ``"episode_metrics"`` at the end.

    Version history: v0 — first release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(self, scenario: Any = "training_small", render_mode: str | None = None,
                 **overrides: Any) -> None:
        """Create the view.

        Args:
            scenario: Bundled scenario name, YAML path or Scenario.
            render_mode: None, ``"rgb_array"`` or ``"human"``.
            **overrides: Scenario field overrides (e.g. ``n_followers=4``).

        """
        self.env = FormationEnv(scenario, render_mode=render_mode, **overrides)
        self.render_mode = render_mode
        agents = self.env.possible_agents
        self.agents = tuple(agents)
        obs_spaces = [self.env.observation_space(a) for a in agents]
        self.obs_dim = obs_spaces[0].shape[0]
        self.act_dim = self.env.action_space(agents[0]).shape[0]
        self.observation_space = gymnasium.spaces.Box(
            np.concatenate([s.low for s in obs_spaces]),
            np.concatenate([s.high for s in obs_spaces]),
            dtype=np.float32,
        )
        self.action_space = gymnasium.spaces.Box(
            -1.0, 1.0, (len(agents) * self.act_dim,), np.float32
        )
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.env.scenario.dt))}
        self._inner_seeded = False

    def _flat(self, observations: dict) -> np.ndarray:
        return np.concatenate([np.asarray(observations[a]) for a in self.agents]).astype(
            np.float32
        )

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode; returns ``(observation, info)``."""
        super().reset(seed=seed)
        inner_seed = _seed_inner(self, seed)
        self._inner_seeded = True
        observations, _ = self.env.reset(seed=inner_seed, options=options)
        return self._flat(observations), {}

    def step(self, action: Any):
        """Apply the team action; returns ``(obs, reward, terminated, truncated, info)``."""
        flat = np.asarray(action, dtype=np.float64)
        expected = self.action_space.shape
        if flat.shape != expected:
            raise ValueError(f"CentralizedEnv: action has shape {flat.shape}, expected {expected}")
        blocks = flat.reshape(len(self.agents), self.act_dim)
        actions = {a: blocks[i] for i, a in enumerate(self.agents)}  # finished: RuntimeError
        observations, rewards, terminations, truncations, infos = self.env.step(actions)
        reward = float(sum(rewards.values()))
        terms: dict[str, float] = {}
        for info in infos.values():
            for name, value in info.get("reward_terms", {}).items():
                terms[name] = terms.get(name, 0.0) + value
        info: dict[str, Any] = {
            "agents": {a: dict(i) for a, i in infos.items()},
            "reward_terms": terms,
            "numerical_failure": any(i.get("numerical_failure", False) for i in infos.values()),
        }
        episode = next(
            (i["episode_metrics"] for i in infos.values() if "episode_metrics" in i), None
        )
        if episode is not None:
            info["episode_metrics"] = episode
        return (
            self._flat(observations),
            reward,
            any(terminations.values()),
            any(truncations.values()),
            info,
        )

    def render(self):
        """Render the inner env: an RGB frame (``rgb_array``) or a window (``human``)."""
        return self.env.render()

    def close(self) -> None:
        """Release the renderer (safe to call twice)."""
        self.env.close()


__all__ = ["CentralizedEnv", "TrackingEnv"]
