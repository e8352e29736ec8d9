"""Straight-line go-to-goal law for kinematic AUVs: a nominal controller that ignores safety.

Used as the *unsafe nominal* of the CLF–CBF filter demonstration ([LYAP-OPT]; issue: "the
CLF–CBF filter turns a nominal controller that collides in B into one that does not"): the
formation PD law does not collide in scenario B (its formation passes ≥ 4 m from every
obstacle), so the demonstration gives each follower a fixed goal and this law flies it
there in a straight line, through whatever lies between.

World velocity command v = s(‖g − p‖) (g − p)/‖g − p‖ with s(d) = min(cruise_speed, k_p d),
rotated into the body frame; yaw rate 0. ``reference(view)`` returns ``(g, 0)`` so a CLF can
use the goal.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_marl.baselines.policy import (
    action_size,
    control_action,
    register_policy,
    require_kinds,
)


@register_policy("go_to_goal")
class GoToGoal:
    """Straight-line go-to-goal for ``kinematic_auv`` followers (see module docstring).

    Args:
        goals: agent name → goal (3,) [m] (world frame, z up).
        cruise_speed: Speed far from the goal [m/s].
        k_p: Proportional gain near the goal [1/s].

    """

    name = "go_to_goal"

    def __init__(self, goals: dict[str, Any], cruise_speed: float = 1.5, k_p: float = 0.5) -> None:
        self.goals = {a: np.asarray(g, float) for a, g in goals.items()}
        for agent, goal in self.goals.items():
            if goal.shape != (3,):
                raise ValueError(f"goals[{agent!r}]: expected 3 numbers, got {goal.tolist()}")
        self.cruise_speed, self.k_p = cruise_speed, k_p

    def reset(self, env: Any, seed: int | None) -> None:
        """Check every agent is a kinematic AUV with a goal."""
        self._size = action_size(env)
        self._limits = {}
        require_kinds(env.spec_core, ("kinematic",), "go_to_goal")
        for group in env.spec_core.groups:
            for agent in group.agent_names:
                if agent not in self.goals:
                    raise ValueError(f"go_to_goal: no goal for agent {agent!r}")
                self._limits[agent] = group.input_limit

    def reference(self, view: Any) -> tuple[np.ndarray, np.ndarray]:
        """CLF reference: the goal, at rest."""
        return self.goals[view.agent], np.zeros(3)

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Straight-line velocity towards each agent's goal; broadcast every step."""
        out = {}
        for agent, view in views.items():
            error = self.goals[agent] - view.position
            dist = float(np.linalg.norm(error))
            world = error / max(dist, 1e-9) * min(self.cruise_speed, self.k_p * dist)
            c, s = np.cos(view.heading), np.sin(view.heading)
            body = np.array([c * world[0] + s * world[1], -s * world[0] + c * world[1], world[2]])
            out[agent] = control_action(self._size, body / self._limits[agent][:3], True)
        return out

    def stats(self) -> dict[str, Any]:
        """No counters."""
        return {}
