"""A trained trigger as a Policy, and the small trigger policy shipped with the package.

:class:`LearnedTrigger` wraps a base controller (default ``formation_pd``) and asks a trained
SB3 PPO model, from each agent's own observation only, whether to broadcast this step — the
learned counterpart of :class:`~auv_marl.baselines.broadcast_triggers.TriggeredPolicy`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from auv_marl.baselines.policy import make_policy, register_policy

BUNDLED_TRIGGER = Path(__file__).resolve().parent / "models" / "trigger_training_small.zip"
"""A small trigger policy trained on ``training_small`` with ``trigger_training_small.yaml``."""


@register_policy("learned")
class LearnedTrigger:
    """Broadcast decisions from a trained PPO model over a scripted base controller.

    Args:
        path: The SB3 model (.zip); default the bundled ``training_small`` trigger.
        base: Base controller name or Policy (its control is used, its transmit replaced).
        deterministic: Use the policy's most likely action instead of sampling. PPO trains a
            stochastic policy; the trained triggers are evaluated as such by default, with
            the sampling drawn from a numpy Generator seeded at ``reset`` (reproducible).
    """

    name = "learned"

    def __init__(self, path: str | Path | None = None, base: Any = "formation_pd",
                 deterministic: bool = False) -> None:
        from stable_baselines3 import PPO

        self.path = Path(path) if path is not None else BUNDLED_TRIGGER
        if not self.path.exists():
            raise ValueError(f"learned trigger: model file {str(self.path)!r} does not exist")
        self.model = PPO.load(self.path, device="cpu")
        self.base = make_policy(base) if isinstance(base, str) else base
        self.deterministic = deterministic

    def reset(self, env: Any, seed: int | None) -> None:
        """Check the observation size matches the model, and reset the base controller."""
        expected = self.model.observation_space.shape
        got = env.observation_space(env.possible_agents[0]).shape
        if expected != got:
            raise ValueError(
                f"learned trigger {self.path.name}: trained on observations of shape {expected}, "
                f"scenario {env.scenario.name!r} gives {got}"
            )
        self.base.reset(env, seed)
        self._rng = np.random.default_rng(None if seed is None else seed + 424_243)
        self._transmissions = 0

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Base control with the model's transmit decision per agent."""
        actions = self.base.act(views)
        agents = list(views)
        obs = np.stack([views[a].observation for a in agents])
        probability = self.transmit_probability(obs)
        if self.deterministic:
            decisions = probability > 0.5
        else:
            decisions = self._rng.random(len(agents)) < probability
        for agent, decision in zip(agents, np.asarray(decisions).reshape(-1)):
            action = np.array(actions[agent], dtype=np.float32, copy=True)
            action[-1] = 1.0 if int(decision) == 1 else -1.0
            self._transmissions += int(decision) == 1
            actions[agent] = action
        return actions

    def transmit_probability(self, observations: np.ndarray) -> np.ndarray:
        """P(transmit) of the trained policy for a batch of observations (n, obs_dim)."""
        import torch

        with torch.no_grad():
            tensor = torch.as_tensor(observations, dtype=torch.float32)
            distribution = self.model.policy.get_distribution(tensor).distribution
            return distribution.probs[:, 1].numpy().astype(float)

    def stats(self) -> dict[str, Any]:
        """Broadcasts requested by the model."""
        return {**self.base.stats(), "trigger_transmissions": self._transmissions}
