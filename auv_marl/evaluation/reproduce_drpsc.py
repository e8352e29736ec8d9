"""Reproduction of DRPSC's Tables 4–5 over perturbed starts.

Liu, Li, Tian, Mai, "Distributed Robust Predefined-Time Sliding Mode Control for AUV-USV
Heterogeneous Multi-Agent Systems Based on Memory Event-Triggered Mechanism Under Input
Saturation", J. Mar. Sci. Eng. 2025, 13(8), 1428, §5.2 (Tables 4–5).

Runs DRPSC (METM), FTSMC and SMC (relative trigger) on ``drpsc_auv_usv`` with the paper's
disturbances and with every disturbance ×5, from each of the perturbed starts
(``evaluation.spread.PerturbedStarts``: episode seeds with the followers' initial positions
jittered), and measures per start, agent and axis the convergence time, SD of the control
inputs, RMSE of the tracking errors and its growth ×1 → ×5 (Table 4), per control channel
the transmissions, their share of the samples and the minimum inter-event time (Table 5),
and the PTSO estimation error at T_ob.

Each controller's starts × levels run in the closed-loop engine (:func:`simulate_batch`:
``rollout.scan_from`` with the pure ``DRPSCController`` and the functional env step, jitted,
side by side under ``vmap`` or one after another; checked against FormationEnv + the
``drpsc`` Policy by the tests); the three controllers go to a process pool.

Errors (evaluation only, against the *true* leader): USV axes x, y, ψ = pose − (leader +
β); AUV ρ = ‖p − p_d‖ and the controller's LOS angles θ_L, φ_L. Convergence time = the
first time after which |e| stays ≤ ``BAND`` (0.05 m or rad) for the rest of the run;
``None`` (never settled) when |e| > ``BAND`` at the last sample. Transmissions are counted
on the normal-disturbance run; the SD of the control inputs is that of the applied
(saturated, ±300) actuator inputs of that run.

Result layout: every headline figure ``F`` keeps its per-controller table
``result[F][controller][agent][axis or channel]`` (the median over the starts, ``None``
where more than half of the starts gave ``None``), ``result["spread"][F]`` holds the same
tree of ``spread(...)`` entries (median, min, max, per-start values), and
``result["claims"][name]`` is ``{"statement", "holds", "n", "fraction"}`` for each claim of
``CLAIMS``, evaluated per start (paired across controllers: each start runs every
controller from the same initial state and model draw).

``trigger_ablation`` and ``disturbance_variation_events`` (and ``python -m
auv_marl.evaluation.reproduce_drpsc``) give the transmission analysis of
docs/baselines/drpsc.md: laws × triggers × eq. (46) variants, disturbance on/off, the
continuous loop, and the events needed just to follow the disturbance (the closed-form
lower bound :func:`events_lower_bound`). ``surge_rejection_sweep`` (``python -m
auv_marl.evaluation.reproduce_drpsc --surge-sweep --steps 35000 [--plots DIR]``) lowers
the AUV's surge disturbance rejection (Υ on u only) and measures τ_u transmissions against
ρ RMSE next to the paper's point.
"""

from __future__ import annotations

import dataclasses
import functools
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any, NamedTuple

import numpy as np

import auv_marl
from auv_marl import functional, rollout
from auv_marl.baselines.drpsc.controller import TeamController, make_law
from auv_marl.baselines.drpsc.observer import _wrap_heading
from auv_marl.baselines.drpsc.params import AUV_GAINS, USV_GAINS
from auv_marl.baselines.drpsc.policy import team_controller
from auv_marl.baselines.pure import DRPSCController
from auv_marl.envs import core
from auv_marl.evaluation.spread import PerturbedStarts, format_spread, rate, spread

CONTROLLERS = ("drpsc", "ftsmc", "smc")
COMPARATORS = ("ftsmc", "smc")
LEVELS = (1.0, 5.0)
BAND = 0.05
QUICK_STEPS = 700
QUICK_STARTS = 2
FULL_STEPS = 35_000
T_OB_S = 5.0  # PTSO predefined time T_ob (§5.1)
STEADY_FROM_S = 20.0
"""Start of the "steady" window [s] (after every transient of the run): ablation rates and
the max |τ_E| of the transmission lower bound."""
VMAP_FROM = 200_000
"""Run-steps (runs × steps) per controller from which ``reproduce`` vectorizes the batch:
``vmap`` halves the cost per run-step but compiles ≈ 4 s longer (docs/baselines/drpsc.md)."""
SCENARIO = "drpsc_auv_usv"
_POLICY = {"drpsc": ("drpsc", "memory"), "drpsc_memoryless": ("drpsc", "relative"),
           "ftsmc": ("ftsmc", "relative"), "smc": ("smc", "relative")}

CLAIMS = {
    "auv_rho_faster": "DRPSC's AUV rho settles within 20 s (paper: 15 s) and each "
                      "comparator's at least 5 s later or never",
    "usv_settle_within_5s": "every USV axis of DRPSC settles within 5 s (paper: 3-5 s)",
    "usv_faster_every_axis": "DRPSC settles before FTSMC and SMC on every USV axis",
    "ptso_below_1pct": "PTSO error at T_ob below 1 % of its initial value, every follower",
    "min_inter_event_positive": "every actuator channel of every controller has >= 2 events "
                                "and a minimum inter-event time > 0",
    "usv_rmse_grows_less": "DRPSC's RMSE grows less from x1 to x5 than both comparators' on "
                           "every USV axis",
    "auv_rho_rmse_grows_less": "DRPSC's AUV rho RMSE grows less from x1 to x5 than both "
                               "comparators'",
    "transmissions_at_most_10pct": "DRPSC transmits on <= 10 % of samples on every channel",
    "transmissions_at_most_half": "DRPSC transmits at most half of min(FTSMC, SMC) on every "
                                  "channel",
    "control_sd_smaller": "DRPSC's SD of the applied control is below both comparators' on "
                          "every channel",
    "rmse_lower_normal": "DRPSC's RMSE at the paper's disturbance level is below both "
                         "comparators' on every axis",
}
"""Headline claims of the paper (§5.2) evaluated per start by :func:`claim_holds`."""

FIGURES = ("convergence_time_s", "control_sd", "rmse_normal", "rmse_large", "rmse_growth",
           "transmissions", "transmission_pct", "min_inter_event_s",
           "ptso_error_ratio_at_t_ob", "tau_u_steady_pct")
"""Per-start figures (``tau_u_steady_pct``: see :func:`measure_start`)."""


CHUNK = 100
"""Steps per compiled scan; longer runs call it repeatedly (one compile serves any length)."""


class Trace(NamedTuple):
    """Per-step records of a run (leading axis: step; from :func:`simulate_batch`: run, step).

    Attributes:
        errors: (N, 3) tracking errors after the step against the *true* leader: USV
            x, y, ψ [m, rad]; AUV ρ = ‖p − p_d‖ [m] and the controller's θ_L, φ_L [rad].
        commands: (N, 3) actuator-held commands τ_E [N, N·m].
        estimate_error: (N,) ‖χ̂ − χ_L‖ of the PTSO after the step.

    """

    errors: Any
    commands: Any
    estimate_error: Any


class Start(NamedTuple):
    """One run of :func:`simulate_batch`.

    Episode ``seed`` (reset and network-noise key), disturbance factor ``scale``, factor
    ``gain`` on the plant's inputs (0: do nothing).
    """

    seed: int
    scale: float = 1.0
    gain: float = 1.0


@dataclasses.dataclass(frozen=True)
class PolicyActions:
    """A ``DRPSCController`` whose commands reach the plant as the ``drpsc`` Policy's do.

    The held fractions pass the float32 cast of the env's action space before the input
    limits scale them; ``gain`` multiplies the result (1: the controller; 0: the do-nothing
    negative control, whose controller still runs, observer and triggers included).
    """

    base: DRPSCController
    gain: Any = 1.0
    name: str = "drpsc"

    def init(self, spec: Any, state: functional.EnvState, xp: Any) -> Any:
        """The base controller's initial state."""
        return self.base.init(spec, state, xp)

    def act(self, spec: Any, state: functional.EnvState, policy_state: Any, key: Any,
            xp: Any) -> tuple:
        """``gain`` × the Policy's held commands; transmit off."""
        fractions, policy_state = self.base.fractions(spec, state, policy_state, key, xp)
        controls = tuple(
            self.gain * (f.astype(xp.float32).astype(xp.float64) * xp.asarray(g.input_limit))
            for f, g in zip(fractions, spec.groups))
        return controls, xp.zeros(spec.n_followers, dtype=bool), policy_state


class _Scaled:
    """``factor`` × a disturbance model (the scenario's disturbances are linear in scale)."""

    def __init__(self, base: Any, factor: Any) -> None:
        self.base, self.factor = base, factor

    def value(self, t: Any, xp: Any) -> Any:
        return self.factor * self.base.value(t, xp)


def _trace(spec: Any, state: functional.EnvState, policy_state: Any, obs: Any, reward: Any,
           info: Any) -> Trace:
    """The :class:`Trace` of one step (the ``record`` of ``rollout.scan_from``)."""
    _, xp = functional.jax_namespace()
    s, lead = state.core, state.core.leader
    offsets = core.formation_offsets(spec, s.step * spec.dt,
                                     xp.full((spec.n_followers,), lead[3]), xp)
    rows = []
    for group, x, e in zip(spec.groups, s.groups, policy_state.errors):
        off = offsets[group.start:group.start + group.count]
        if group.model.has_depth:  # AUV: 3-D distance and the LOS angles
            d = x[:, :3] - lead[:3] - off
            rows.append(xp.concatenate([xp.sqrt(xp.sum(d * d, axis=1))[:, None], e[:, 1:]], 1))
        else:
            rows.append(xp.stack([x[:, 0] - lead[0] - off[:, 0], x[:, 1] - lead[1] - off[:, 1],
                                  _wrap(x[:, 2] - lead[3])], axis=1))
    diff = _wrap_heading(policy_state.observer.estimate - lead[None, :], xp)
    return Trace(errors=xp.concatenate(rows, axis=0),
                 commands=xp.concatenate([t.held for t in policy_state.trigger], axis=0),
                 estimate_error=xp.sqrt(xp.sum(diff * diff, axis=1)))


def make_runner(team: TeamController, steps: int, batched: bool = False):
    """Jitted ``run(state, policy_state, scale, gain, key) -> (state, policy_state, Trace)``.

    ``steps`` closed-loop steps of ``rollout.scan_from`` on ``team.spec`` with every
    disturbance × ``scale`` (traced: one compile serves every level) and the controller
    :class:`PolicyActions` (``team``, ``gain``), from an ``EnvState`` and ``ControllerState``;
    the run does not end at the scenario's ``max_steps``. ``batched``: vmapped over a
    leading axis of every argument. Call under ``jax.enable_x64(True)``.
    """
    jax, _ = functional.jax_namespace()
    scenario = dataclasses.replace(team.spec.scenario, max_steps=int(np.iinfo(np.int32).max))
    spec = dataclasses.replace(team.spec, scenario=scenario)
    base, record = DRPSCController(team=team), functools.partial(_trace, spec)

    def run(state, policy_state, scale, gain, key):
        groups = tuple(g if g.disturbance is None
                       else dataclasses.replace(g, disturbance=_Scaled(g.disturbance, scale))
                       for g in spec.groups)
        state, policy_state, trace, _ = rollout.scan_from(
            dataclasses.replace(spec, groups=groups), PolicyActions(base, gain), state,
            policy_state, jax.random.fold_in(key, state.core.step), steps, record)
        return state, policy_state, trace

    return jax.jit(jax.vmap(run) if batched else run)


_RUNNERS: dict[tuple, Any] = {}


def _runner(team: TeamController, steps: int, batched: bool):
    """:func:`make_runner`, cached; building one for another team drops the previous team's."""
    key = (id(team), steps, batched)
    if key not in _RUNNERS:
        for old in [k for k in _RUNNERS if k[0] != id(team)]:
            del _RUNNERS[old]
        _RUNNERS[key] = (team, make_runner(team, steps, batched))
    return _RUNNERS[key][1]


def initial(team: TeamController, spec: Any, seed: int) -> tuple:
    """``(EnvState, ControllerState)`` at the start of a run (numpy).

    The state is ``functional.reset(spec, default_rng(seed))``, i.e. ``FormationEnv.reset(seed)``
    of ``spec``'s env (its ``initial_position_jitter`` applies); the controller's ``init``.
    """
    state, _ = functional.reset(spec, np.random.default_rng(seed))
    return state, DRPSCController(team=team).init(spec, state, np)


def start_carry(team: TeamController, spec: Any, start: Start) -> tuple:
    """``(state, policy_state, scale, gain, key)`` of a run (:func:`initial`; numpy)."""
    jax, _ = functional.jax_namespace()
    state, policy_state = initial(team, spec, start.seed)
    return (state, policy_state, np.float64(start.scale), np.float64(start.gain),
            np.asarray(jax.random.PRNGKey(start.seed)))


def simulate_batch(team: TeamController, spec: Any, starts: Any, steps: int,
                   vectorize: bool = True) -> tuple[Any, Trace]:
    """Run every :class:`Start` of ``starts`` for ``steps`` steps (:func:`make_runner`).

    Each run begins at :func:`start_carry` and goes in compiled chunks of ``CHUNK`` steps
    (cached per team: one compile serves any length and level). With ``vectorize`` the
    starts run side by side (``jax.vmap``); without, one after another through the
    single-run chunk, which is cheaper to compile (docs/baselines/drpsc.md compares them).

    Returns:
        ``((final CoreStates, final ControllerStates), Trace)``, numpy, run axis first.

    """
    jax, jnp = functional.jax_namespace()
    starts = list(starts)
    if not starts:
        raise ValueError("simulate_batch: no starts")
    if spec.n_followers != team.spec.n_followers:
        raise ValueError("simulate_batch: spec is not the team's scenario")
    flat = [jax.tree_util.tree_flatten(start_carry(team, spec, s)) for s in starts]
    treedef, runs = flat[0][1], [leaves for leaves, _ in flat]
    if vectorize:  # stacked on the host: no device op per leaf
        runs = [[np.stack(x) for x in zip(*runs)]]
    finals, traces = [], []
    with jax.enable_x64(True):
        for leaves in runs:
            carry = treedef.unflatten([jnp.asarray(x) for x in leaves])
            parts, done = [], 0
            while done < steps:
                n = min(CHUNK, steps - done)
                *state, trace = _runner(team, n, vectorize)(*carry)
                carry = (*state, *carry[2:])
                parts.append(trace)
                done += n
            finals.append(jax.device_get((carry[0].core, carry[1])))
            parts = jax.device_get(parts)
            traces.append(Trace(*(np.concatenate(p, axis=int(vectorize)) for p in zip(*parts))))
    if vectorize:
        return finals[0], traces[0]
    return (jax.tree_util.tree_map(lambda *xs: np.stack(xs), *finals),
            Trace(*(np.stack(f) for f in zip(*traces))))


def simulate(spec: Any, team: TeamController, steps: int, scale: float = 1.0, seed: int = 0,
             gain: float = 1.0) -> tuple[Any, Trace]:
    """One run of :func:`simulate_batch`: ``((final CoreState, ControllerState), Trace)``."""
    jax, _ = functional.jax_namespace()
    out = simulate_batch(team, spec, [Start(seed, scale, gain)], steps, vectorize=False)
    return jax.tree_util.tree_map(lambda x: x[0], out)


def events_lower_bound(f: np.ndarray, xi1: float, held: float, xi2: float) -> dict[str, float]:
    """Fewest events a held command that cancels ``f`` needs, in closed form.

    ``f``: the disturbance at the samples of a window.  The trigger's threshold is at most
    θ = ξ₁ max|τ_E| + ξ₂ (``held`` = max|τ_E|; METM's ξ₁(κ₁|τ_E(t)| + κ₂|τ_E(t − Λ)|) with
    κ₁ + κ₂ = 1 is bounded the same way).  A command τ̄_k = f_k (+ a constant) keeps
    |τ̄_k − τ_E,k| < θ at every sample, and an event moves τ_E by less than θ + δ, δ =
    max_k |f_{k+1} − f_k| (the gap was < θ one sample before).  On each of the P monotone
    pieces of the sampled f, τ_E must then cover the piece's rise or fall less 2θ (it may
    start and end up to θ inside), so TV(τ_E) ≥ TV(f) − 2θP and

        N ≥ (TV(f) − 2θP) / (θ + δ),    P = turning points of f + 1.

    Returns ``events`` (that bound, ≥ 0), ``naive`` (TV(f)/θ: ignores the overshoot and the
    slack, so it is an estimate, not a bound), ``total_variation``, ``threshold`` θ,
    ``max_step_change`` δ and ``turning_points``.
    """
    f = np.asarray(f, float)
    d = np.diff(f)
    tv = float(np.abs(d).sum())
    moving = d[d != 0.0]
    turns = int(np.count_nonzero(np.sign(moving[1:]) != np.sign(moving[:-1])))
    theta = float(xi1 * held + xi2)
    delta = float(np.abs(d).max()) if d.size else 0.0
    return {"events": max(0.0, (tv - 2.0 * theta * (turns + 1)) / (theta + delta)),
            "naive": tv / theta, "total_variation": tv, "threshold": theta,
            "max_step_change": delta, "turning_points": turns}


def make_scenario_env(disturbance_scale: float = 1.0, max_steps: int | None = None,
                      pitch_yaw: bool = False, jitter: float = 0.0):
    """Build the DRPSC env with every group's disturbance scaled by ``disturbance_scale``.

    ``pitch_yaw=True``: the AUV disturbance's literal reading f_q = f_r = f_u
    (``world.ocean.drpsc_auv_disturbance``). ``jitter``: the scenario's
    ``initial_position_jitter`` [m].
    """
    scenario = auv_marl.load_scenario(SCENARIO)
    team = []
    for group in scenario.team:
        disturbance = dict(group.disturbance)
        if disturbance_scale != 1.0:
            disturbance["scale"] = disturbance_scale
        if pitch_yaw and disturbance.get("type") == "drpsc_auv":
            disturbance["pitch_yaw"] = True
        team.append(dataclasses.replace(group, disturbance=disturbance))
    scenario = dataclasses.replace(scenario, team=tuple(team),
                                   initial_position_jitter=float(jitter))
    if max_steps is not None:
        scenario = dataclasses.replace(scenario, max_steps=max_steps)
    return auv_marl.make_env(scenario)


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _axes(agent: str) -> tuple[str, ...]:
    return ("rho", "theta_L", "phi_L") if agent.startswith("auv") else ("x", "y", "psi")


def _convergence(e: np.ndarray, dt: float) -> float | None:
    """First time after which |e| ≤ ``BAND`` to the end; None if |e| > BAND at the end."""
    out = np.flatnonzero(np.abs(e) > BAND)
    if out.size == 0:
        return 0.0
    return None if out[-1] == e.shape[0] - 1 else float((out[-1] + 1) * dt)


def measure_start(errors: dict, applied: np.ndarray, est_err: np.ndarray,
                  est_err0: np.ndarray, counts: np.ndarray, gaps: np.ndarray,
                  info: dict) -> dict[str, Any]:
    """The headline figures of one start of one controller.

    Args:
        errors: ``{level: (steps, N, 3) Trace.errors}`` for each disturbance level.
        applied: (steps, N, 3) applied (saturated) inputs of the ×1 run.
        est_err: (steps, N) PTSO ‖χ̂ − χ_L‖ of the ×1 run after each step.
        est_err0: (N,) the same at step 0 (before the first update).
        counts: (N, 3) transmissions per channel of the ×1 run.
        gaps: (N, 3) minimum inter-event times [s] (inf: fewer than two events).
        info: ``agents``, ``channels`` (per agent), ``dt``, ``steps``, ``f_u`` ((steps + 1,)
            AUV surge disturbance at ×1 at t = k dt), ``xi1``, ``xi2`` (the AUV's trigger
            constants).

    Returns:
        ``{figure: {agent: {axis or channel: value}}}`` for the figures of ``FIGURES``.
        ``tau_u_steady_pct`` (AUV only), over the window t ≥ ``STEADY_FROM_S`` (the whole
        run if it ends less than 5 s later): ``measured``, the share of the window's
        samples at which the held τ_u changed; ``needed``, the closed-form lower bound
        (:func:`events_lower_bound`) on the events of a held command that cancels f_u, with
        θ = ξ₁ max|τ_E| + ξ₂ of this run, as a share of the window's samples; ``naive``,
        TV(f_u)/θ (an estimate, not a bound). A ``needed`` above 10 % rules out the ≤ 10 %
        claim for any controller that cancels the printed disturbance.

    """
    dt, steps = info["dt"], info["steps"]
    t_ob = int(round(T_OB_S / dt)) - 1
    normal, large = errors[LEVELS[0]], errors[LEVELS[1]]
    out: dict[str, Any] = {k: {} for k in FIGURES}
    for i, agent in enumerate(info["agents"]):
        axes, chans = _axes(agent), info["channels"][agent]
        e_n, e_l = normal[:, i], large[:, i]
        rn = {a: float(np.sqrt(np.mean(e_n[:, j] ** 2))) for j, a in enumerate(axes)}
        rl = {a: float(np.sqrt(np.mean(e_l[:, j] ** 2))) for j, a in enumerate(axes)}
        out["convergence_time_s"][agent] = {a: _convergence(e_n[:, j], dt)
                                            for j, a in enumerate(axes)}
        out["rmse_normal"][agent], out["rmse_large"][agent] = rn, rl
        out["rmse_growth"][agent] = {a: rl[a] - rn[a] for a in axes}
        out["control_sd"][agent] = {ch: float(np.std(applied[:, i, j]))
                                    for j, ch in enumerate(chans)}
        out["transmissions"][agent] = {ch: int(counts[i, j]) for j, ch in enumerate(chans)}
        out["transmission_pct"][agent] = {ch: 100.0 * float(counts[i, j]) / steps
                                          for j, ch in enumerate(chans)}
        out["min_inter_event_s"][agent] = {
            ch: (float(gaps[i, j]) if np.isfinite(gaps[i, j]) else None)
            for j, ch in enumerate(chans)}
        if steps > t_ob:
            out["ptso_error_ratio_at_t_ob"][agent] = float(
                est_err[t_ob, i] / max(est_err0[i], 1e-12))
        if agent.startswith("auv"):
            w0 = int(round(STEADY_FROM_S / dt)) if steps * dt >= STEADY_FROM_S + 5.0 else 0
            window = applied[w0:, i, 0]
            held = float(np.max(np.abs(window)))
            bound = events_lower_bound(info["f_u"][w0 + 1:], info["xi1"], held, info["xi2"])
            changed = np.count_nonzero(np.diff(window))
            samples = max(window.shape[0] - 1, 1)
            out["tau_u_steady_pct"][agent] = {
                "measured": 100.0 * changed / samples,
                "needed": 100.0 * bound["events"] / samples,
                "naive": 100.0 * bound["naive"] / samples}
    return out


def run_starts(controller: str, steps: int, starts: PerturbedStarts, do_nothing: bool = False,
               levels: tuple = LEVELS, team: Any = None,
               vectorize: bool = True) -> dict[str, Any]:
    """Every start × level of one controller in one batch (one compile); per-start figures.

    Args:
        controller: Key of the policy table (``CONTROLLERS``, or ``"drpsc_memoryless"``).
        steps: Samples per run.
        starts: The perturbed starts (env seeds, ``initial_position_jitter``).
        do_nothing: Also run the do-nothing policy from the same starts, in the same batch:
            no input reaches the plant (the controller's output is multiplied by 0),
            nothing is transmitted to the actuators, and the leader estimate stays at
            χ̂(0). Its figures are the negative control of the claims.
        levels: Disturbance factors; the first is the normal run.
        team: The ``TeamController`` to run (default: ``team_for(spec, controller)``); pass
            one to share its compiled loop with other :func:`simulate` calls.
        vectorize: Run the batch side by side (``jax.vmap``) or one run after another
            through one compiled chunk (:func:`simulate_batch`).

    Returns:
        ``figures``: per start ``measure_start(...)``; ``do_nothing``: the same for the
        do-nothing policy (None unless requested); ``final``: per start the tuple of group
        states (n_g, d) at the end of the normal run, ``ends``: per start the (N, 3) errors
        after its first and last step (``do_nothing_final``, ``do_nothing_ends`` likewise);
        ``info`` (see :func:`measure_start`), ``first_errors``: (steps, N, 3) errors of
        the first start's normal run.

    """
    spec = make_scenario_env(1.0, steps, jitter=starts.jitter).spec_core
    team = team_for(spec, controller) if team is None else team
    seeds = list(starts.seeds)
    gains = (1.0, 0.0) if do_nothing else (1.0,)
    batch = [Start(s, level, gain) for gain in gains for level in levels for s in seeds]
    (final, ctrl), trace = simulate_batch(team, spec, batch, steps, vectorize=vectorize)
    limits = np.concatenate([np.broadcast_to(np.asarray(g.input_limit, float), (g.count, 3))
                             for g in spec.groups])
    agents = list(spec.agent_names)
    channels = {a: list(grp.spec.model.input_names)
                for grp in team.groups for a in grp.spec.agent_names}
    dt = spec.dt
    t = np.arange(steps + 1) * dt
    f_u = np.zeros(steps + 1)
    for group in spec.groups:
        if group.model.kind == "underactuated_auv" and group.disturbance is not None:
            f_u = np.asarray(group.disturbance.value(t, np))[:, 0]
    info = {"agents": agents, "channels": channels, "dt": dt, "steps": steps, "f_u": f_u,
            "xi1": float(np.asarray(AUV_GAINS.xi1).ravel()[0]),
            "xi2": float(np.asarray(AUV_GAINS.xi2).ravel()[0])}
    t_ob = int(round(T_OB_S / dt)) - 1
    per_gain = len(levels) * len(seeds)
    out: dict[str, Any] = {"info": info, "first_errors": trace.errors[0], "do_nothing": None}
    lead0 = np.asarray(spec.initial_leader)
    for g, gain in enumerate(gains):
        figures, finals, ends = [], [], []
        for k, seed in enumerate(seeds):
            rows = [g * per_gain + j * len(seeds) + k for j in range(len(levels))]
            est0 = np.asarray(initial(team, spec, seed)[1].observer.estimate)
            err0 = np.linalg.norm(_wrap_heading(est0 - lead0, np), axis=1)
            errors = {level: trace.errors[r] for level, r in zip(levels, rows)}
            if gain:
                counts = np.concatenate([np.asarray(tr.count)[rows[0]] for tr in ctrl.trigger])
                gaps = np.concatenate([grp.trigger.min_inter_event_s(
                    tr._replace(min_gap=np.asarray(tr.min_gap)[rows[0]]))
                    for grp, tr in zip(team.groups, ctrl.trigger)])
                applied = np.clip(trace.commands[rows[0]], -limits, limits)
                est_err = trace.estimate_error[rows[0]]
            else:  # do nothing: no inputs, no transmissions, the estimate stays at χ̂(0)
                counts = np.zeros((len(agents), 3), int)
                gaps = np.full((len(agents), 3), np.inf)
                applied = np.zeros_like(trace.commands[rows[0]])
                est_err = np.zeros((steps, len(agents)))
                if steps > t_ob:
                    lead = np.asarray(core.leader_step(spec, lead0, (t_ob + 1) * dt, np))
                    est_err[t_ob] = np.linalg.norm(_wrap_heading(est0 - lead, np), axis=1)
            figures.append(measure_start(errors, applied, est_err, err0, counts, gaps, info))
            finals.append(tuple(np.asarray(x)[rows[0]] for x in final.groups))
            ends.append((trace.errors[rows[0], 0], trace.errors[rows[0], -1]))
        prefix = "" if gain else "do_nothing_"
        out["figures" if gain else "do_nothing"] = figures
        out[prefix + "final"], out[prefix + "ends"] = finals, ends
    return out


def team_for(spec: Any, controller: str):
    """The ``TeamController`` of ``controller`` (a key of the policy table) on ``spec``."""
    law, trigger = _POLICY[controller]
    return team_controller(spec, law, trigger)


def _settled(v: float | None) -> float:
    return np.inf if v is None else v


def claim_holds(figs: dict[str, dict], name: str) -> bool:
    """Does claim ``name`` of ``CLAIMS`` hold in one start?

    Args:
        figs: ``{controller: measure_start(...) of this start}`` for "drpsc" and the
            comparators (pass a negative control's figures as "drpsc" to check that the
            claim can fail).
        name: A key of ``CLAIMS``.

    """
    d = figs["drpsc"]
    conv = {c: figs[c]["convergence_time_s"] for c in figs}
    usv = [(a, x) for a, axes in d["convergence_time_s"].items() if not a.startswith("auv")
           for x in axes]
    auv = [a for a in d["convergence_time_s"] if a.startswith("auv")]
    if name == "auv_rho_faster":
        return all(_settled(conv["drpsc"][a]["rho"]) < 20.0
                   and all(_settled(conv[c][a]["rho"]) > conv["drpsc"][a]["rho"] + 5.0
                           for c in COMPARATORS) for a in auv)
    if name == "usv_settle_within_5s":
        return all(_settled(conv["drpsc"][a][x]) <= 5.0 for a, x in usv)
    if name == "usv_faster_every_axis":
        return all(_settled(conv["drpsc"][a][x]) < min(_settled(conv[c][a][x])
                                                       for c in COMPARATORS) for a, x in usv)
    if name == "ptso_below_1pct":
        ratios = d["ptso_error_ratio_at_t_ob"]
        return bool(ratios) and all(r < 0.01 for r in ratios.values())
    if name == "min_inter_event_positive":
        return all(n >= 2 and (g is not None and g > 0)
                   for c in figs for a, chans in figs[c]["transmissions"].items()
                   for n, g in zip(chans.values(), figs[c]["min_inter_event_s"][a].values()))
    if name == "usv_rmse_grows_less":
        return all(d["rmse_growth"][a][x] < min(figs[c]["rmse_growth"][a][x]
                                                for c in COMPARATORS) for a, x in usv)
    if name == "auv_rho_rmse_grows_less":
        return all(d["rmse_growth"][a]["rho"] < min(figs[c]["rmse_growth"][a]["rho"]
                                                    for c in COMPARATORS) for a in auv)
    if name == "control_sd_smaller":
        below, total = cells_below(figs, "control_sd")
        return below == total
    if name == "rmse_lower_normal":
        below, total = cells_below(figs, "rmse_normal")
        return below == total
    pct = {c: figs[c]["transmission_pct"] for c in figs}
    cells = [(a, ch) for a, chans in pct["drpsc"].items() for ch in chans]
    if name == "transmissions_at_most_10pct":
        return all(pct["drpsc"][a][ch] <= 10.0 for a, ch in cells)
    if name == "transmissions_at_most_half":
        return all(pct["drpsc"][a][ch] <= 0.5 * min(pct[c][a][ch] for c in COMPARATORS)
                   for a, ch in cells)
    raise ValueError(f"claim: expected one of {tuple(CLAIMS)}, got {name!r}")


def cells_below(figs: dict[str, dict], figure: str, than: tuple = COMPARATORS,
                vehicles: str = "all", subject: str = "drpsc") -> tuple[int, int]:
    """(cells where ``subject``'s ``figure`` is below every controller of ``than``, cells).

    A cell is one (agent, axis or channel) of ``figure`` in one start; ``vehicles``: "all",
    "usv" or "auv".
    """
    d = figs[subject][figure]
    cells = [(a, x) for a in d for x in d[a]
             if vehicles == "all" or a.startswith("auv") == (vehicles == "auv")]
    below = sum(d[a][x] < min(figs[c][figure][a][x] for c in than) for a, x in cells)
    return int(below), len(cells)


def claim_status(holds: int, n: int) -> str:
    """A claim's status from its rate over the starts.

    Reproduced in ≥ 90 % of them, not reproduced in ≤ 10 %, mixed otherwise (the tests'
    ``NEED`` = 9 of 10).
    """
    if holds >= 0.9 * n:
        return "reproduced"
    return "not reproduced" if holds <= 0.1 * n else "mixed"


def usv_axis_faster(figs: dict[str, dict], agent: str, axis: str) -> bool:
    """DRPSC's ``agent`` ``axis`` settles before both comparators' in this start."""
    conv = {c: figs[c]["convergence_time_s"][agent][axis] for c in figs}
    return _settled(conv["drpsc"]) < min(_settled(conv[c]) for c in COMPARATORS)


def _median(values: list) -> float | None:
    """Median with ``None`` (never settled / not measured) ranked last; None if it lands there."""
    if not values:
        return None
    ranked = sorted(np.inf if v is None else float(v) for v in values)
    m = float(np.median(ranked))
    return None if not np.isfinite(m) else m


def _tree(per_start: list[dict], leaf) -> dict:
    """Map ``leaf(list of per-start values)`` over the nested dicts of ``per_start``."""
    first = per_start[0]
    if isinstance(first, dict):
        return {k: _tree([p[k] for p in per_start], leaf) for k in first}
    return leaf(per_start)


def summarize(per_controller: dict[str, list[dict]]) -> dict[str, Any]:
    """Median tables, ``spread`` trees and claim rates from per-start figures.

    Args:
        per_controller: ``{controller: [measure_start(...) per start]}``, the same starts
            in the same order for every controller.

    """
    result: dict[str, Any] = {"spread": {}, "claims": {}, "usv_axis_faster": {}}
    for fig in FIGURES:
        result[fig] = {c: _tree([p[fig] for p in runs], _median)
                       for c, runs in per_controller.items()}
        result["spread"][fig] = {c: _tree([p[fig] for p in runs], spread)
                                 for c, runs in per_controller.items()}
    n = len(next(iter(per_controller.values())))
    paired = [{c: runs[k] for c, runs in per_controller.items()} for k in range(n)]
    for name, statement in CLAIMS.items():
        result["claims"][name] = {"statement": statement,
                                  **rate([claim_holds(f, name) for f in paired])}
    # the measured reason of the SD and RMSE claims: per start, the USV cells where FTSMC
    # (resp. SMC) is below DRPSC, out of the USV cells
    result["usv_cells_comparator_lower"] = {
        fig: {c: spread([cells_below(f, fig, than=("drpsc",), vehicles="usv", subject=c)[0]
                         for f in paired])
              for c in COMPARATORS}
        for fig in ("control_sd", "rmse_normal")}
    result["usv_cells"] = {fig: cells_below(paired[0], fig, vehicles="usv")[1]
                           for fig in ("control_sd", "rmse_normal")}
    for agent, axes in paired[0]["drpsc"]["convergence_time_s"].items():
        if agent.startswith("auv"):
            continue
        result["usv_axis_faster"][agent] = {
            x: rate([usv_axis_faster(f, agent, x) for f in paired]) for x in axes}
    return result


def reproduce(quick: bool = False, plots_dir: str | None = None, seed: int = 0,
              steps: int | None = None, workers: int | None = None,
              starts: PerturbedStarts | None = None) -> dict:
    """Run the comparison over perturbed starts; returns the JSON-able result dict.

    Keys: see the module docstring; plus ``steps``, ``dt``, ``seed`` (first seed) and
    ``starts`` (``n``, ``jitter``, ``seeds``).

    Args:
        quick: Shortened runs (``QUICK_STEPS`` samples, ``QUICK_STARTS`` starts) for tests.
        plots_dir: If given, error plots of the first start are written there.
        seed: First episode seed of the default start set.
        steps: Samples per run (default ``FULL_STEPS`` = 350 s, or ``QUICK_STEPS``).
        workers: Process-pool size (default: one process per controller if more than one
            CPU, else 1).
        starts: The perturbed starts (default: ``PerturbedStarts(first_seed=seed)``, with
            ``quick`` ``QUICK_STARTS`` of them). Every controller runs from the same starts.

    """
    if starts is None:
        starts = PerturbedStarts(n=QUICK_STARTS if quick else PerturbedStarts().n,
                                 first_seed=seed)
    steps = steps or (QUICK_STEPS if quick else FULL_STEPS)
    if workers is None:
        workers = len(CONTROLLERS) if (os.cpu_count() or 1) > 1 else 1
    vectorize = starts.n * len(LEVELS) * steps >= VMAP_FROM
    jobs = [dict(controller=c, steps=steps, starts=starts, vectorize=vectorize)
            for c in CONTROLLERS]
    if workers > 1:
        with ProcessPoolExecutor(min(workers, len(CONTROLLERS))) as pool:
            out = [f.result() for f in [pool.submit(run_starts, **job) for job in jobs]]
    else:
        out = [run_starts(**job) for job in jobs]
    result = summarize({c: o["figures"] for c, o in zip(CONTROLLERS, out)})
    result["steps"], result["dt"], result["seed"] = steps, out[0]["info"]["dt"], \
        starts.first_seed
    result["starts"] = {"n": starts.n, "jitter": starts.jitter, "seeds": list(starts.seeds)}
    if plots_dir:
        _plot({c: o["first_errors"] for c, o in zip(CONTROLLERS, out)},
              out[0]["info"]["dt"], plots_dir)
    return result


def _plot(errors: dict, dt: float, plots_dir: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(plots_dir, exist_ok=True)
    fig, axes = plt.subplots(2, 3, figsize=(12, 6), sharex=True)
    for c in CONTROLLERS:
        e = errors[c]
        t = np.arange(e.shape[0]) * dt
        for j in range(3):
            axes[0, j].plot(t, e[:, 1, j], label=c)
            axes[1, j].plot(t, e[:, 0, j], label=c)
    axes[0, 0].set_title("USV 2: x, y, ψ error (first start)")
    axes[1, 0].set_title("AUV: ρ, θ_L, φ_L")
    axes[0, 0].legend()
    fig.savefig(os.path.join(plots_dir, "drpsc_errors.png"), dpi=100)
    plt.close(fig)


def format_report(result: dict) -> str:
    """Tables 4 and 5 analogues as text: median [min–max] over the starts, claim rates."""
    sp = result["spread"]
    st = result.get("starts", {})
    cell = lambda e, f=".3g": format_spread(e, f)  # noqa: E731
    lines = [f"DRPSC reproduction: {result['steps']} samples at dt = {result['dt']} s, "
             f"{st.get('n', 1)} perturbed starts (seeds {st.get('seeds')}, jitter "
             f"{st.get('jitter')} m); median [min–max] over the starts", ""]
    agents = list(sp["convergence_time_s"]["drpsc"])
    for fig, title in (("convergence_time_s", "Convergence time [s] (never: did not settle)"),
                       ("rmse_normal", "RMSE, paper's disturbance [m or rad]"),
                       ("rmse_growth", "RMSE growth x1 -> x5 [m or rad]")):
        lines += [f"Table 4 analogue: {title}",
                  f"{'agent':8}{'axis':9}" + "".join(f"{c.upper():>30}" for c in CONTROLLERS)]
        for agent in agents:
            for axis in sp[fig]["drpsc"][agent]:
                lines.append(f"{agent:8}{axis:9}" + "".join(
                    f"{cell(sp[fig][c][agent][axis]):>30}" for c in CONTROLLERS))
        lines.append("")
    for fig, title, f in (("control_sd", "SD of the applied control [N or N·m]", ".3g"),
                          ("transmission_pct", "Table 5 analogue: transmissions [% of samples]",
                           ".3g"),
                          ("min_inter_event_s", "Minimum inter-event time [s]", ".3g")):
        lines += [title, f"{'agent':8}{'channel':9}"
                  + "".join(f"{c.upper():>30}" for c in CONTROLLERS)]
        for agent in agents:
            for ch in sp[fig]["drpsc"][agent]:
                lines.append(f"{agent:8}{ch:9}" + "".join(
                    f"{cell(sp[fig][c][agent][ch], f):>30}" for c in CONTROLLERS))
        lines.append("")
    if sp["ptso_error_ratio_at_t_ob"]["drpsc"]:
        lines.append("PTSO ‖χ̃(T_ob)‖ / ‖χ̃(0)‖ (DRPSC runs): " + ", ".join(
            f"{a} {cell(e)}" for a, e in sp["ptso_error_ratio_at_t_ob"]["drpsc"].items()))
    if "tau_u_steady_pct" in sp:
        lines.append(f"AUV tau_u after {STEADY_FROM_S:.0f} s [% of samples]: transmitted | "
                     "lower bound to cancel f_u, (TV(f_u) - 2 theta P)/(theta + delta) | "
                     "naive TV(f_u)/theta, theta = xi1 max|tau_E| + xi2: " + ", ".join(
                         f"{c} {cell(e['measured'])} | {cell(e['needed'])} | "
                         f"{cell(e['naive'])}"
                         for c in CONTROLLERS
                         for e in sp["tau_u_steady_pct"][c].values()))
    lines += ["", "Claims (starts in which each holds; status: reproduced >= 9/10, not "
              "reproduced <= 1/10, else mixed):"]
    for name, c in result["claims"].items():
        lines.append(f"  {c['holds']:>2}/{c['n']}  {claim_status(c['holds'], c['n']):<14}  "
                     f"{name}: {c['statement']}")
    lines.append("  DRPSC settles before FTSMC and SMC, per USV axis: " + ", ".join(
        f"{a} {x} {r['holds']}/{r['n']}" for a, axes in result["usv_axis_faster"].items()
        for x, r in axes.items()))
    lower = result.get("usv_cells_comparator_lower")
    if lower:
        lines += ["", "Measured reasons (per start, median [min–max]):"]
        for fig, what in (("control_sd", "control SD"), ("rmse_normal", "RMSE at x1")):
            total = result["usv_cells"][fig]
            d, worst = sp[fig]["drpsc"], None
            for a in d:
                for x in d[a]:
                    if a.startswith("auv") or d[a][x]["median"] is None:
                        continue
                    other = min(sp[fig][c][a][x]["median"] for c in COMPARATORS)
                    if other and (worst is None or d[a][x]["median"] / other > worst[0]):
                        worst = (d[a][x]["median"] / other, a, x)
            lines.append(f"  {what}: USV cells where the comparator is below DRPSC, of {total}: "
                         + ", ".join(f"{c.upper()} {cell(lower[fig][c])}" for c in COMPARATORS)
                         + ("" if worst is None else
                            f"; largest DRPSC/comparator ratio {worst[0]:.3g} at {worst[1]} "
                            f"{worst[2]} (DRPSC {cell(d[worst[1]][worst[2]])}, " + ", ".join(
                                f"{c.upper()} {cell(sp[fig][c][worst[1]][worst[2]])}"
                                for c in COMPARATORS) + ")"))
        auv = [a for a in sp["rmse_growth"]["drpsc"] if a.startswith("auv")]
        for a in auv:
            lines.append(f"  AUV rho RMSE growth x1 -> x5 [m], {a}: " + ", ".join(
                f"{c.upper()} {cell(sp['rmse_growth'][c][a]['rho'])}" for c in CONTROLLERS))
    return "\n".join(lines)


ABLATION = (("drpsc", "memory", True, True), ("drpsc", "memory", True, False),
            ("drpsc", "relative", True, True), ("drpsc", "memory", False, True),
            ("drpsc", "relative", False, True), ("ftsmc", "relative", False, True),
            ("ftsmc", "relative", True, True), ("ftsmc", "memory", False, True),
            ("smc", "relative", False, True), ("smc", "relative", True, True),
            ("smc", "memory", False, True))
"""(law, trigger, eq. 46 shaping, eq. 46 Θ offsets) combinations of the transmission ablation."""

def trigger_ablation(steps: int = 5000, seed: int = 0, scale: float = 1.0,
                     continuous: bool = False, variants: tuple = ABLATION,
                     gains: dict | None = None, pitch_yaw: bool = False) -> list[dict[str, Any]]:
    """Transmission % per channel for each (law, trigger, shaping, Θ) of ``variants``.

    Per row: the AUV's channels and the USVs' mean per channel over the whole run
    (``auv_pct``, ``usv_mean_pct``, from the trigger counters) and after ``STEADY_FROM_S``
    (``*_steady_pct``: samples at which the held command changed).

    Args:
        steps: Samples per run.
        seed: Episode seed.
        scale: Disturbance factor (0 switches the disturbances off).
        continuous: Set ξ₁ = ξ₂ = 0 (every sample transmits, a continuous loop) and also
            report the median per-sample change of τ̄ after ``STEADY_FROM_S`` divided by the
            median §5.1 threshold ξ₁|τ̄| + ξ₂ (``*_change_over_threshold``): below 1 the
            command itself moves less than the threshold per sample.
        variants: (law, trigger, shaped, Θ offsets) rows to run (default ``ABLATION``).
        gains: ``GroupGains`` overrides applied to every row, both vehicle types (e.g.
            ``{"upsilon": 0.3}``; sensitivity only).
        pitch_yaw: Apply the AUV surge disturbance to pitch and yaw as well (the literal
            reading of §5.1's f_ƛ,A, see ``make_scenario_env``).

    """
    env = make_scenario_env(1.0, steps, pitch_yaw=pitch_yaw)
    start = int(round(STEADY_FROM_S / env.spec_core.dt))
    rows = []
    for law, trigger, shaped, theta in variants:
        team = team_controller(env.spec_core, law, trigger, shaped, theta_terms=theta,
                               gains=gains)
        xi1 = np.concatenate([g.trigger.xi1 for g in team.groups])
        xi2 = np.concatenate([g.trigger.xi2 for g in team.groups])
        if continuous:
            for g in team.groups:
                g.trigger.xi1[:], g.trigger.xi2[:] = 0.0, 0.0
        (_, ctrl), trace = simulate(env.spec_core, team, steps, scale=scale, seed=seed)
        auv = [i for g in team.groups if g.auv
               for i in range(g.spec.start, g.spec.start + g.spec.count)]
        pct = 100.0 * np.concatenate([np.asarray(t.count) for t in ctrl.trigger]) / steps
        change = np.abs(np.diff(trace.commands[start:], axis=0))
        steady = 100.0 * (change > 0).mean(axis=0)
        usv = [i for i in range(pct.shape[0]) if i not in auv]
        row = {"law": law, "trigger": trigger, "shaped": shaped, "theta": theta,
               "auv_pct": pct[auv].mean(axis=0).tolist(),
               "usv_mean_pct": pct[usv].mean(axis=0).tolist(),
               "auv_steady_pct": steady[auv].mean(axis=0).tolist(),
               "usv_mean_steady_pct": steady[usv].mean(axis=0).tolist()}
        if continuous:
            thr = xi1 * np.abs(trace.commands[start:-1]) + xi2
            ratio = np.median(change, axis=0) / np.median(thr, axis=0)
            row["auv_change_over_threshold"] = ratio[auv].mean(axis=0).tolist()
            row["usv_change_over_threshold"] = ratio[usv].mean(axis=0).tolist()
        rows.append(row)
    return rows


def disturbance_variation_events(steps: int = 35_000, scale: float = 1.0,
                                 held: dict[str, np.ndarray] | None = None) -> dict[str, Any]:
    """Transmissions needed only to follow the disturbance on each actuated channel.

    Between two events |τ̄ − τ_E| < ξ₁|τ_E| + ξ₂ ≤ θ = ξ₁ max|τ_E| + ξ₂, so a command that
    cancels a disturbance f(t) needs at least (TV(f) − 2θP)/(θ + δ) events
    (:func:`events_lower_bound`; TV(f) = Σ_k |f(t_{k+1}) − f(t_k)| over the run, P its
    monotone pieces, δ its largest one-sample change). Returned per group and channel:
    ``total_variation`` [N, N·m], ``lower_bound_pct`` (that bound as % of ``steps``),
    ``events_pct`` (the naive TV(f)/θ as % of ``steps``, an estimate, not a bound),
    ``turning_points`` and ``max_step_change``, for ``held`` = max |τ_E| per channel (default
    0: θ = ξ₂).
    """
    env = make_scenario_env(scale, steps)
    t = np.arange(steps + 1) * env.spec_core.dt
    out: dict[str, Any] = {}
    for group in env.spec_core.groups:
        auv = group.model.kind == "underactuated_auv"
        f = np.asarray(group.disturbance.value(t, np))[:, [0, 3, 4] if auv else [0, 1, 2]]
        g = AUV_GAINS if auv else USV_GAINS
        mag = np.zeros(3) if held is None else np.asarray(held[group.model.name], float)
        xi1 = np.broadcast_to(np.asarray(g.xi1, float), (3,))
        xi2 = np.broadcast_to(np.asarray(g.xi2, float), (3,))
        bounds = [events_lower_bound(f[:, j], xi1[j], mag[j], xi2[j]) for j in range(3)]
        out[group.model.name] = {
            "channels": list(group.model.input_names),
            "total_variation": [b["total_variation"] for b in bounds],
            "events_pct": [100.0 * b["naive"] / steps for b in bounds],
            "lower_bound_pct": [100.0 * b["events"] / steps for b in bounds],
            "turning_points": [b["turning_points"] for b in bounds],
            "max_step_change": [b["max_step_change"] for b in bounds]}
    return out


SURGE_UPSILONS = (0.1, 0.3, 0.5, 1.0, 2.0)
"""Υ on the AUV's surge channel only (§5.1: Υ = 0.1 on every channel) for the sweep."""
PAPER_AUV_POINT = (7.00, 0.2255)
"""[DRPSC]'s AUV: τ_u transmissions [% of samples] (Table 5: 2,449 events) and ρ RMSE [m]
(Table 4), the point the surge sweep is plotted against."""


def surge_team(spec: Any, upsilon_u: float):
    """DRPSC's ``TeamController`` with Υ = ``upsilon_u`` on the AUV's surge channel only.

    The AUV's reaching law (eq. 45) gets Υ = (Υ_u, Υ, Υ) per LOS channel (ρ, θ_L, φ_L, which
    the decoupled map assigns to τ_u, τ_q, τ_r); every other gain, the USVs and the
    triggers stay at §5.1. The PTADS (eq. 38) is left as it is: it only acts while the
    command saturates (χ_c decays to 0 once Δτ = 0), so it does not reject f_u.
    """
    team = team_for(spec, "drpsc")
    for grp in team.groups:
        if grp.auv:
            upsilon = np.array([upsilon_u, grp.gains.upsilon, grp.gains.upsilon], float)
            grp.gains = dataclasses.replace(grp.gains, upsilon=upsilon)
            grp.law = make_law("drpsc", grp.gains, coupled=False, eta=0.05)
    return team


def surge_rejection_sweep(upsilons: tuple = SURGE_UPSILONS, steps: int = FULL_STEPS,
                          starts: PerturbedStarts | None = None,
                          plots_dir: str | None = None) -> dict[str, Any]:
    """AUV τ_u transmissions against ρ RMSE as the surge disturbance rejection is lowered.

    For each Υ_u of ``upsilons`` (:func:`surge_team`) DRPSC runs from every start of
    ``starts`` (default 5 starts from seed 0) at the paper's disturbance (×1) for ``steps``
    samples. Per Υ_u: ``tau_u_pct`` (AUV τ_u transmissions, % of samples), ``rho_rmse``
    (whole-run ρ RMSE [m]), ``rho_rmse_after_20s`` and ``rho_max_after_20s`` [m], each a
    ``spread`` over the starts, and ``bound_pct``: the closed-form events a command
    cancelling f_u would need after 20 s (:func:`events_lower_bound`, this run's max|τ_E|).
    With ``plots_dir`` it writes ``drpsc_surge_sweep.png`` (τ_u % against ρ RMSE, the
    medians with their ranges, and ``PAPER_AUV_POINT``).
    """
    starts = starts or PerturbedStarts(n=5)
    env = make_scenario_env(1.0, steps, jitter=starts.jitter)
    spec = env.spec_core
    auv = next(g for g in spec.groups if g.model.kind == "underactuated_auv")
    dt = spec.dt
    t = np.arange(steps + 1) * dt
    f_u = np.asarray(auv.disturbance.value(t, np))[:, 0]
    w0 = int(round(STEADY_FROM_S / dt))
    xi1 = float(np.asarray(AUV_GAINS.xi1).ravel()[0])
    xi2 = float(np.asarray(AUV_GAINS.xi2).ravel()[0])
    rows = []
    for ups in upsilons:
        team = surge_team(spec, ups)
        grp = next(g for g in team.groups if g.auv)
        batch = [Start(s) for s in starts.seeds]
        (_, ctrl), trace = simulate_batch(team, spec, batch, steps,
                                          vectorize=starts.n * steps >= VMAP_FROM)
        i = grp.spec.start
        k = team.groups.index(grp)
        count = np.asarray(ctrl.trigger[k].count)[:, i - grp.spec.start, 0]
        rho = np.asarray(trace.errors)[:, :, i, 0]
        held = np.abs(np.asarray(trace.commands)[:, w0:, i, 0]).max(axis=1)
        bound = [100.0 * events_lower_bound(f_u[w0 + 1:], xi1, h, xi2)["events"]
                 / max(steps - w0 - 1, 1) for h in held]
        rows.append({
            "upsilon_u": float(ups),
            "tau_u_pct": spread(100.0 * count / steps),
            "rho_rmse": spread(np.sqrt(np.mean(rho ** 2, axis=1))),
            "rho_rmse_after_20s": spread(np.sqrt(np.mean(rho[:, w0:] ** 2, axis=1))),
            "rho_max_after_20s": spread(np.abs(rho[:, w0:]).max(axis=1)),
            "bound_pct": spread(bound)})
    out = {"steps": steps, "dt": dt, "starts": {"n": starts.n, "jitter": starts.jitter,
                                               "seeds": list(starts.seeds)},
           "paper": {"tau_u_pct": PAPER_AUV_POINT[0], "rho_rmse": PAPER_AUV_POINT[1]},
           "rows": rows}
    if plots_dir:
        _plot_surge_sweep(out, plots_dir)
    return out


def _plot_surge_sweep(sweep: dict, plots_dir: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(plots_dir, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 4))
    x = [r["rho_rmse"]["median"] for r in sweep["rows"]]
    y = [r["tau_u_pct"]["median"] for r in sweep["rows"]]
    xerr = [[m - r["rho_rmse"]["min"] for m, r in zip(x, sweep["rows"])],
            [r["rho_rmse"]["max"] - m for m, r in zip(x, sweep["rows"])]]
    yerr = [[m - r["tau_u_pct"]["min"] for m, r in zip(y, sweep["rows"])],
            [r["tau_u_pct"]["max"] - m for m, r in zip(y, sweep["rows"])]]
    ax.errorbar(x, y, xerr=xerr, yerr=yerr, fmt="o-", label="DRPSC, Υ on surge only")
    for j, (xi, yi, r) in enumerate(zip(x, y, sweep["rows"])):
        ax.annotate(f"Υ_u = {r['upsilon_u']:g}", (xi, yi), textcoords="axes fraction",
                    xytext=(0.3, 0.7 - 0.08 * j), fontsize=8,
                    arrowprops={"arrowstyle": "-", "lw": 0.5, "color": "0.5"})
    ax.plot([sweep["paper"]["rho_rmse"]], [sweep["paper"]["tau_u_pct"]], "r*", ms=12,
            label="[DRPSC] Tables 4-5")
    ax.set_xlabel("AUV ρ RMSE, whole run [m]")
    ax.set_ylabel("AUV τ_u transmissions [% of samples]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(plots_dir, "drpsc_surge_sweep.png"), dpi=110)
    plt.close(fig)


def format_surge_sweep(sweep: dict) -> str:
    """The sweep as a text table (median [min–max] over the starts)."""
    st = sweep["starts"]
    lines = [f"AUV surge disturbance rejection sweep: DRPSC, Υ on the surge channel only, "
             f"{sweep['steps']} samples, {st['n']} starts (seeds {st['seeds']}); paper: "
             f"tau_u {sweep['paper']['tau_u_pct']:g} %, rho RMSE {sweep['paper']['rho_rmse']} m",
             f"{'Y_u':>5}{'tau_u [%]':>24}{'rho RMSE [m]':>28}{'rho RMSE t>20s [m]':>30}"
             f"{'max rho t>20s [m]':>30}{'bound t>20s [%]':>24}"]
    for r in sweep["rows"]:
        lines.append(f"{r['upsilon_u']:>5g}{format_spread(r['tau_u_pct']):>24}"
                     f"{format_spread(r['rho_rmse'], '.4f'):>28}"
                     f"{format_spread(r['rho_rmse_after_20s'], '.4f'):>30}"
                     f"{format_spread(r['rho_max_after_20s'], '.4f'):>30}"
                     f"{format_spread(r['bound_pct']):>24}")
    return "\n".join(lines)


def _main() -> None:
    """``python -m auv_marl.evaluation.reproduce_drpsc``: the ablation tables of the docs."""
    import argparse

    parser = argparse.ArgumentParser(description=_main.__doc__)
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--scale", type=float, default=1.0, help="disturbance factor")
    parser.add_argument("--upsilon", type=float, help="override Υ (every law, both types)")
    parser.add_argument("--continuous", action="store_true",
                        help="ξ₁ = ξ₂ = 0; print per-sample change / §5.1 threshold")
    parser.add_argument("--pitch-yaw", action="store_true",
                        help="AUV disturbance also on q and r (literal f_ƛ,A of §5.1)")
    parser.add_argument("--surge-sweep", action="store_true",
                        help="the AUV surge rejection sweep (Υ on u only) instead")
    parser.add_argument("--starts", type=int, default=5, help="starts of the surge sweep")
    parser.add_argument("--plots", help="folder for the surge sweep's plot")
    args = parser.parse_args()
    if args.surge_sweep:
        print(format_surge_sweep(surge_rejection_sweep(
            steps=args.steps, starts=PerturbedStarts(n=args.starts), plots_dir=args.plots)))
        return
    gains = {"upsilon": args.upsilon} if args.upsilon is not None else None
    print(f"{args.steps} samples, disturbance x{args.scale}"
          f"{' (AUV also on q, r)' if args.pitch_yaw else ''}, gains {gains or 'of §5.1'}; "
          f"whole run | after {STEADY_FROM_S:.0f} s")
    keys = ("auv_pct", "usv_mean_pct", "auv_steady_pct", "usv_mean_steady_pct")
    if args.continuous:
        keys = ("auv_change_over_threshold", "usv_change_over_threshold")
    print(f"{'law':6}{'trigger':10}{'shaped':8}{'theta':7}" + "".join(f"{k:>28}" for k in keys))
    for r in trigger_ablation(args.steps, scale=args.scale, continuous=args.continuous,
                              gains=gains, pitch_yaw=args.pitch_yaw):
        cells = [" / ".join(f"{v:.3g}" for v in r[k]) for k in keys]
        print(f"{r['law']:6}{r['trigger']:10}{r['shaped']!s:8}{r['theta']!s:7}"
              + "".join(f"{c:>28}" for c in cells))


if __name__ == "__main__":
    _main()
