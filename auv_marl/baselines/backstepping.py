"""Kinematic backstepping formation tracking, unsaturated and saturated ([EMPC] comparator).

The EMPC paper's comparator (§5.1: k_xy = 3, k_z = k_φ = 6; no formula printed).  For the
kinematic AUV (eq. 1) the standard backstepping/feedback-linearising law with the Lyapunov
function V = ½‖p − p_d‖² + ½(ψ − ψ_d)² is

    world velocity  ṗ_cmd = v_d − K (p − p_d),  K = diag(k_xy, k_xy, k_z),
    body inputs     [u, v] = R(ψ)ᵀ ṗ_cmd[:2],  w = ṗ_cmd[2],  r = ψ̇_d − k_φ wrap(ψ − ψ_d),

which gives V̇ = −k_xy‖e_xy‖² − k_z e_z² − k_φ e_ψ² (exponential convergence) *if the inputs are
not bounded*.  With k = 3–6 and formation-generation errors of several metres the commanded
speeds exceed a = 2 m/s by far ("backstepping violates the speed limits", Figs. 8–10).

- ``"backstepping"`` commands the law as is.  Because the env clips every action to the
  vehicle's input limits, a plant that can follow it needs larger limits: the reproduction
  runs it on the scenario with ``max_linear_speed``/``max_yaw_rate`` raised (``unbounded_env``)
  and counts the steps whose command exceeds the *paper's* bounds (``stats()``).
- ``"backstepping_saturated"`` clips each command to the paper's bounds ([a, a, a, r̄]) before
  applying it ("the maximum speed limit is used as the control input", §5.1).
  ``saturation="norm"`` instead scales the linear part to ‖[u, v, w]‖ ≤ a (Assumption 1 read
  as a bound on the speed vector, |v_i| ≤ a; the direction of the command is kept) and clips
  r. The default ``"axis"`` uses the same per-axis bounds as the env, EMPC and MPC.
  ``saturation="literal"`` is the literal reading of that sentence: a component whose
  magnitude exceeds its bound is replaced by the maximum, +bound, whatever its sign. It does
  not keep the command's direction (a large negative command becomes full speed forward),
  which is what makes the vehicles miss the target as in the paper's Fig. 7c; with either
  sign-keeping saturation they reach it (docs/baselines/backstepping.md).

Both use only the LocalView (leader estimate + δ_i) and have no obstacle or collision
avoidance ([EMPC]).  They broadcast their state every step.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auv_marl.baselines.empc import check_kinematic_scenario
from auv_marl.baselines.policy import action_size, register_policy

PAPER_BOUNDS = np.array([2.0, 2.0, 2.0, 1.0])
"""[a, a, a, r̄] of [EMPC] (m/s, m/s, m/s, rad/s): what 'speed-limit violation' refers to."""
SATURATIONS = ("axis", "norm", "literal")


def _wrap(angle: float) -> float:
    return float(math.atan2(math.sin(angle), math.cos(angle)))


def backstepping_command(view: Any, k_xy: float, k_z: float, k_phi: float) -> np.ndarray:
    """Unbounded backstepping inputs [u, v, w, r] from a LocalView (module docstring)."""
    e = view.position - view.desired_position
    world = view.desired_velocity - np.array([k_xy, k_xy, k_z]) * e
    c, s = math.cos(view.heading), math.sin(view.heading)
    return np.array([c * world[0] + s * world[1], -s * world[0] + c * world[1], world[2],
                     -k_phi * _wrap(view.heading - view.leader_heading)])


def unbounded_env(name: str, speed: float = 1000.0, **overrides: Any) -> Any:
    """Return the scenario ``name`` with input limits raised to ``speed`` (for unsaturated runs)."""
    import dataclasses

    import auv_marl
    from auv_marl.scenario import load_scenario

    scenario = load_scenario(name, **overrides)
    team = tuple(dataclasses.replace(g, params={**g.params, "max_linear_speed": speed,
                                                "max_yaw_rate": speed}) for g in scenario.team)
    return auv_marl.make_env(dataclasses.replace(scenario, team=team))


@register_policy("backstepping")
class Backstepping:
    """Kinematic backstepping (module docstring); ``saturate`` clips to the paper's bounds.

    Args:
        k_xy, k_z, k_phi: gains (paper: 3, 6, 6) [1/s].
        saturate: clip the command to ``bounds`` before applying it.
        bounds: [a, a, a, r̄] (default: the paper's).
        saturation: ``"axis"`` (each of u, v, w, r clipped), ``"norm"`` (‖[u, v, w]‖ ≤ a,
            direction kept; |r| ≤ r̄) or ``"literal"`` (|u_j| > bound_j → u_j = +bound_j).

    """

    name = "backstepping"

    def __init__(self, k_xy: float = 3.0, k_z: float = 6.0, k_phi: float = 6.0,
                 saturate: bool = False, bounds: tuple | None = None,
                 saturation: str = "axis") -> None:
        if saturation not in SATURATIONS:
            raise ValueError(f"saturation: expected one of {SATURATIONS}, got {saturation!r}")
        self.k_xy, self.k_z, self.k_phi, self.saturate = k_xy, k_z, k_phi, saturate
        self.bounds = PAPER_BOUNDS if bounds is None else np.asarray(bounds, float)
        self.saturation = saturation

    def reset(self, env: Any, seed: int | None) -> None:
        """Check for kinematic followers and a leader reaching all; zero the counters."""
        check_kinematic_scenario(env, self.name)
        self._size = action_size(env)
        self._limits = {n: g.input_limit for g in env.spec_core.groups for n in g.agent_names}
        self._violations = {n: 0 for n in env.spec_core.agent_names}
        self._peak = {n: 0.0 for n in env.spec_core.agent_names}

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Backstepping actions (normalised by the env's limits), transmit every step."""
        actions = {}
        for agent, view in views.items():
            u = backstepping_command(view, self.k_xy, self.k_z, self.k_phi)
            if self.saturate:
                u = self._saturate(u)
            ratio = float(np.max(np.abs(u) / self.bounds))
            self._violations[agent] += int(ratio > 1.0 + 1e-9)
            self._peak[agent] = max(self._peak[agent], ratio)
            action = np.zeros(self._size, dtype=np.float32)
            action[:4] = np.clip(u / self._limits[agent], -1.0, 1.0)
            action[-1] = 1.0
            actions[agent] = action
        return actions

    def _saturate(self, u: np.ndarray) -> np.ndarray:
        if self.saturation == "axis":
            return np.clip(u, -self.bounds, self.bounds)
        if self.saturation == "literal":
            return np.where(np.abs(u) > self.bounds, self.bounds, u)
        speed = float(np.linalg.norm(u[:3]))
        scale = min(1.0, self.bounds[0] / speed) if speed > 0 else 1.0
        return np.append(u[:3] * scale, np.clip(u[3], -self.bounds[3], self.bounds[3]))

    def stats(self) -> dict[str, Any]:
        """Count over-bound commands and the peak |u|/bound, per agent."""
        return {"speed_violations": dict(self._violations), "peak_bound_ratio": dict(self._peak)}


@register_policy("backstepping_saturated")
class SaturatedBackstepping(Backstepping):
    """Backstepping with every command clipped to the paper's bounds (Fig. 7c)."""

    name = "backstepping_saturated"

    def __init__(self, **params: Any) -> None:
        params.setdefault("saturate", True)
        super().__init__(**params)
