"""A trained trigger as a Policy, and the small trigger policy shipped with the package.

:class:`LearnedTrigger` wraps a base controller (default ``formation_pd``) and asks a trained
PPO policy, from each agent's own observation only, whether to broadcast this step — the
learned counterpart of :class:`~auv_marl.baselines.broadcast_triggers.TriggeredPolicy`.
Either engine's output is accepted: an SB3 model (``.zip``, ``auv-marl train``) or an RLlib
checkpoint directory (``auv-marl train --engine rllib``: ``final``, ``checkpoints/iter_<n>``,
or the shared RLModule's own directory inside one; needs the ``distributed`` extra).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from auv_marl.baselines.policy import make_policy, register_policy

BUNDLED_TRIGGER = Path(__file__).resolve().parent / "models" / "trigger_training_small.zip"
"""A small trigger policy trained on ``training_small`` with ``trigger_training_small.yaml``."""

RLLIB_MODULE_DIR = Path("learner_group") / "learner" / "rl_module"
"""Where an RLlib algorithm checkpoint keeps its RLModules (one directory per module id)."""


class _SB3Trigger:
    """P(transmit) from an SB3 PPO model file."""

    def __init__(self, path: Path) -> None:
        import zipfile

        from stable_baselines3 import PPO

        try:
            self.model = PPO.load(path, device="cpu")
        except (AssertionError, KeyError, ValueError, RuntimeError, EOFError,
                zipfile.BadZipFile) as error:
            raise ValueError(f"learned trigger {str(path)!r}: not a stable-baselines3 PPO "
                             f"model ({type(error).__name__}: {error})") from error
        self.observation_shape = self.model.observation_space.shape
        self.action_space = self.model.action_space

    def transmit_probability(self, observations: np.ndarray) -> np.ndarray:
        import torch

        with torch.no_grad():
            tensor = torch.as_tensor(observations, dtype=torch.float32)
            distribution = self.model.policy.get_distribution(tensor).distribution
            return distribution.probs[:, 1].numpy().astype(float)


class _RLlibTrigger:
    """P(transmit) from the shared RLModule of an RLlib checkpoint directory."""

    def __init__(self, path: Path) -> None:
        from auv_marl.training.ray_cluster import require
        from auv_marl.training.rllib_engine import SHARED_POLICY

        module_dir = path
        if (path / RLLIB_MODULE_DIR / SHARED_POLICY).is_dir():
            module_dir = path / RLLIB_MODULE_DIR / SHARED_POLICY
        elif not (path / "module_state.pkl").exists():
            raise ValueError(
                f"learned trigger: {str(path)!r} is neither an RLlib algorithm checkpoint "
                f"(no {RLLIB_MODULE_DIR / SHARED_POLICY}) nor an RLModule directory "
                "(no module_state.pkl)")
        require("ray.rllib")  # only once the directory is an RLlib checkpoint
        from ray.rllib.core.rl_module.rl_module import RLModule

        self.module = RLModule.from_checkpoint(str(module_dir))
        self.observation_shape = self.module.observation_space.shape
        self.action_space = self.module.action_space

    def transmit_probability(self, observations: np.ndarray) -> np.ndarray:
        import torch

        with torch.no_grad():
            tensor = torch.as_tensor(observations, dtype=torch.float32)
            logits = self.module.forward_inference({"obs": tensor})["action_dist_inputs"]
            return torch.softmax(logits, dim=-1)[:, 1].numpy().astype(float)


def load_trigger_model(path: Path) -> Any:
    """The trained trigger at ``path``: an SB3 ``.zip`` file or an RLlib checkpoint directory.

    Raises ValueError when ``path`` does not exist or its policy does not choose between two
    actions (a control-mode model is not a trigger).
    """
    if not path.exists():
        raise ValueError(f"learned trigger: model file {str(path)!r} does not exist")
    model = _RLlibTrigger(path) if path.is_dir() else _SB3Trigger(path)
    if getattr(model.action_space, "n", None) != 2:
        raise ValueError(f"learned trigger {str(path)!r}: expected a Discrete(2) trigger "
                         f"policy, got action space {model.action_space}")
    return model


@register_policy("learned")
class LearnedTrigger:
    """Broadcast decisions from a trained PPO model over a scripted base controller.

    Args:
        path: An SB3 model (``.zip``) or an RLlib checkpoint directory; default the bundled
            ``training_small`` trigger.
        base: Base controller name or Policy (its control is used, its transmit replaced).
        deterministic: Use the policy's most likely action instead of sampling. PPO trains a
            stochastic policy; the trained triggers are evaluated as such by default, with
            the sampling drawn from a numpy Generator seeded at ``reset`` (reproducible).
    """

    name = "learned"

    def __init__(self, path: str | Path | None = None, base: Any = "formation_pd",
                 deterministic: bool = False) -> None:
        self.path = Path(path) if path is not None else BUNDLED_TRIGGER
        self.model = load_trigger_model(self.path)
        self.base = make_policy(base) if isinstance(base, str) else base
        self.deterministic = deterministic

    def reset(self, env: Any, seed: int | None) -> None:
        """Check the observation size matches the model, and reset the base controller."""
        expected = self.model.observation_shape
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
        return self.model.transmit_probability(observations)

    def stats(self) -> dict[str, Any]:
        """Broadcasts requested by the model."""
        return {**self.base.stats(), "trigger_transmissions": self._transmissions}
