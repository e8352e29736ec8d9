"""Cooperative path following with event-triggered exchange of the path parameter γ ([LYAP-OPT]).

The talk's "Cooperative Path Following" (Rego, Hung, Jones, Pascoal & Aguiar, IET 2019):
each vehicle i follows its own path p_i(γ_i) and the team coordinates *only* through the path
parameters γ_i — "very little info exchanged" — with the objectives

    path following  ‖p_i − p_i(γ_i)‖ → 0,
    coordination    Σ_{(i,j)∈E} (γ_i − γ_j)² → 0,
    assignment      γ̇_i → v_d (the virtual leader: the common path speed).

Paths: parallel straight lines p_i(γ) = o + δ_i + γ d (o: the leader reference's start, δ_i:
the scenario's formation offsets = path offsets, d: unit path direction ``baseline.path_direction``,
v_d = ``baseline.path_speed``).

Per vehicle (``kinematic_auv``, velocity inputs):

- coordination law γ̇_i = v_d − k_c Σ_j a_ij (γ_i − γ̂_j) + k_w dᵀ(p_i − p_i(γ_i)), clipped to
  [0, 2 v_d]; γ̂_j is the last γ received from j over a :class:`PolicyChannel` (the scenario's
  graph, delay and loss), extrapolated by v_d × its age when ``predict`` (the receivers and the
  trigger use the same estimator); the k_w term lets the virtual target wait for a vehicle
  that lags (reconstruction: the talk shows no equations for the CPF laws);
- path-following law v = d γ̇_i + k_p (p_i(γ_i) − p_i) (world frame, saturated), yaw rate
  k_ψ wrap(ψ_d − ψ) towards the path direction;
- communication: **event-triggered** — broadcast γ_i when |γ_i − γ̃_i| > ``threshold``, with γ̃_i
  the value neighbours currently hold for i (last broadcast, extrapolated like theirs) — or
  **periodic** every ``periodic`` steps. The env's own state broadcast is not used.

``stats()`` reports messages sent and the coordination error.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_marl.baselines.messaging import PolicyChannel
from auv_marl.baselines.policy import (
    action_size,
    control_action,
    register_policy,
    require_kinds,
)


def _wrap(angle: float) -> float:
    return float(np.arctan2(np.sin(angle), np.cos(angle)))


@register_policy("coop_path_following")
class CoopPathFollowing:
    """Cooperative path following exchanging only γ (see module docstring).

    Args:
        threshold: Event trigger: transmit when |γ_i − γ̃_i| > threshold [m of path].
        periodic: If given, transmit every this many steps instead (periodic exchange).
        predict: Extrapolate held γ values by v_d × age (receivers and trigger alike).
        k_coord: Coordination gain k_c [1/s].
        k_wait: Along-path wait gain k_w [1/s].
        k_path: Path-following gain k_p [1/s].
        k_yaw: Yaw gain k_ψ [1/s].
        transient_s: Coordination error is also reported after this time [s].

    """

    name = "coop_path_following"

    def __init__(self, threshold: float = 0.1, periodic: int | None = None, predict: bool = True,
                 k_coord: float = 0.5, k_wait: float = 0.3, k_path: float = 0.8,
                 k_yaw: float = 1.5, transient_s: float = 20.0) -> None:
        if periodic is not None and periodic < 1:
            raise ValueError(f"periodic: expected >= 1 steps or None, got {periodic}")
        if not threshold >= 0:
            raise ValueError(f"threshold: expected >= 0, got {threshold}")
        self.threshold, self.periodic, self.predict = threshold, periodic, predict
        self.k_coord, self.k_wait, self.k_path, self.k_yaw = k_coord, k_wait, k_path, k_yaw
        self.transient_s = transient_s

    def reset(self, env: Any, seed: int | None) -> None:
        """Build the paths and the γ channel; check the scenario provides what is needed."""
        scenario, spec = env.scenario, env.spec_core
        require_kinds(spec, ("kinematic",), "coop_path_following")
        reference = scenario.leader.reference
        params = scenario.baseline.coop_path_following
        missing = [k for k in ("path_speed", "path_direction") if getattr(params, k) is None]
        if reference.get("type") != "line" or missing:
            raise ValueError("coop_path_following: needs a 'line' leader reference and "
                             f"baseline keys path_speed, path_direction (missing: {missing})")
        graph = spec.channels[0].graph
        if not np.any(graph.adjacency > 0):
            raise ValueError("coop_path_following: the graph has no follower-follower edges "
                             "to exchange γ over")
        self._size = action_size(env)
        self.v_d = float(params.path_speed)
        d = np.asarray(params.path_direction, float)
        self.direction = d / np.linalg.norm(d)
        self._yaw = float(np.arctan2(self.direction[1], self.direction[0]))
        offsets = np.asarray(spec.formation.offsets(0.0, self._yaw, np))
        self.origins = np.asarray(reference["start"], float) + offsets  # (N, 3)
        self._names = list(spec.agent_names)
        self._limits = {n: g.input_limit for g in spec.groups for n in g.agent_names}
        self._adjacency = graph.adjacency
        self.channel = PolicyChannel(env, payload_dim=1, name="gamma")
        self.channel.reset(seed)
        self.dt = spec.dt
        self.gamma: np.ndarray | None = None
        self._sent_value = np.zeros(len(self._names))
        self._sent_step = np.full(len(self._names), -1)
        self._coord_sq: list[float] = []
        self._times: list[float] = []

    def _estimate(self, value: float, age_steps: float) -> float:
        return value + (self.v_d * age_steps * self.dt if self.predict else 0.0)

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Path-following actions; advances γ and the γ channel by one step."""
        step = next(iter(views.values())).step
        positions = np.array([views[a].position if a in views else np.zeros(3)
                              for a in self._names])
        if self.gamma is None:
            self.gamma = (positions - self.origins) @ self.direction
        n = len(self._names)
        rates = np.zeros(n)
        out = {}
        for i, agent in enumerate(self._names):
            if agent not in views:
                continue
            view = views[agent]
            held = self.channel.held(i + 1)
            coupling = 0.0
            for sender, payload, age, ok, w in zip(held.senders, held.payload, held.age_steps,
                                                   held.valid, held.weights):
                if ok and sender > 0:
                    coupling += w * (self.gamma[i] - self._estimate(float(payload[0]), age))
            target = self.origins[i] + self.gamma[i] * self.direction
            along = float(self.direction @ (view.position - target))
            rates[i] = np.clip(self.v_d - self.k_coord * coupling + self.k_wait * along,
                               0.0, 2.0 * self.v_d)
            world = self.direction * rates[i] + self.k_path * (target - view.position)
            c, s = np.cos(view.heading), np.sin(view.heading)
            body = np.array([c * world[0] + s * world[1], -s * world[0] + c * world[1],
                             world[2]])
            limit = self._limits[agent]
            yaw_rate = self.k_yaw * _wrap(self._yaw - view.heading)
            inputs = np.append(body / limit[:3], yaw_rate / limit[3])
            # No state broadcast: only γ is exchanged.
            out[agent] = control_action(self._size, inputs, False)
        self.gamma = self.gamma + rates * self.dt
        transmit = self._trigger(step)
        self._sent_value = np.where(transmit, self.gamma, self._sent_value)
        self._sent_step = np.where(transmit, step, self._sent_step)
        self.channel.step(step, np.concatenate([[False], transmit]),
                          np.concatenate([[0.0], self.gamma])[:, None],
                          np.vstack([np.zeros((1, 3)), positions]))
        self._record(step)
        return out

    def _trigger(self, step: int) -> np.ndarray:
        if self.periodic is not None:
            return np.full(len(self._names), step % self.periodic == 0)
        held = np.array([self._estimate(v, step - s) for v, s in
                         zip(self._sent_value, self._sent_step)])
        return (self._sent_step < 0) | (np.abs(self.gamma - held) > self.threshold)

    def _record(self, step: int) -> None:
        diff = self.gamma[:, None] - self.gamma[None, :]
        edges = np.triu(self._adjacency + self._adjacency.T) > 0
        self._coord_sq.append(float(np.mean(diff[edges] ** 2)))
        self._times.append((step + 1) * self.dt)

    def stats(self) -> dict[str, Any]:
        """Messages sent and coordination error (RMS over edges of γ_i − γ_j).

        ``coordination_rms_after_transient`` is over t ≥ ``transient_s``; ``None`` when the
        run ended before (not measured).
        """
        sq = np.asarray(self._coord_sq) if self._coord_sq else np.zeros(1)
        times = np.asarray(self._times) if self._times else np.zeros(1)
        tail = sq[times >= self.transient_s]
        return {
            "messages": int(self.channel.transmissions.sum()),
            "messages_per_agent": self.channel.transmissions[1:].tolist(),
            "coordination_rms": float(np.sqrt(np.mean(sq))),
            "coordination_rms_after_transient": (float(np.sqrt(np.mean(tail))) if tail.size
                                                 else None),
            "final_coordination_error": float(np.sqrt(sq[-1])),
            "gamma": [] if self.gamma is None else self.gamma.tolist(),
        }
