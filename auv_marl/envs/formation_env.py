"""FormationEnv: the PettingZoo parallel environment of auv_marl.

The env is a thin shell over the pure core (``auv_marl.envs.core``): it owns the RNG and the
current state, validates and scales actions, draws the per-step noise, and turns arrays into
per-agent dicts. See the class docstring for the full spec.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from auv_marl import functional
from auv_marl.envs import core
from auv_marl.envs.build import build_core_spec
from auv_marl.envs.metrics import EpisodeMetrics
from auv_marl.envs.render import Renderer
from auv_marl.envs.views import LocalView, build_views, link_tables
from auv_marl.scenario import Scenario, load_scenario, scenario_env_id

ACTION_MODES = ("control", "trigger")
BACKENDS = ("numpy", "jax")


class FormationEnv(ParallelEnv):
    """Leader–follower formation of marine vehicles over an acoustic network (v0).

    **Agents** are the followers, named ``{prefix}_{k}`` (``auv_1``, ``usv_2``, …) in the order
    of the scenario's team groups; the leader is virtual (a point on the reference) or a
    scripted kinematic AUV. All agents of a scenario share one observation and one action
    space (per-type parts are zero-padded and a vehicle-type one-hot is included), so a single
    shared policy and SuperSuit vectorization work on every scenario.

    **Actions.** ``action_mode="control"``: ``Box(-1, 1, (m + 1,), float32)`` with
    ``m = max input_dim`` over the team. Components ``0..input_dim−1`` are scaled by the
    vehicle's input limits (e.g. ±200 N / N·m for the WL-2 AUV, ±[2, 2, 2 m/s, 1 rad/s] for the
    kinematic AUV); padding components beyond the vehicle's ``input_dim`` are ignored; the last
    component is the transmit decision (``> 0``: broadcast my message this step). Finite
    out-of-range values are clipped to [−1, 1]; NaN/inf, wrong shapes, unknown or finished
    agents raise ``ValueError``. ``action_mode="trigger"``: ``Discrete(2)`` transmit decision;
    the control comes from ``base_controller`` (a Policy whose ``act(views)`` returns
    control-mode actions; its own transmit component is ignored).

    **Observation** (float32, every component clipped to ``[−clip, clip]``), indices for K
    neighbour slots and k obstacle slots (``spec.n_neighbor_slots``, ``sensing.k_obstacles``);
    the table is ``envs.layout.rst_table()``, and ``envs.layout.observation_slices(spec)``
    gives each block's slice by name (indices for the T = 5 one-hot columns of a team of
    ``Formation-v0`` types; each further model the team uses adds a column after them):

    ===============================  ========================================  ===================
    indices                          meaning                                   scale
    ===============================  ========================================  ===================
    0–4                              vehicle type one-hot, order
                                     `kinematic_auv, double_integrator_auv,
                                     auv5, auv5_full, usv3`, then any other
                                     model the team uses
                                     (`env.vehicle_types`)                     –
    5–7                              formation error `p_i − (p̂_L + δ_i(t))`
                                     from the *leader estimate*; z component
                                     0 for surface vessels; all 0 while the
                                     leader is unknown (own yaw frame)         ÷pos
    8–9                              `sin`, `cos` of `wrap(ψ_i − ψ̂_L)`; (0,
                                     1) while the leader is unknown            –
    10–14                            own velocity part, model order, zero-
                                     padded to 5: kinematic `[u, v, w, r]`
                                     (the inputs applied in the last step),
                                     double integrator `[ẋ, ẏ, ż, θ̇, ψ̇]`
                                     (relative to the water), auv5 `[u, v, w,
                                     q, r]`, usv3 `[u, v, r, 0, 0]`; angular
                                     rates use the same scale                  ÷vel
    15–17                            leader velocity estimate (own yaw frame)  ÷vel
    18                               leader estimate known (1) or not (0)      –
    19 + 8s … 19 + 8s + 7            neighbour slot `s = 0..K−1`: held
                                     position of the neighbour minus own
                                     position (3, own yaw frame), the
                                     neighbour's world velocity from its
                                     message, *not* relative (3, own yaw
                                     frame), age of the held message [steps],
                                     valid flag                                ÷pos, ÷vel, ÷age, –
    19 + 8K + 5j … 19 + 8K + 5j + 4  obstacle slot `j = 0..k−1` (nearest
                                     first by signed distance, only those
                                     with signed distance ≤ `sensing.range`):
                                     vector from the vehicle to the closest
                                     surface point; inside an obstacle it
                                     points to the nearest exit (3, own yaw
                                     frame), signed distance (negative
                                     inside), valid flag                       ÷pos, ÷pos, –
    19 + 8K + 5k (last)              steps since own last transmission: 0 in
                                     the step the agent transmitted, 10⁶
                                     before its first transmission (hence
                                     `clip` after scaling)                     ÷age
    ===============================  ========================================  ===================

    The leader estimate p̂_L uses only received messages: the held leader message advanced by
    its age when the agent is pinned, otherwise the a_ij-weighted mean of the neighbours'
    implied leader positions p_j + v_j·age − δ_j. Scales ``pos``, ``vel``, ``age`` and ``clip``
    come from the scenario's ``sensing`` section.

    **Reward** per agent = sum of named terms (each ≤ 0, reported in
    ``infos[agent]["reward_terms"]``):
    ``formation`` −w·min(‖e_i‖, cap) with the true error; ``obstacle`` −w·clip((margin −
    clearance)/margin, 0, 1); ``collision`` −w if the agent is within ``vehicle_radius`` of an
    obstacle or ``collision_radius`` of another vehicle; ``comm`` −(w + Σ channel costs) per
    transmission; ``effort`` −w·mean((τ/τ_max)²). The reward is (1 − β)·(own terms) +
    β·(team mean), with β = ``reward.team_share`` (0: individual, 1: fully shared).

    **Episode end.** ``terminated`` for every agent on any collision (if
    ``terminate_on_collision``) or on a numerical failure (non-finite state:
    ``infos[agent]["numerical_failure"] = True``, the last finite observation is returned, and
    the env must be reset). ``truncated`` for every agent at ``max_steps``. Finished agents
    leave ``agents``; ``infos[agent]["episode_metrics"]`` then holds the episode metrics.

    ``state()`` is the privileged global state (float32): leader (8), every group's state
    flattened, and the time.

    Version history: v0 — first release.
    """

    metadata = {
        "name": "auv_marl/Formation-v0",
        "render_modes": ["human", "rgb_array"],
        "render_fps": 10,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        scenario: str | Path | Scenario = "training_small",
        action_mode: str = "control",
        render_mode: str | None = None,
        base_controller: Any = None,
        backend: str = "numpy",
        **overrides: Any,
    ) -> None:
        """Create the env.

        Args:
            scenario: Bundled scenario name, YAML path or Scenario.
            action_mode: ``"control"`` or ``"trigger"``.
            render_mode: None, ``"rgb_array"`` or ``"human"``.
            base_controller: Policy computing the control in trigger mode (required there).
            backend: ``"numpy"`` (float64 reference) or ``"jax"`` (the same core functions,
                jitted; float32 unless ``jax_enable_x64`` is set; first step compiles).
            **overrides: Scenario field overrides (see ``load_scenario``).

        """
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode: expected one of {ACTION_MODES}, got {action_mode!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(
                f"render_mode: expected None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        if backend not in BACKENDS:
            raise ValueError(f"backend: expected one of {BACKENDS}, got {backend!r}")
        if action_mode == "trigger" and base_controller is None:
            raise ValueError(
                "action_mode='trigger' needs a base_controller (a Policy); "
                "auv_marl.make_env supplies the built-in formation PD law by default"
            )
        self.scenario = load_scenario(scenario, **overrides)
        self.spec_core = build_core_spec(self.scenario)
        self.metadata = {
            **self.metadata,
            "name": scenario_env_id(self.scenario.name),
            "render_fps": max(1, round(1.0 / self.scenario.dt)),
        }
        self.action_mode = action_mode
        self.backend = backend
        self._jax_step = None
        self.render_mode = render_mode
        self.base_controller = base_controller
        self.possible_agents = list(self.scenario.agent_names)
        self.agents: list[str] = []
        self._group_of = {}
        for gi, group in enumerate(self.spec_core.groups):
            for local, name in enumerate(group.agent_names):
                self._group_of[name] = (gi, local)
        clip = self.scenario.sensing.clip
        obs_space = gymnasium.spaces.Box(-clip, clip, (self.spec_core.obs_dim,), np.float32)
        if action_mode == "control":
            act_space = gymnasium.spaces.Box(
                -1.0, 1.0, (self.spec_core.max_input_dim + 1,), np.float32
            )
        else:
            act_space = gymnasium.spaces.Discrete(2)
        self._observation_spaces = {a: obs_space for a in self.possible_agents}
        self._action_spaces = {a: act_space for a in self.possible_agents}
        self._rng = np.random.default_rng()
        self._episode: functional.EnvState | None = None
        self._obs: np.ndarray | None = None
        self._perception: core.Perception | None = None
        self._links = link_tables(self.spec_core)
        self._metrics: EpisodeMetrics | None = None
        self._renderer = None

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        """Return the shared observation space (the same object on every call)."""
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        """Return the shared action space (the same object on every call)."""
        return self._action_spaces[agent]

    @property
    def state_space(self) -> gymnasium.spaces.Box:
        """Space of :meth:`state`."""
        size = 8 + sum(g.count * g.model.state_dim for g in self.spec_core.groups) + 1
        return gymnasium.spaces.Box(-np.inf, np.inf, (size,), np.float32)

    # ------------------------------------------------------------------ reset
    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start an episode; same seed and config give an identical episode."""
        if seed is not None:
            if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
                raise ValueError(f"reset: seed must be None or an int >= 0, got {seed!r}")
            if seed < 0:
                raise ValueError(f"reset: seed must be None or an int >= 0, got {seed}")
            self._rng = np.random.default_rng(seed)
        spec = self.spec_core
        self._episode, self._obs = functional.reset(spec, self._rng)
        if self._renderer is not None:
            self._renderer.clear_trails()
        self._perception = _read_only(core.perceive(spec, self._state, np))
        self.agents = list(self.possible_agents)
        self._metrics = EpisodeMetrics(spec)
        terms = core.step_terms(spec, self._state, np, self._perception)
        self._metrics.record(self._state, terms, None, None)
        if self.base_controller is not None:
            self.base_controller.reset(self, None if seed is None else seed)
        returned = self._obs.copy()
        observations = {a: returned[i] for i, a in enumerate(self.possible_agents)}
        infos = {a: {} for a in self.agents}
        return observations, infos

    # ------------------------------------------------------------------ step
    def step(self, actions: dict[str, Any]):
        """Advance one step; see the class docstring for action semantics and episode end."""
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        if not self.agents:
            raise RuntimeError(
                f"the episode has ended ({self._end_reason()}); call reset() before step()"
            )
        spec = self.spec_core
        self._check_agents(actions)
        if self.action_mode == "trigger":
            transmit = np.array([self._parse_trigger(a, actions[a]) for a in self.agents])
            base = self._stack(self.base_controller.act(self.local_views()), "base_controller")
            controls, _ = functional.split_actions(spec, base, np)
        else:
            controls, transmit = functional.split_actions(spec, self._stack(actions, "actions"), np)
        episode, obs, reward, terminated, truncated, info = self._advance(controls, transmit)
        new_state, terms, components = episode.core, info.terms, info.components
        failure = "" if info.finite else self._numerical_failure(new_state)
        agents = list(self.agents)
        if failure:
            rewards = {a: 0.0 for a in agents}
            infos = {a: {"numerical_failure": True, "failure": failure} for a in agents}
            terminations = {a: True for a in agents}
            truncations = {a: False for a in agents}
            returned = self._obs.copy()
            observations = {
                a: returned[i] for i, a in enumerate(self.possible_agents) if a in agents
            }
            self._metrics.numerical_failure = failure
            for a in agents:
                infos[a]["episode_metrics"] = self._metrics.summary()
            self.agents = []
            return observations, rewards, terminations, truncations, infos

        self._episode = episode
        self._obs = obs
        self._perception = None if info.perception is None else _read_only(info.perception)
        self._metrics.record(new_state, terms, transmit, new_state.applied)
        terminated, truncated = bool(terminated), bool(truncated)
        observations, rewards, infos = {}, {}, {}
        totals = np.asarray(reward).tolist()
        named = {k: np.asarray(v).tolist() for k, v in components.items()}
        error = np.asarray(terms.formation_error).tolist()
        clearance = np.asarray(terms.obstacle_clearance).tolist()
        distance = np.asarray(terms.vehicle_distance).tolist()
        collided_each = np.asarray(terms.collided, dtype=bool).tolist()
        transmitted = np.asarray(transmit, dtype=bool).tolist()
        live = set(agents)
        returned = self._obs.copy()  # the env keeps its own buffer: writes here change nothing
        for i, a in enumerate(self.possible_agents):
            if a not in live:
                continue
            observations[a] = returned[i]
            rewards[a] = totals[i]
            infos[a] = {
                "reward_terms": {k: v[i] for k, v in named.items()},
                "formation_error": error[i],
                "obstacle_clearance": clearance[i],
                "vehicle_distance": distance[i],
                "collided": collided_each[i],
                "transmitted": transmitted[i],
                "numerical_failure": False,
            }
        terminations = {a: terminated for a in agents}
        truncations = {a: truncated for a in agents}
        if terminated or truncated:
            summary = self._metrics.summary()
            for a in agents:
                infos[a]["episode_metrics"] = summary
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def _advance(self, controls: tuple, transmit: np.ndarray):
        """``functional.step_from_noise`` with this step's noise drawn from the env's RNG.

        With the jax backend the jitted step runs on the same noise and its outputs come back
        as numpy arrays (the perception is then None: ``local_views`` recomputes it).
        """
        spec = self.spec_core
        noise = functional.sample_step_noise(spec, self._rng)
        if self.backend == "numpy":
            # A diverging state overflows; it is detected and reported as a numerical failure,
            # so numpy's floating-point warnings are not the channel for it.
            with np.errstate(all="ignore"):
                return functional.step_from_noise(
                    spec, self._episode, controls, transmit, noise, np
                )
        jax, jnp = functional.jax_namespace()
        if self._jax_step is None:
            self._jax_step = jax.jit(
                lambda state, u, send, n: functional.step_from_noise(spec, state, u, send, n, jnp)
            )
        out = jax.device_get(self._jax_step(self._episode, controls, transmit, noise))
        episode, obs, reward, terminated, truncated, info = jax.tree_util.tree_map(np.asarray, out)
        episode = episode._replace(core=episode.core._replace(step=int(episode.core.step)))
        return episode, obs, reward, terminated, truncated, info._replace(perception=None)

    def _check_agents(self, actions: dict[str, Any]) -> None:
        if not isinstance(actions, dict):
            raise ValueError(
                f"actions: expected a dict agent -> action, got {type(actions).__name__}"
            )
        for agent in actions:
            if agent not in self._group_of:
                raise ValueError(
                    f"agent {agent!r}: unknown (agents: {', '.join(self.possible_agents)})"
                )
            if agent not in self.agents:
                raise ValueError(f"agent {agent!r}: is done (terminated or truncated); reset first")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"agent {missing[0]!r}: no action given (every live agent must act)")

    def _parse_trigger(self, agent: str, action: Any) -> bool:
        value = np.asarray(action) if not isinstance(action, (dict, set)) else np.asarray(None)
        numeric = value.dtype.kind in "iuf"  # Discrete(2): an int; bools and strings are not
        if value.shape not in ((), (1,)) or not numeric:
            raise ValueError(
                f"agent {agent!r}: trigger action must be the int 0 or 1, got {action!r}"
            )
        value = value.reshape(())
        if not np.isfinite(value) or value not in (0, 1):
            raise ValueError(f"agent {agent!r}: trigger action must be 0 or 1, got {action!r}")
        return bool(value == 1)

    def _stack(self, actions: dict[str, Any], source: str) -> np.ndarray:
        """(N, m + 1) float64 control-mode actions in agent order, each agent's validated."""
        rows = []
        for name in self.possible_agents:
            if name not in actions:
                raise ValueError(f"agent {name!r}: {source} has no action for it")
            rows.append(self._action_array(name, actions[name], source))
        return np.stack(rows)

    def _action_array(self, agent: str, action: Any, source: str) -> np.ndarray:
        """One agent's control-mode action as a validated ``(m + 1,)`` float64 array."""
        shape = (self.spec_core.max_input_dim + 1,)
        try:
            a = np.asarray(action)
        except ValueError as error:  # ragged nested sequences
            raise ValueError(
                f"agent {agent!r}: {source} action is not an array: {error}"
            ) from error
        if a.dtype.kind not in "iuf":
            raise ValueError(
                f"agent {agent!r}: {source} action must be real numbers, got "
                f"{type(action).__name__} of dtype {a.dtype} ({action!r:.60})"
            )
        if a.shape != shape:
            raise ValueError(
                f"agent {agent!r}: {source} action has shape {a.shape}, expected {shape}"
            )
        a = a.astype(np.float64, copy=False)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"agent {agent!r}: {source} action is not finite: {a.tolist()}")
        return a

    def _end_reason(self) -> str:
        if self._metrics is not None and self._metrics.numerical_failure:
            return f"numerical failure: {self._metrics.numerical_failure}"
        return "terminated or truncated"

    def _numerical_failure(self, state: core.CoreState) -> str:
        # float32 is what observations and state() carry: beyond its range is a failure too.
        if not (np.abs(state.leader) <= _FLOAT32_MAX).all():
            return "leader state is not finite in float32"
        for group, x in zip(self.spec_core.groups, state.groups):
            if (np.abs(x) <= _FLOAT32_MAX).all():
                continue
            bad = ~np.all(np.abs(x) <= _FLOAT32_MAX, axis=1)
            if np.any(bad):
                names = [group.agent_names[i] for i in np.flatnonzero(bad)]
                return f"state of {', '.join(names)} is not finite in float32"
        return ""

    # ------------------------------------------------------------------ access
    def local_views(self, agents: list[str] | None = None) -> dict[str, LocalView]:
        """Onboard information of each live agent (what scripted policies act on)."""
        if self._state is None:
            raise RuntimeError("call reset() before local_views()")
        if agents is not None:
            unknown = [a for a in agents if a not in self._group_of]
            if unknown:
                raise ValueError(
                    f"local_views: unknown agent {unknown[0]!r} "
                    f"(agents: {', '.join(self.possible_agents)})"
                )
        if self._perception is None:
            self._perception = _read_only(core.perceive(self.spec_core, self._state, np))
        return build_views(
            self.spec_core,
            self._state,
            self._obs,
            self.agents if agents is None else agents,
            self._perception,
            self._links,
        )

    def state(self) -> np.ndarray:
        """Privileged global state (for centralised critics)."""
        if self._state is None:
            raise RuntimeError("call reset() before state()")
        parts = [self._state.leader] + [x.ravel() for x in self._state.groups]
        parts.append(np.array([self._state.step * self.scenario.dt]))
        return np.concatenate(parts).astype(np.float32)

    @property
    def core_state(self) -> core.CoreState:
        """The current pure-core state (read-only use)."""
        return self._state

    @property
    def episode_params(self) -> tuple:
        """Per-group model parameters of this episode (with model uncertainty applied)."""
        if self._episode is None:
            raise RuntimeError("call reset() before episode_params")
        return functional.episode_params(self.spec_core, self._episode)

    @property
    def _state(self) -> core.CoreState | None:
        return None if self._episode is None else self._episode.core

    def episode_metrics(self) -> dict[str, Any]:
        """Metrics of the episode so far (see ``EpisodeMetrics.summary``)."""
        if self._metrics is None:
            raise RuntimeError("call reset() before episode_metrics()")
        return self._metrics.summary()

    @property
    def vehicle_types(self) -> tuple[str, ...]:
        """Vehicle model names in the order of the observation's one-hot block."""
        return self.spec_core.vehicle_types

    # ------------------------------------------------------------------ render
    def render(self):
        """``rgb_array``: an (H, W, 3) uint8 frame; ``human``: draw in a window."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; nothing to render")
            return None
        if self._state is None:
            raise RuntimeError("call reset() before render()")
        if self._renderer is None:
            self._renderer = Renderer(self.spec_core, human=self.render_mode == "human")
        frame = self._renderer.draw(self._state, self._metrics)
        return None if self.render_mode == "human" else frame

    def close(self) -> None:
        """Release the renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state

    def __repr__(self) -> str:
        return (
            f"FormationEnv({self.scenario.name!r}, action_mode={self.action_mode!r}, "
            f"agents={len(self.possible_agents)})"
        )


_FLOAT32_MAX = float(np.finfo(np.float32).max)


def _read_only(perception: core.Perception) -> core.Perception:
    """Mark the perception's numpy arrays read-only and return it.

    Every ``local_views()`` call of a step hands out rows of the same arrays, so a policy must
    not be able to change, by writing into its view, what the next call returns.
    """
    for value in perception:
        for leaf in value if isinstance(value, tuple) else (value,):
            if isinstance(leaf, np.ndarray):
                leaf.flags.writeable = False
    return perception
