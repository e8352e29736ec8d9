"""Reproduction of PT-ADRC (Yao et al., JMSE 2025, 13, 1607, Figs. 6–10) over perturbed starts.

Runs ``pt_adrc``, ``adrc`` and ``fixed_time`` on ``pt_adrc_spiral_dive`` (4 WL-2 AUVs, spiral
dive, rotating offsets, the paper's disturbance, ±200 saturation, dt = 0.01 s) and a T_c sweep
(3, 6, 12 s) of ``pt_adrc``, once with the Table 4 FxTD (``t_c_sweep``) and once with the
FxTD time-scaled by ``FAST_TD_SCALE`` (``t_c_sweep_fast_td``; the policies' default TD, used
in the comparison), each from every start of a
``PerturbedStarts`` set (the loop is saturated at first and amplifies any difference of the
start, down to the last floating-point bit; a figure of one trajectory is not a result).
Per run it measures (evaluation only reads the true plant):

- ``settling_time_s``: time after which the formation error norm max_i ‖x_{i,1} − p_0‖ stays
  < 0.01 m to the end of the run, where x_{i,1} = η̄_i − δ_i is the *virtual point* minus the
  offset (the controlled output of the paper; the centre of mass trails it by ℓ);
- ``rmse_after_tp``, ``max_error_after_tp``: RMS and maximum of that error over agents and
  t ≥ T_p (T_p = √2 T_c = 6√2 s);
- ``max_abs_tau``, ``saturated_fraction`` (agent-steps with a component at ±200; also before
  and after T_p), ``tau_std_after_tp`` (largest standard deviation of an input component
  after T_p: Fig. 9's "inputs constant after T_p") and ``tau_std_after_tp_fraction`` (the
  same, each component's std divided by its limit; claim :func:`inputs_constant`);
- ``eso_error_at_tp``: max_i ‖F̂_i − F_i‖ at T_p, F_i = ν̄̇ − M̄⁻¹τ̄ computed from the true
  plant (and ``eso_error_peak``, its maximum over the run, for scale);
- ``constraint_violations``: agent-steps with x_{i,1} outside the time-varying bounds.

:func:`reproduce` reports each figure as median [min–max] over the starts and each claim
(:func:`settles_within`, :func:`error_below_after_tp`, :func:`constraints_kept`,
:func:`eso_converged`, :func:`inputs_constant`, the paired RMSE comparison, the sweep's
T_p < 2 T_c) as the number of starts in which it holds; the report prints Fig. 9's claim
with a status (:func:`claim_status`).

All runs of a reproduction (the three controllers and every sweep case, from every start)
are one compiled closed loop, :func:`run_cases`: ``jax.jit(jax.vmap(rollout.scan_from))`` in
float64 of the policies' pure controller (``baselines.pure.PTADRCController``; the runs
differ in the gains that the variant, T_c and the TD set, traced), each from the numpy env's
``reset(seed)``. As in the Policy, τ passes through its float32 action, and a failure of its
checks (``controller.raise_failures``) ends the run there.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any, NamedTuple

import numpy as np

from auv_marl import functional
from auv_marl.baselines.pt_adrc import controller as pt_adrc_controller
from auv_marl.baselines.pt_adrc.observers import TD_MAX_SUBSTEPS, TDGains
from auv_marl.baselines.pt_adrc.policy import DEFAULT_TD_SCALE, PTADRCFamily
from auv_marl.baselines.pt_adrc.utabf import SinusoidalBounds
from auv_marl.baselines.pt_adrc.virtual_point import virtual_point
from auv_marl.baselines.pure import PTADRCController
from auv_marl.evaluation.spread import PerturbedStarts, format_spread, rate, spread
from auv_marl.rollout import scan_from

SCENARIO = "pt_adrc_spiral_dive"
CONTROLLERS = ("pt_adrc", "adrc", "fixed_time")
SWEEP = (3.0, 6.0, 12.0)
# The sweep is run twice: with the printed Table 4 FxTD, and with the FxTD on a clock 4x faster
# (TDGains.time_scaled; the policies' default, policy.DEFAULT_TD_SCALE): Remark 5 asks
# T_td < T_p, and the Table 4 TD is too slow for the loop (docs/baselines/pt_adrc.md).
FAST_TD_SCALE = DEFAULT_TD_SCALE
THRESHOLD = 0.01
COMPARISON_STEPS = 2000  # 20 s: T_p = 8.49 s plus the after-T_p window of the RMSE
SWEEP_MARGIN_S = 6.0  # sweep horizon 2 T_c + 6 s (the error must stay settled)
CLAIM_FRACTION = 0.9  # a claim "holds" when it holds in >= 9 of 10 starts
DEFAULT_ELL = 2.0  # ℓ of the PT-ADRC policies (docs/baselines/pt_adrc.md)


class _Checked(NamedTuple):
    """Policy state of :class:`_PolicyLoop`: the controller's and its last step's checks."""

    controller: Any  # pt_adrc.controller.ControllerState
    ready: Any  # (N,) bool: Diagnostics.ready of the last step (the Policy reports F̂ there)
    failure: Any  # () int: what the Policy raised at the last step (0 none, 1 UTABF, 2 FxTD)


@dataclasses.dataclass(frozen=True)
class _PolicyLoop(PTADRCController):
    """The pure PT-ADRC controller on a given ``TeamConfig`` (gains may be traced).

    As the Policy runs it: τ through the Policy's float32 actions, its failure checks kept.
    """

    cfg: Any = None

    def config(self, spec: Any) -> Any:
        """The given TeamConfig."""
        return self.cfg

    def init(self, spec: Any, state: Any, xp: Any) -> _Checked:
        """No follower started, no check failed."""
        n = spec.n_followers
        return _Checked(pt_adrc_controller.initial_state(n, xp), xp.zeros(n, dtype=bool),
                        xp.asarray(0))

    def act(self, spec: Any, state: Any, policy_state: _Checked, key: Any, xp: Any) -> tuple:
        """``PTADRCController.act``, keeping ``Diagnostics.ready`` and the failure code."""
        cfg = self.cfg
        tau, new, diag = pt_adrc_controller.step(cfg, policy_state.controller,
                                                 self.onboard(spec, state, xp), xp)
        # controller.raise_failures, for its first failed follower
        failed = diag.ready & ~(diag.inside & diag.td_finite
                                & (diag.td_substeps <= TD_MAX_SUBSTEPS))
        failure = xp.where(xp.any(failed), xp.where(diag.inside[xp.argmax(failed)], 2, 1), 0)
        limit = xp.asarray(cfg.limit)
        tau = (tau / limit).astype(xp.float32).astype(tau.dtype) * limit  # float32 actions
        controls = tuple(tau[g.start:g.start + g.count] for g in spec.groups)
        return controls, xp.ones(spec.n_followers, dtype=bool), _Checked(new, diag.ready, failure)


def _numbers(cfg: Any) -> list[float]:
    """The TeamConfig numbers that the variant, T_c and the TD set (traced per run)."""
    g, td = cfg.gains, cfg.td
    return [g.k_virtual, g.k_command, g.kappa1, g.kappa3, cfg.ads_gain,
            td.lam1, td.lam2, td.lam3, td.lam4]


def _with_numbers(cfg: Any, v: Any) -> Any:
    replace = dataclasses.replace
    return replace(cfg, ads_gain=v[4],
                   gains=replace(cfg.gains, k_virtual=v[0], k_command=v[1], kappa1=v[2],
                                 kappa3=v[3]),
                   td=replace(cfg.td, lam1=v[5], lam2=v[6], lam3=v[7], lam4=v[8]))


def _compiled(spec: Any, make: Any, numbers: np.ndarray, states: list, n_steps: int,
              ell: float) -> dict[str, np.ndarray]:
    """Every run in one ``jax.jit(jax.vmap(rollout.scan_from))``, float64.

    Run r starts from the numpy episode ``states[r]`` with the controller ``make(numbers[r])``;
    returns per run and step the virtual-point output x_{i,1}, its error, τ, ‖F̂ − F‖ (NaN
    where the Policy reports no F̂), the CG error, ``finite`` and the failure code.
    """
    jax, jnp = functional.jax_namespace()
    group = spec.groups[0]
    p = group.params_nominal
    inv_m = 1.0 / np.array([p.m11, p.m55, p.m66])

    def record(state, policy_state, obs, reward, info):
        s = state.core
        x1 = (virtual_point(s.groups[0], ell, jnp)
              - spec.formation.offsets(s.step * spec.dt, 0.0, jnp))
        checked = isinstance(policy_state, _Checked)
        return {"x": s.groups[0], "tau": s.applied[0], "current": s.current, "x1": x1,
                "error": jnp.linalg.norm(x1 - s.leader[:3], axis=1),
                "cg_error": jnp.max(info.terms.formation_error), "finite": info.finite,
                "f_hat": policy_state.controller.eso.f_hat if checked else jnp.zeros_like(x1),
                "ready": jnp.all(policy_state.ready) if checked else jnp.asarray(False),
                "failure": policy_state.failure if checked else jnp.asarray(0)}

    def true_lumped(x, tau, t, current, params):
        """(n, 3) F = ν̄̇ − M̄⁻¹τ̄ of the true plant at (x, τ, t) (evaluation only)."""
        dist = jnp.broadcast_to(group.disturbance.value(t, jnp), (group.count, 5))
        current = jnp.broadcast_to(current, (group.count, 3))
        nu_dot = group.model.derivative(x, tau, dist, current, params, jnp)[:, 5:]
        return nu_dot[:, [0, 3, 4]] - inv_m * tau

    def one(v, state):
        controller = make(v)
        _, _, out, _ = scan_from(spec, controller, state, controller.init(spec, state, jnp),
                                 jax.random.PRNGKey(0), n_steps, record)
        before = jnp.concatenate([state.core.groups[0][None], out.pop("x")[:-1]])
        f_true = jax.vmap(true_lumped, (0, 0, 0, 0, None))(
            before, out["tau"], jnp.arange(n_steps) * spec.dt, out.pop("current"),
            functional.episode_params(spec, state)[0])
        eso = jnp.max(jnp.linalg.norm(out.pop("f_hat") - f_true, axis=-1), axis=-1)
        out["eso"] = jnp.where(out.pop("ready"), eso, jnp.nan)
        return out

    with jax.enable_x64(True):
        batch = jax.tree_util.tree_map(lambda *xs: jnp.asarray(np.stack(xs)), *states)
        core = batch.core._replace(step=batch.core.step.astype(jnp.int32),
                                   last_transmit=batch.core.last_transmit.astype(jnp.int32))
        out = jax.jit(jax.vmap(one))(jnp.asarray(numbers), batch._replace(core=core))
        return {k: np.asarray(v) for k, v in out.items()}


def _trace(out: dict, r: int, steps: int, bounds: Any, dt: float, limit: np.ndarray,
           t_c: float | None) -> dict[str, Any]:
    """The trace of run ``r``, up to a failure of the Policy's checks or a non-finite state."""
    failure_code, finite = out["failure"][r, :steps], out["finite"][r, :steps]
    bad = np.flatnonzero((failure_code > 0) | ~finite)
    end = int(bad[0]) if bad.size else steps
    failure = ""
    if bad.size and failure_code[end] == 1:
        raise ValueError(f"UTABF: an output is outside the bounds (step {end})")
    if bad.size:
        failure = ("FloatingPointError: FxTD: non-finite or diverging (step {})" if
                   failure_code[end] else "numerical failure: non-finite state (step {})"
                   ).format(end)
    t = np.arange(1, end + 1) * dt
    x1 = out["x1"][r, :end]
    return {"t": t, "error": out["error"][r, :end], "tau": out["tau"][r, :end],
            "violations": np.sum(np.any(bounds.violated(x1, t[:, None, None]), axis=2), axis=1),
            "eso": out["eso"][r, :end], "cg_error": out["cg_error"][r, :end],
            "limit": limit, "failure": failure, "t_c": t_c, "steps": steps}


def run_cases(cases: list, starts: PerturbedStarts,
              overrides: dict | None = None) -> list[list[dict[str, Any]]]:
    """Closed-loop runs of several cases from every start, in one compiled program.

    Args:
        cases: ``(controller, params, steps)`` each. ``controller``: ``pt_adrc``, ``adrc``
            or ``fixed_time`` (the pure controller of that Policy, with Policy parameters
            ``params``; the cases may differ in the variant, ``t_c`` and ``td`` only), or one
            case of any pure controller (``baselines.pure``, e.g. a negative control; it is
            measured with PT-ADRC's default ℓ and bounds).
        starts: The starts (episode seeds, initial-position jitter).
        overrides: Further scenario overrides (e.g. another ``comm`` graph, for
            diagnostics; None: the scenario as bundled).

    Returns:
        Per case, per start, the trace of the quantities of the module docstring:
        ``t``, ``error`` (steps, N), ``tau`` (steps, N, 3), ``violations``, ``eso``,
        ``cg_error`` per step, and ``limit``, ``failure``, ``t_c``, ``steps``.

    Each start is the numpy env's ``reset(seed)`` (``functional.reset`` with the seed's
    generator); the steps run in JAX float64, their noise (channel delay and loss draws; none
    in this scenario) from a JAX key, not from that generator.
    """
    n_max = max(steps for _, _, steps in cases)
    spec = functional.build(SCENARIO, **{"max_steps": n_max,
                                         "initial_position_jitter": starts.jitter,
                                         **(overrides or {})})
    states = [functional.reset(spec, np.random.default_rng(s))[0] for s in starts.seeds]
    names = spec.groups[0].agent_names
    if all(isinstance(c, str) for c, _, _ in cases):
        families = [PTADRCFamily(variant=c, **params) for c, params, _ in cases]
        cfgs = [family.team_config(spec) for family in families]
        if len({repr(_with_numbers(cfg, [0.0] * 9)) for cfg in cfgs}) > 1:
            raise ValueError("run_cases: the cases may differ in the variant, t_c and td only")
        for state in states:  # the Policy's reset
            families[0].check_start(cfgs[0], np.asarray(state.core.groups[0]), 0.0, names)
        ell, bounds, t_cs = families[0].ell, families[0].bounds, [f.t_c_used for f in families]
        make = lambda v: _PolicyLoop(cfg=_with_numbers(cfgs[0], v))  # noqa: E731
        numbers = np.array([_numbers(cfg) for cfg in cfgs])
    elif len(cases) == 1:
        ell, bounds, t_cs = DEFAULT_ELL, SinusoidalBounds(), [None]
        make = lambda v: cases[0][0]  # noqa: E731
        numbers = np.zeros((1, 1))
    else:
        raise ValueError("run_cases: several cases need the PT-ADRC controllers")
    n = len(states)
    out = _compiled(spec, make, np.repeat(numbers, n, axis=0), states * len(cases), n_max, ell)
    limit = np.asarray(spec.groups[0].input_limit)
    return [[_trace(out, k * n + j, steps, bounds, spec.dt, limit, t_cs[k]) for j in range(n)]
            for k, (_, _, steps) in enumerate(cases)]


def run_starts(controller: Any, steps: int, starts: PerturbedStarts,
               overrides: dict | None = None, **params: Any) -> list[dict[str, Any]]:
    """One controller from every start (:func:`run_cases` of one case): the traces."""
    return run_cases([(controller, params, steps)], starts, overrides)[0]


def run(policy_name: Any, steps: int, seed: int = 0, jitter: float = 0.0,
        overrides: dict | None = None, **params: Any) -> dict[str, Any]:
    """One start (episode ``seed``, jitter half-width ``jitter`` [m]): its trace."""
    return run_starts(policy_name, steps, PerturbedStarts(n=1, jitter=jitter, first_seed=seed),
                      overrides, **params)[0]


def settling_time(t: np.ndarray, error: np.ndarray, threshold: float = THRESHOLD) -> float | None:
    """First time after which max-over-agents ``error`` stays below ``threshold`` (None: never)."""
    worst = error.max(axis=1) if error.ndim == 2 else error
    above = np.flatnonzero(worst >= threshold)
    if above.size == 0:
        return 0.0
    if above[-1] == worst.size - 1:
        return None
    return float(t[above[-1] + 1])


def summarize(trace: dict[str, Any], t_p: float) -> dict[str, Any]:
    """Compute the per-controller metrics of the module docstring from one run's trace.

    A run that failed numerically (``trace["failure"]``) or ended before its horizon has no
    settling time (None); figures that need t ≥ T_p are None when the run ended before T_p.
    """
    t, err, tau = trace["t"], trace["error"], trace["tau"]
    limit = trace["limit"]
    complete = not trace["failure"] and t.size == trace.get("steps", t.size)
    after = t >= t_p - 1e-9
    saturated = np.any(np.abs(tau) >= limit - 1e-9, axis=2)
    eso = trace["eso"]
    reached_tp = t.size > 0 and t[-1] >= t_p
    eso_tp = float(eso[int(np.argmin(np.abs(t - t_p)))]) if reached_tp else math.nan
    measured = eso[np.isfinite(eso)]
    return {
        "settling_time_s": settling_time(t, err) if complete else None,
        "rmse_after_tp": float(np.sqrt(np.mean(err[after] ** 2))) if after.any() else None,
        "max_error_after_tp": float(err[after].max()) if after.any() else None,
        "final_error": float(err[-1].max()),
        "max_abs_tau": float(np.max(np.abs(tau))),
        "saturated_fraction": float(np.mean(saturated)),
        "saturated_fraction_after_tp": float(np.mean(saturated[after])) if after.any() else None,
        "saturated_fraction_before_tp": float(np.mean(saturated[~after])) if (~after).any()
        else None,
        "tau_std_after_tp": float(np.max(np.std(tau[after], axis=0))) if after.sum() > 1 else None,
        "tau_std_after_tp_fraction": float(np.max(np.std(tau[after], axis=0) / limit))
        if after.sum() > 1 else None,
        "eso_error_at_tp": eso_tp if math.isfinite(eso_tp) else None,
        "eso_error_peak": float(measured.max()) if measured.size else None,
        "constraint_violations": int(np.sum(trace["violations"])),
        "final_cg_error": float(trace["cg_error"][-1]),
        "numerical_failure": trace["failure"],
        "duration_s": float(t[-1]),
    }


# ---------------------------------------------------------------- claims (one start each)
ESO_CONVERGED_FRACTION = 0.05  # F̃(T_p) below 5 % of its peak over the run (Fig. 10, Remark 5)
# Fig. 9 ("the outputs of all actuators remain constant after T_p") is a visual statement on
# ±200 axes; read as: every input component's std after T_p below 5 % of its limit (10 N).
INPUT_CONSTANT_FRACTION = 0.05


def settles_within(summary: dict[str, Any], bound: float) -> bool:
    """The error stays below ``THRESHOLD`` from a time < ``bound`` to the end of the run."""
    settle = summary["settling_time_s"]
    return settle is not None and settle < bound


def error_below_after_tp(summary: dict[str, Any]) -> bool:
    """Fig. 6: max over agents and t ≥ T_p of the formation error < ``THRESHOLD``."""
    worst = summary["max_error_after_tp"]
    return worst is not None and worst < THRESHOLD and not summary["numerical_failure"]


def constraints_kept(summary: dict[str, Any]) -> bool:
    """Theorem 1 / Fig. 5: x_{i,1} inside the bounds at every step, and the target reached.

    (A vehicle that never moves also stays inside the tube; the claim must fail for it.)
    """
    return summary["constraint_violations"] == 0 and error_below_after_tp(summary)


def eso_converged(summary: dict[str, Any]) -> bool:
    """Fig. 10 / Remark 5: ‖F̃‖ at T_p below ``ESO_CONVERGED_FRACTION`` of its run peak."""
    at_tp, peak = summary["eso_error_at_tp"], summary["eso_error_peak"]
    return at_tp is not None and peak is not None and at_tp < ESO_CONVERGED_FRACTION * peak


def inputs_constant(summary: dict[str, Any]) -> bool:
    """Fig. 9: every input component's std after T_p < ``INPUT_CONSTANT_FRACTION`` of its limit."""
    fraction = summary["tau_std_after_tp_fraction"]
    return (fraction is not None and fraction < INPUT_CONSTANT_FRACTION
            and not summary["numerical_failure"])


def claim_status(holds: int, n: int) -> str:
    """A paper claim's status from its rate over the starts.

    Reproduced in ≥ ``CLAIM_FRACTION`` of them, not reproduced in ≤ 1 − ``CLAIM_FRACTION``,
    mixed otherwise.
    """
    if holds >= CLAIM_FRACTION * n:
        return "reproduced"
    return "not reproduced" if holds <= (1.0 - CLAIM_FRACTION) * n else "mixed"


HEADLINE_FIGURES = ("settling_time_s", "rmse_after_tp", "max_error_after_tp", "eso_error_at_tp",
                    "max_abs_tau", "saturated_fraction", "saturated_fraction_after_tp",
                    "tau_std_after_tp", "tau_std_after_tp_fraction", "constraint_violations")


def _starts(starts: Any, quick: bool, seed: int) -> Any:
    if starts is not None:
        return starts
    return PerturbedStarts(n=2, first_seed=seed) if quick else PerturbedStarts(first_seed=seed)


def sweep_steps(t_c: float, dt: float = 0.01) -> int:
    """Horizon of a sweep run: 2 T_c + ``SWEEP_MARGIN_S`` (the error must *stay* settled)."""
    return int(round((2.0 * t_c + SWEEP_MARGIN_S) / dt))


def reproduce(quick: bool = False, plots_dir: str | None = None, seed: int = 0,
              starts: PerturbedStarts | None = None) -> dict:
    """Run the comparison and the T_c sweep over perturbed starts; return the JSON-able result.

    Every run is repeated from each start of ``starts`` (episode seed s, followers' initial
    positions moved by a uniform draw of half-width ``starts.jitter``). Per controller and
    sweep case the result holds the median of each figure (top-level keys, as before),
    ``result["spread"][figure][case]`` = median/min/max over the starts, and
    ``result["rates"][claim][case]`` = in how many starts the claim holds
    (:func:`settles_within` T_p, :func:`error_below_after_tp`, :func:`constraints_kept`,
    :func:`eso_converged`; ``more_accurate_than_<comparator>``: pt_adrc's RMSE after T_p below
    the comparator's *from the same start*; ``settles_within_2Tc`` for the sweep).

    Args:
        quick: Shortened runs (2 s, for tests); the numbers are then not the paper's claims.
        plots_dir: If given, error and input plots of the first start are written there.
        seed: First episode seed when ``starts`` is None.
        starts: ``PerturbedStarts`` (None: 10 starts from ``seed``, 2 when ``quick``).

    """
    starts = _starts(starts, quick, seed)
    seeds = list(starts.seeds)
    steps = 200 if quick else COMPARISON_STEPS
    t_c = 6.0
    t_p = math.sqrt(2.0) * t_c
    sweeps = [(key, scale, tc, 200 if quick else sweep_steps(tc))
              for key, scale in (("t_c_sweep", 1.0), ("t_c_sweep_fast_td", FAST_TD_SCALE))
              for tc in SWEEP]

    def reused(scale: float, tc: float, n_steps: int) -> bool:
        """The comparison's pt_adrc run is this sweep case, only longer."""
        return scale == DEFAULT_TD_SCALE and tc == t_c and not quick and n_steps <= steps

    cases = [(name, {}, steps) for name in CONTROLLERS] + [
        ("pt_adrc", {"t_c": tc, "td": TDGains().time_scaled(scale)}, n_steps)
        for _, scale, tc, n_steps in sweeps if not reused(scale, tc, n_steps)]
    traces = iter(run_cases(cases, starts))
    comparison = {name: next(traces) for name in CONTROLLERS}
    per = {name: [summarize(tr, t_p) for tr in trs] for name, trs in comparison.items()}
    first_traces = {name: trs[0] for name, trs in comparison.items()}
    result: dict[str, Any] = {
        "scenario": SCENARIO, "quick": quick, "seed": seeds[0], "T_c": t_c, "T_p": t_p,
        "threshold": THRESHOLD, "steps": steps,
        "starts": {"n": starts.n, "jitter": starts.jitter, "seeds": seeds},
        "spread": {}, "rates": {},
    }
    for key in HEADLINE_FIGURES:
        result["spread"][key] = {name: spread([r[key] for r in per[name]]) for name in CONTROLLERS}
    result["controllers"] = {
        name: {key: result["spread"][key][name]["median"] for key in HEADLINE_FIGURES}
        | {"numerical_failure": sum(bool(r["numerical_failure"]) for r in per[name])}
        for name in CONTROLLERS}
    for key in ("settling_time_s", "rmse_after_tp", "max_abs_tau", "saturated_fraction",
                "constraint_violations", "eso_error_at_tp", "tau_std_after_tp"):
        result[key] = {name: result["controllers"][name][key] for name in CONTROLLERS}
    claims = {"settles_within_T_p": lambda r: settles_within(r, t_p),
              "error_below_threshold_after_T_p": error_below_after_tp,
              "constraints_kept": constraints_kept, "eso_converged_at_T_p": eso_converged,
              "inputs_constant_after_T_p": inputs_constant}
    for claim, test in claims.items():
        result["rates"][claim] = {name: rate([test(r) for r in per[name]]) for name in CONTROLLERS}
    for other in ("adrc", "fixed_time"):
        pairs = zip(per["pt_adrc"], per[other])
        result["rates"][f"more_accurate_than_{other}"] = {"pt_adrc": rate(
            [a["rmse_after_tp"] is not None and b["rmse_after_tp"] is not None
             and a["rmse_after_tp"] < b["rmse_after_tp"] for a, b in pairs])}
    result["rates"]["settles_within_2Tc"] = {}
    for key, scale, tc, n_steps in sweeps:
        case = f"{key}:{tc:g}"
        trs = comparison["pt_adrc"] if reused(scale, tc, n_steps) else next(traces)
        rows = [summarize(tr, math.sqrt(2.0) * tc) for tr in trs]
        settle = spread([r["settling_time_s"] for r in rows])
        within = rate([settles_within(r, 2 * tc) for r in rows])
        for fig in HEADLINE_FIGURES:
            result["spread"].setdefault(f"sweep_{fig}", {})[case] = spread(
                [r[fig] for r in rows])
        result["rates"]["settles_within_2Tc"][case] = within
        result.setdefault(key, {})[str(tc)] = {
            "T_c": tc, "td_time_scale": scale, "settling_time_s": settle["median"],
            "bound_2Tc": 2 * tc, "within_bound": within["fraction"] >= CLAIM_FRACTION,
            "within_bound_rate": within, "max_abs_tau": max(r["max_abs_tau"] for r in rows),
            "constraint_violations": sum(r["constraint_violations"] for r in rows),
            "horizon_s": n_steps * 0.01}
    if plots_dir is not None:
        _plots(first_traces, t_p, plots_dir)
    return json.loads(json.dumps(result))


def _plots(traces: dict, t_p: float, plots_dir: str) -> None:
    import os

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(plots_dir, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 4))
    for name, tr in traces.items():
        ax.semilogy(tr["t"], tr["error"].max(axis=1), label=name)
    ax.axhline(THRESHOLD, color="k", lw=0.8, ls="--")
    ax.axvline(t_p, color="r", lw=0.8, ls=":")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("max_i |x_i1 - p_0| [m]")
    ax.legend()
    fig.savefig(os.path.join(plots_dir, "pt_adrc_formation_error.png"), dpi=120)
    fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
    tr = traces["pt_adrc"]
    for k, label in enumerate(("tau_u [N]", "tau_q [N m]", "tau_r [N m]")):
        axes[k].plot(tr["t"], tr["tau"][:, :, k])
        axes[k].set_ylabel(label)
    axes[-1].set_xlabel("t [s]")
    fig.savefig(os.path.join(plots_dir, "pt_adrc_inputs.png"), dpi=120)
    plt.close("all")


def _fmt(value: Any, spec: str = ".4g", none: str = "n/a") -> str:
    if value is None:
        return none
    if isinstance(value, str):
        return value or "-"
    return format(value, spec)


def format_report(result: dict) -> str:
    """Return the printed tables of :func:`reproduce`: median [min–max] over the starts."""
    st = result["starts"]
    lines = [f"PT-ADRC reproduction ({result['scenario']}, T_c = {result['T_c']} s, "
             f"T_p = {result['T_p']:.3f} s, threshold {result['threshold']} m, "
             f"{st['n']} starts from seed {st['seeds'][0]}, jitter {st['jitter']:g} m, "
             f"{result['steps'] * 0.01:g} s runs" + (", QUICK" if result["quick"] else "")
             + ")", "", "Per controller: median [min–max] over the starts"]
    figures = (("settling_time_s", "settling time [s]"), ("rmse_after_tp", "RMSE after T_p [m]"),
               ("max_error_after_tp", "max error after T_p [m]"),
               ("eso_error_at_tp", "ESO error |F~| at T_p"), ("max_abs_tau", "max |tau|"),
               ("saturated_fraction", "saturated fraction"),
               ("saturated_fraction_after_tp", "saturated fraction after T_p"),
               ("tau_std_after_tp", "tau std after T_p (max comp.)"),
               ("tau_std_after_tp_fraction", "tau std after T_p / limit"),
               ("constraint_violations", "constraint violations"))
    names = [n for n in CONTROLLERS if n in result["controllers"]]
    lines.append(f"{'figure':<31}" + "".join(f"  {n:>29}" for n in names))
    for key, label in figures:
        cells = [format_spread(result["spread"][key][n], ".3g") for n in names]
        lines.append(f"{label:<31}" + "".join(f"  {c:>29}" for c in cells))
    lines += ["", "Claims: starts in which they hold"]
    for claim, per in result["rates"].items():
        if claim == "settles_within_2Tc":
            continue
        cells = ", ".join(f"{n} {r['holds']}/{r['n']}" for n, r in per.items())
        lines.append(f"  {claim:<34} {cells}")
    constant = result["rates"].get("inputs_constant_after_T_p", {}).get("pt_adrc")
    if constant is not None:
        std = result["spread"]["tau_std_after_tp"]["pt_adrc"]
        frac = result["spread"]["tau_std_after_tp_fraction"]["pt_adrc"]
        pct = ("n/a" if frac["median"] is None else
               f"{100 * frac['median']:.3g} [{100 * frac['min']:.3g}–{100 * frac['max']:.3g}] %")
        lines += ["", "Paper claim, Fig. 9: 'the outputs of all actuators remain constant after "
                  "T_p' (read: every input's std after T_p < "
                  f"{100 * INPUT_CONSTANT_FRACTION:g} % of its limit)",
                  f"  pt_adrc: largest input std after T_p {format_spread(std, '.3g')} "
                  f"= {pct} of the limit; holds in {constant['holds']}/{constant['n']} starts: "
                  f"{claim_status(constant['holds'], constant['n'])}"]
    for key, title in (("t_c_sweep", "Table 4 FxTD"),
                       ("t_c_sweep_fast_td", "FxTD time-scaled x{scale:g}")):
        rows = sorted(result[key].values(), key=lambda row: row["T_c"])
        lines += ["", f"T_c sweep (pt_adrc, {title.format(scale=rows[0]['td_time_scale'])}): "
                  "settling time vs. bound 2 T_c"]
        lines.append(f"{'T_c[s]':>8}{'settle[s] median [min–max]':>40}{'2T_c[s]':>9}"
                     f"{'< 2T_c':>9}{'max|tau|':>10}{'violations':>12}{'horizon[s]':>12}")
        for row in rows:
            case = f"{key}:{row['T_c']:g}"
            settle = format_spread(result["spread"]["sweep_settling_time_s"][case], ".3g")
            r = row["within_bound_rate"]
            lines.append(f"{row['T_c']:>8.3g}{settle:>40}{row['bound_2Tc']:>9.3g}"
                         f"{str(r['holds']) + '/' + str(r['n']):>9}{row['max_abs_tau']:>10.4g}"
                         f"{row['constraint_violations']:>12}{row['horizon_s']:>12.3g}")
    return "\n".join(lines)


ROBUSTNESS_CASES = {
    "default (ell 2 m, margins 0.5 m, chain)": ({}, None),
    "ell 1 m": ({"ell": 1.0}, None),
    "ell 3 m": ({"ell": 3.0}, None),
    "margins 0.25 m": ({"bounds": SinusoidalBounds(margin_lower=(0.25,) * 3,
                                                   margin_upper=(0.25,) * 3)}, None),
    "margins 1 m": ({"bounds": SinusoidalBounds(margin_lower=(1.0,) * 3,
                                                margin_upper=(1.0,) * 3)}, None),
    "star graph": ({}, {"comm.channels[0].graph": {"type": "star"}}),
}
"""Robustness table rows: ``pt_adrc`` Policy parameters and scenario overrides per row."""
ROBUSTNESS_FIGURES = ("settling_time_s", "rmse_after_tp", "max_error_after_tp",
                      "constraint_violations")


def robustness(starts: PerturbedStarts | None = None) -> dict[str, Any]:
    """``pt_adrc`` settling time and accuracy after T_p per :data:`ROBUSTNESS_CASES` row.

    Each row is its own compiled run of every start (ℓ, the UTABF margins and the graph are
    compile-time structure); T_c = 6 s, T_p = 6√2 s, 20 s runs. Returns, per row, the spread of
    each of :data:`ROBUSTNESS_FIGURES` and the rate of settling within T_p.
    """
    starts = _starts(starts, False, 0)
    t_p = math.sqrt(2.0) * 6.0
    rows = {}
    for label, (params, overrides) in ROBUSTNESS_CASES.items():
        (traces,) = run_cases([("pt_adrc", params, COMPARISON_STEPS)], starts, overrides)
        summaries = [summarize(trace, t_p) for trace in traces]
        rows[label] = {fig: spread([s[fig] for s in summaries]) for fig in ROBUSTNESS_FIGURES}
        rows[label]["settles_within_T_p"] = rate([settles_within(s, t_p) for s in summaries])
    return {"starts": {"n": starts.n, "jitter": starts.jitter, "seeds": list(starts.seeds)},
            "T_p": t_p, "rows": rows}


def format_robustness(result: dict[str, Any]) -> str:
    """The robustness table: median [min–max] over the starts, settled within T_p count."""
    st = result["starts"]
    lines = [f"PT-ADRC robustness, {st['n']} starts (seeds {st['seeds'][0]}–{st['seeds'][-1]}, "
             f"jitter {st['jitter']:g} m), T_p = {result['T_p']:.3f} s",
             f"{'case':42s}{'settling [s]':>26}{'< T_p':>8}{'RMSE after T_p [m]':>30}"
             f"{'max error after T_p [m]':>30}{'violations':>12}"]
    for label, row in result["rows"].items():
        r = row["settles_within_T_p"]
        lines.append(f"{label:42s}{format_spread(row['settling_time_s'], '.3g'):>26}"
                     f"{str(r['holds']) + '/' + str(r['n']):>8}"
                     f"{format_spread(row['rmse_after_tp'], '.3g'):>30}"
                     f"{format_spread(row['max_error_after_tp'], '.3g'):>30}"
                     f"{row['constraint_violations']['max']:>12.0f}")
    return "\n".join(lines)


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description="PT-ADRC robustness table ([PT-ADRC])")
    parser.add_argument("--robustness", action="store_true", required=True)
    parser.add_argument("--starts", type=int, default=10)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    table = robustness(PerturbedStarts(n=args.starts))
    print(json.dumps(table, sort_keys=True) if args.json else format_robustness(table))
