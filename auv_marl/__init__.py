"""auv_marl: multi-vehicle marine formation control and multi-agent reinforcement learning.

Public API:
    ``list_scenarios()`` — bundled scenario names;
    ``make_env(name_or_path_or_Scenario, action_mode=..., render_mode=..., **overrides)`` and
    its alias ``parallel_env`` — a PettingZoo ``ParallelEnv``
    (:class:`~auv_marl.envs.FormationEnv`);
    ``load_scenario`` — a validated :class:`~auv_marl.scenario.Scenario`;
    ``list_env_ids()`` — versioned ids (``auv_marl/Formation-v0``, one per scenario).
"""

from auv_marl.registry import (
    FORMATION_ID,
    list_env_ids,
    make_env,
    parallel_env,
    register_gymnasium_envs,
)
from auv_marl.scenario import Scenario, list_scenarios, load_scenario

__version__ = "0.1.0"

register_gymnasium_envs()

__all__ = [
    "FORMATION_ID",
    "Scenario",
    "__version__",
    "list_env_ids",
    "list_scenarios",
    "load_scenario",
    "make_env",
    "parallel_env",
]
