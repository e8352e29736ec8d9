"""Delayed dual-topology formation consensus with a nonconvex input set ([LMI], eq. 18).

Yue et al., JMSE 2023, 11, 1362. For follower i with state ξ_i = [ξ1_i; ξ2_i] (pose
[x, y, z, θ, ψ] and pose rates) and formation offset Δ_i = [Δd_i; 0]:

    u_i(k) = S_U[ K_p ( Σ_j a_ij (ζ1_j − ζ1_i) − a_p0i (ζ1_i − ξ1_0) )(k − τ_p)
                + K_v ( Σ_j b_ij (ζ2_j − ζ2_i) − b_v0i (ζ2_i − ξ2_0) )(k − τ_v) ],

with ζ_i = ξ_i − Δ_i, a_ij / a_p0i the weights of the **position** channel graph (L_p, L_p0)
and b_ij / b_v0i those of the **velocity** channel graph (L_v, L_v0). Everything a follower
uses of another vehicle is the last message it *received* on that channel; "(k − τ)" is that
message's age, so the follower pairs each received ξ_j(k − τ) with its own ξ_i(k − τ) from
its own history (the relative measurement of eq. 18 is taken at the delayed instant).
Pitch and yaw differences are wrapped to (−π, π] (the leader's tangent heading is reported
wrapped). Messages older than ``max_delay_steps`` (M̄) are stale and dropped from the sums ([LMI]:
unbounded delays are capped). S_U is the radial constraint operator onto the agent's
star-shaped input set (``input_sets.radial_projection``; the paper's set by default).

Leader feed-forward (``leader_feedforward=True``, off by default: eq. 18 as printed): the
planned leader input u_0(k) = (ξ2_0(k+1) − ξ2_0(k))/T of the mission path is added inside
S_U, u_i = S_U[u_0 + π_i]. The paper's error dynamics (eq. 24) are derived for an unforced
leader (ξ_0(k+1) = Cξ_0(k)); the spiral accelerates (≈ 0.002 m/s²), and without u_0 the law
keeps a tracking error of order a_0/k_p ≈ 1–2 m. With it, ζ obeys eq. (24) exactly while S_U
is inactive, so the certificate of ``lmi.py`` applies to the formation error. The path is
read from the scenario's leader reference at ``reset`` (mission knowledge, like the
formation offsets).

Sampling (``sampling_period`` T, default the scenario's ``baseline.sampling_period``, else the
env step dt): eq. (18) is a sampled-data law with period T = R·dt, R a positive integer. The
consensus command u_i(k) is recomputed at env steps s = kR only, from the messages received by
then, and held until the next sample; the follower broadcasts only at the sampling instants
(transmit decision at s with (s + 1) mod R = 0, the state at s + 1 goes out), and message ages
are converted to periods, age_T = age_steps / R (a multiple of R on that grid; anything else is
an error, since eq. 18 has no meaning for off-grid information). Delays, M̄ and the own history
are in periods of T. R = 1 is the paper's setting (env step = T).

The command is a pose acceleration. For ``double_integrator_auv`` it is the input itself;
for ``auv5_full`` it is mapped to body forces by the computed-torque (feedback
linearization) map ``dynamics.computed_torque_auv5`` on the nominal model, re-evaluated at
**every env step** from the vehicle's own current state (local, no communication). With
R = 1 the torque is computed at the sample and held over T while ν changes (the pose
acceleration then misses u_i by up to ~10⁻¹ m/s², rad/s² in the transient, and the offset
left is of order that error / k_p); with R > 1 it is an inner feedback-linearizing loop R
times faster than the consensus loop, with a residual about R times smaller
(``lmi_spiral_delay_auv5``: R = 10; docs/baselines/lmi_consensus.md).

Stats: ``input_set_violations`` (commands outside U: must stay 0), ``projection_active``
(commands S_U changed), ``min_scaling`` (smallest h_i(k) = ‖S_U(π)‖/‖π‖ of eq. 19 among
them), ``max_raw_norm`` (largest norm of the argument of S_U: π_i, plus u_0 with the
feed-forward), ``stale_dropped`` (terms dropped as older than M̄).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from auv_marl.baseline_params import ConsensusParams
from auv_marl.baselines.input_sets import paper_input_set, radial_projection
from auv_marl.baselines.policy import action_size, register_policy, require_kinds
from auv_marl.dynamics import computed_torque_auv5

SUPPORTED_KINDS = ("pose_double_integrator", "fully_actuated_auv")
"""Pose-acceleration inputs directly, or through the computed torque of the 5-DOF AUV."""


@register_policy("lmi_consensus")
class LMIConsensus:
    """The constrained coordination law of [LMI] eq. (18) (see module docstring)."""

    name = "lmi_consensus"

    def __init__(
        self,
        k_p: float = 0.002,
        k_v: float = 0.08,
        max_delay_steps: int = 2,
        input_set: Any = None,
        position_channel: str = "position",
        velocity_channel: str = "velocity",
        leader_feedforward: bool = False,
        sampling_period: float | None = None,
    ) -> None:
        if k_p < 0 or k_v < 0:
            raise ValueError(f"gains must be >= 0, got k_p={k_p}, k_v={k_v}")
        if max_delay_steps < 0:
            raise ValueError(f"max_delay_steps: expected >= 0, got {max_delay_steps}")
        self.k_p, self.k_v, self.max_delay_steps = k_p, k_v, max_delay_steps
        self.input_set = paper_input_set() if input_set is None else input_set
        self.position_channel, self.velocity_channel = position_channel, velocity_channel
        self.leader_feedforward = bool(leader_feedforward)
        if sampling_period is not None and not sampling_period > 0:
            raise ValueError(f"sampling_period: expected > 0 s, got {sampling_period}")
        self.sampling_period = sampling_period

    def reset(self, env: Any, seed: int | None) -> None:
        """Check the scenario (models, channels, spanning trees) and clear the histories."""
        spec = env.spec_core
        channels = {c.name: c for c in spec.channels}
        for name in (self.position_channel, self.velocity_channel):
            if name not in channels:
                raise ValueError(
                    f"lmi_consensus needs channels {self.position_channel!r} and "
                    f"{self.velocity_channel!r}; scenario {spec.scenario.name!r} has "
                    f"{', '.join(channels)}"
                )
            channels[name].graph.require_spanning_tree(f"lmi_consensus, channel {name!r}")
        require_kinds(spec, SUPPORTED_KINDS, "lmi_consensus")
        self._groups = {}
        for group in spec.groups:
            for name in group.agent_names:
                self._groups[name] = group
        if spec.formation_rotates:
            raise ValueError(
                "lmi_consensus needs world-frame formation offsets (eq. 18 uses constant Δd_i); "
                f"scenario {spec.scenario.name!r} has a leader-frame formation"
            )
        self._formation = spec.formation
        self._reference = spec.reference
        # R env steps per sample and T = R·dt, fixed at reset (read by the reproduction)
        self.sampling_steps = sampling_ratio(
            float(spec.dt), self.sampling_period, env.scenario.baseline.lmi_consensus,
            spec.leader.transmit_period_steps)
        self.period = self.sampling_steps * float(spec.dt)
        self._size = action_size(env)
        self._command: dict[str, np.ndarray] = {}
        self._history: dict[str, deque] = {
            name: deque(maxlen=self.max_delay_steps + 1) for name in self._groups
        }
        self._counts = {
            "input_set_violations": 0,
            "projection_active": 0,
            "stale_dropped": 0,
            "commands": 0,
            "max_raw_norm": 0.0,
            "min_scaling": 1.0,
        }

    def _leader_input(self, t: float) -> np.ndarray:
        """u_0(k): the planned leader's discrete pose acceleration (ξ2_0(k+1) − ξ2_0(k)) / T.

        T is the sampling period (the command is held over it), not the env step.

        The mission path is known a priori (the spiral of [LMI]); with this feed-forward the
        error dynamics are exactly eq. (24), which the paper derives for an unforced leader.
        The leader message carries pitch 0, so the pitch entry is 0.
        """
        now, nxt = self._reference.sample(t), self._reference.sample(t + self.period)
        accel = (np.asarray(nxt.velocity) - np.asarray(now.velocity)) / self.period
        yaw_accel = (float(nxt.yaw_rate) - float(now.yaw_rate)) / self.period
        return np.array([accel[0], accel[1], accel[2], 0.0, yaw_accel])

    def _pose_and_rates(self, view: Any) -> np.ndarray:
        """Own ξ = [pose5, pose-rate5] from the own state."""
        state = view.state
        group = self._groups[view.agent]
        if group.model.kind == "pose_double_integrator":  # the state is ξ itself
            return np.asarray(state, float)
        model = group.model
        rates = model.derivative(
            state[None],
            np.zeros((1, model.input_dim)),
            np.zeros((1, model.disturbance_dim)),
            np.zeros((1, 3)),
            group.params_nominal,
            np,
        )[0, :5]
        return np.concatenate([state[:5], rates])

    def _consensus(
        self, view: Any, channel: str, own_history: deque, offsets: np.ndarray, part: slice
    ) -> np.ndarray:
        """Σ_j w_ij (ζ_j − ζ_i) − w_0i (ζ_i − ξ_0) on one channel, paired at the delayed step."""
        held = view.messages[channel]
        total = np.zeros(5)
        for sender, payload, age, valid, weight in zip(
            held.senders, held.payload, held.age_steps, held.valid, held.weights
        ):
            if not valid or weight == 0:
                continue
            if age % self.sampling_steps:
                raise ValueError(
                    f"lmi_consensus ({view.agent}): message from node {sender} on {channel!r} "
                    f"is {age} env steps old, not a multiple of the {self.sampling_steps} steps of "
                    "one sampling period (the sender transmits off the sampling grid)"
                )
            age //= self.sampling_steps
            if age > self.max_delay_steps or age >= len(own_history):
                self._counts["stale_dropped"] += 1
                continue
            own = own_history[-1 - int(age)][part] - offsets[view.index][part]
            other = payload[part] - (0.0 if sender == 0 else offsets[sender - 1][part])
            difference = other - own
            if part.start == 0:  # pitch and yaw differences are angles: wrap to (−π, π]
                angles = difference[3:5]
                difference = np.concatenate(
                    [difference[:3], np.arctan2(np.sin(angles), np.cos(angles))]
                )
            total += weight * difference
        return total

    def act(self, views: dict[str, Any]) -> dict[str, np.ndarray]:
        """Eq. (18) for every agent in ``views`` at sampling instants, held in between.

        The computed torque of ``auv5_full`` agents is evaluated every call (one batched
        call per group) from each agent's own current state.
        """
        commands = {}
        for agent, view in views.items():
            if view.step % self.sampling_steps == 0 or agent not in self._command:
                self._command[agent] = self._sample(view)
            commands[agent] = self._command[agent]
        inputs = dict(commands)
        for group in {id(self._groups[a]): self._groups[a] for a in views}.values():
            if group.model.kind != "fully_actuated_auv":
                continue
            names = [a for a in views if self._groups[a] is group]
            torques = computed_torque_auv5(
                np.stack([views[a].state for a in names]),
                np.stack([commands[a] for a in names]),
                group.params_nominal,
                np,
            )
            inputs.update(zip(names, torques))
        actions = {}
        for agent, view in views.items():
            tau = inputs[agent]
            action = np.zeros(self._size, dtype=np.float32)
            action[: tau.size] = np.clip(tau / self._groups[agent].input_limit, -1.0, 1.0)
            action[-1] = 1.0 if (view.step + 1) % self.sampling_steps == 0 else -1.0
            actions[agent] = action
        return actions

    def _sample(self, view: Any) -> np.ndarray:
        """u_i(k) = S_U[(u_0 +) π_i(k)] at a sampling instant; updates history and stats."""
        xi = self._pose_and_rates(view)
        history = self._history[view.agent]
        history.append(xi)
        offsets3 = self._formation.offsets(view.t, 0.0, np)
        offsets = np.concatenate([offsets3, np.zeros((len(offsets3), 7))], axis=1)
        raw = self.k_p * self._consensus(
            view, self.position_channel, history, offsets, slice(0, 5)
        ) + self.k_v * self._consensus(
            view, self.velocity_channel, history, offsets, slice(5, 10)
        )
        if self.leader_feedforward:
            raw = raw + self._leader_input(view.t)
        command = radial_projection(raw, self.input_set)
        self._counts["commands"] += 1
        self._counts["max_raw_norm"] = max(self._counts["max_raw_norm"],
                                           float(np.linalg.norm(raw)))
        if not np.allclose(command, raw, rtol=0, atol=1e-12):
            self._counts["projection_active"] += 1
            self._counts["min_scaling"] = min(  # h_i(k) of eq. (19)
                self._counts["min_scaling"],
                float(np.linalg.norm(command) / np.linalg.norm(raw)))
        if not self.input_set.contains(command):
            self._counts["input_set_violations"] += 1
        return command

    def stats(self) -> dict[str, Any]:
        """Counters of the episode so far."""
        return dict(self._counts)


def sampling_ratio(
    dt: float, sampling_period: float | None, baseline: ConsensusParams,
    leader_period_steps: int
) -> int:
    """R = T / dt, the env steps per consensus sample (an integer ≥ 1).

    T is ``sampling_period`` if given, else ``baseline.sampling_period`` (the scenario's
    ``baseline:`` section), else dt. The
    leader must broadcast on the sampling grid (its period a multiple of R), so that every
    message a follower holds at a sample has an age of whole periods.

    Raises:
        ValueError: if T / dt is not a positive integer (to 1e-9) or the leader's broadcast
            period is not a multiple of R.

    """
    if sampling_period is None:
        sampling_period = dt if baseline.sampling_period is None else baseline.sampling_period
    period = float(sampling_period)
    ratio = round(period / dt)
    if ratio < 1 or abs(ratio * dt - period) > 1e-9 * period:
        raise ValueError(
            f"lmi_consensus: sampling period {period} s is not a whole multiple of the env "
            f"step {dt} s"
        )
    if leader_period_steps % ratio:
        raise ValueError(
            f"lmi_consensus: the leader broadcasts every {leader_period_steps} env steps, "
            f"not on the sampling grid of {ratio} steps (T = {period} s, dt = {dt} s); set "
            f"leader.transmit_period_steps to a multiple of {ratio}"
        )
    return ratio
