"""Scripted baseline controllers, all behind the one Policy protocol (``policy.py``).

``list_policies()`` names them; ``make_policy(name, env, **params)`` builds one. Baselines need
no RL stack; they act on the same LocalViews as learned agents.
"""

from auv_marl.baselines import formation_pd
from auv_marl.baselines.policy import Policy, list_policies, make_policy, register_policy

__all__ = ["Policy", "formation_pd", "list_policies", "make_policy", "register_policy"]
