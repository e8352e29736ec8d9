"""Environments: the PettingZoo parallel FormationEnv, Gymnasium views and the batched JAX core."""

from auv_marl.envs.formation_env import FormationEnv
from auv_marl.envs.views import LocalView, ReceivedMessages

__all__ = ["FormationEnv", "LocalView", "ReceivedMessages"]
