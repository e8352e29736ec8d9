"""Episode metrics accumulated by FormationEnv (numpy, one record per step)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auv_marl.envs import core
from auv_marl.envs.build import CoreSpec

CONVERGENCE_THRESHOLD_M = 0.5
"""Formation error [m] below which (for every agent, until the end) the team counts as converged."""


class EpisodeMetrics:
    """Accumulates the team's episode metrics.

    ``summary()`` keys: ``steps``, ``time_s``, ``formation_rmse`` (over all agents and recorded
    states, the reset state included), ``final_formation_error`` (max over agents),
    ``convergence_time_s`` (first time after which every agent's error stays below
    ``CONVERGENCE_THRESHOLD_M``; None if never), ``min_clearance`` (min obstacle signed
    distance, inf without obstacles),
    ``min_inter_vehicle_distance``, ``collisions`` (agent-steps in collision),
    ``transmissions`` (follower broadcasts), ``transmissions_per_agent``,
    ``transmission_rate`` (per agent per step), ``control_effort`` (mean of (τ/τ_max)²),
    ``saturated_fraction`` (agent-steps with some input at its limit), ``path_length``
    (per agent, metres), ``numerical_failure`` (message or "").
    """

    def __init__(self, spec: CoreSpec) -> None:
        self.spec = spec
        n = spec.n_followers
        self.steps = 0
        self.sq_error_sum = 0.0
        self.error_samples = 0
        self.max_error_series: list[float] = []
        self.min_clearance = math.inf
        self.min_vehicle_distance = math.inf
        self.collisions = 0
        self.transmissions = np.zeros(n, dtype=int)
        self.effort_sum = 0.0
        self.saturated = 0
        self.path_length = np.zeros(n)
        self._last_positions: np.ndarray | None = None
        self.numerical_failure = ""

    def record(
        self, state: core.CoreState, terms: core.StepTerms, transmit: Any, applied: Any
    ) -> None:
        """Record one state (``transmit``/``applied`` None for the initial state)."""
        errors = np.asarray(terms.formation_error)
        self.sq_error_sum += float((errors**2).sum())
        self.error_samples += errors.size
        # Python min/max of the per-agent lists: exact, and cheaper than numpy's on N values.
        self.max_error_series.append(max(errors.tolist()))
        self.min_clearance = min(self.min_clearance, *np.asarray(terms.obstacle_clearance).tolist())
        self.min_vehicle_distance = min(
            self.min_vehicle_distance, *np.asarray(terms.vehicle_distance).tolist()
        )
        self.collisions += int(np.count_nonzero(terms.collided))
        positions = np.asarray(terms.positions)
        if self._last_positions is not None:
            moved = positions - self._last_positions
            self.path_length += np.sqrt(np.add.reduce(moved * moved, axis=-1))  # row norms
        self._last_positions = positions
        if transmit is None:
            return
        self.steps += 1
        self.transmissions += np.asarray(transmit, dtype=int)
        for group, a in zip(self.spec.groups, applied):
            ratio = np.abs(a) / group.input_limit
            self.effort_sum += float(((ratio**2).sum(axis=-1) / ratio.shape[-1]).sum())
            self.saturated += int(np.count_nonzero((ratio >= 1.0 - 1e-9).any(axis=-1)))

    def convergence_time(self, threshold: float = CONVERGENCE_THRESHOLD_M) -> float | None:
        """First time after which every agent's formation error stays below ``threshold``."""
        series = np.asarray(self.max_error_series)
        above = np.flatnonzero(series >= threshold)
        if above.size == 0:
            return 0.0
        last = int(above[-1])
        if last == series.size - 1:
            return None
        return (last + 1) * self.spec.dt

    def summary(self) -> dict[str, Any]:
        """Return the metrics as a plain, JSON-serialisable dict."""
        n = self.spec.n_followers
        agent_steps = max(self.steps * n, 1)
        return {
            "steps": self.steps,
            "time_s": self.steps * self.spec.dt,
            "formation_rmse": math.sqrt(self.sq_error_sum / max(self.error_samples, 1)),
            "final_formation_error": self.max_error_series[-1],
            "convergence_time_s": self.convergence_time(),
            "min_clearance": self.min_clearance,
            "min_inter_vehicle_distance": self.min_vehicle_distance,
            "collisions": self.collisions,
            "transmissions": int(self.transmissions.sum()),
            "transmissions_per_agent": dict(
                zip(self.spec.agent_names, self.transmissions.tolist())
            ),
            "transmission_rate": float(self.transmissions.sum()) / agent_steps,
            "control_effort": self.effort_sum / agent_steps,
            "saturated_fraction": self.saturated / agent_steps,
            "path_length": dict(zip(self.spec.agent_names, self.path_length.round(6).tolist())),
            "numerical_failure": self.numerical_failure,
        }
