"""The PT-ADRC team controller: the blocks of [PT-ADRC] wired for one step, pure and batched.

One step of every follower at once (array namespace ``xp``: numpy on the host, ``jax.numpy``
inside ``jax.jit``), from its onboard information (:class:`Onboard`: own state, last applied
input, held ``state``-channel messages of its in-neighbours) and its
:class:`ControllerState`:

1. own virtual point x_{i,1} = η̄_i − δ_i(t) and ẋ_{i,1} = R₁ν̄ + R₂ − δ̇_i (eq. (3)–(5));
2. UTABF images S, Γ, ρ of self and of each in-neighbour (eq. (6)–(7)); a neighbour's
   η̄_j, η̄̇_j come from its broadcast pose and pose rates, extrapolated over the message age
   (first-order hold); the leader (node 0) is the point itself, η̄_0 = p_0;
3. e_{i,1}, ζ_{i,2} (eq. (10)–(11)), α (eq. (14)), FxTD (eq. (20)), e_{i,2} = ν̄ − α;
4. FxESO (eq. (24)) driven by ν̄ and the *applied* input of the last step;
5. τ_c (eq. (25)), saturation (eq. (2)), ADS (eq. (21)–(22)) with Δτ = τ − τ_c.

A follower that does not yet hold a message of every in-neighbour gives no input (τ = 0) and
keeps its FxTD and ADS; its FxESO runs from the first step. The first step with all messages
(``started`` turns on) starts the FxTD at φ₁ = α, φ₂ = 0 and the ADS at ϖ = 0. Data-dependent
branches are masks (``xp.where``), so the step traces under ``jax.jit``; the checks that can
only raise on the host (an output outside the UTABF tube, a non-finite or diverging FxTD) are
reported in :class:`Diagnostics` and raised by :func:`raise_failures`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from auv_marl.baselines.pt_adrc.ads import ads_update
from auv_marl.baselines.pt_adrc.formation_error import formation_errors
from auv_marl.baselines.pt_adrc.laws import LawGains, command_law, virtual_law
from auv_marl.baselines.pt_adrc.observers import (
    TD_MAX_SUBSTEPS,
    ESOGains,
    TDGains,
    eso_predict,
    td_update,
)
from auv_marl.baselines.pt_adrc.utabf import SinusoidalBounds, utabf_images
from auv_marl.baselines.pt_adrc.virtual_point import (
    r1_matrix,
    r2_vector,
    virtual_point,
    virtual_point_rate,
)

NU_BAR_COLUMNS = [5, 8, 9]  # ν̄ = [u, q, r]: columns of the auv5 state [η (5), ν (5)]
TD_SUBSTEPS = 4  # FxTD Euler sub-steps per control step (nominal, see observers.py)
ADS_SUBSTEPS = 2  # ADS sub-steps per control step (ads.py)
ESO_SUBSTEPS = 1  # FxESO Euler sub-steps per control step


@dataclass(frozen=True)
class TeamConfig:
    """Everything the followers' controllers need (all known onboard), agent-batched.

    Attributes:
        gains: Law gains of eqs. (14), (25).
        td: FxTD gains.
        eso: FxESO gains.
        ads_kappa2: κ₂ of the ADS.
        ads_sigma: σ of the ADS.
        ads_gain: k_pt of the ADS' W term.
        ell: Virtual-point distance ℓ [m].
        bounds: Output bounds of the UTABF.
        formation: The formation design δ(t), δ̇(t) (``offsets``/``offset_rates``).
        mass: (N, 3) nominal M̄ = diag(m11, m55, m66) per follower.
        limit: (N, 3) saturation bounds [N, N·m, N·m].
        dt: Control step [s].
        senders: (N, K) in-neighbour node ids on the ``state`` channel (0 = leader; unused
            slots 0), as ``envs.views.link_tables`` pads them.
        weights: (N, K) a_ij (b_i for the leader), 0 on unused slots.
        slots: (N, K) bool, the slot is an in-neighbour.

    """

    gains: LawGains
    td: TDGains
    eso: ESOGains
    ads_kappa2: float
    ads_sigma: float
    ads_gain: float
    ell: float
    bounds: SinusoidalBounds
    formation: Any
    mass: np.ndarray
    limit: np.ndarray
    dt: float
    senders: np.ndarray
    weights: np.ndarray
    slots: np.ndarray


class Onboard(NamedTuple):
    """The followers' onboard information at one step (the batched LocalViews it needs).

    Attributes:
        step: () step index k (t = k · dt).
        states: (N, 10) own auv5 states [η, ν].
        applied: (N, 3) inputs applied in the last step.
        payload: (N, K, 10) held ``state``-channel messages per in-neighbour slot.
        age: (N, K) steps since each held message was sent (0 where none).
        valid: (N, K) bool, a message of that slot is held.

    """

    step: Any
    states: Any
    applied: Any
    payload: Any
    age: Any
    valid: Any


class ESOState(NamedTuple):
    """FxESO state: x̂₂ (N, 3) and F̂ (N, 3)."""

    x_hat: Any
    f_hat: Any


class TDState(NamedTuple):
    """FxTD state: φ₁ ≈ α (N, 3) and φ₂ ≈ α̇ (N, 3)."""

    phi1: Any
    phi2: Any


class ControllerState(NamedTuple):
    """State of every follower's controller (a pytree under JAX).

    Attributes:
        started: (N,) bool, the follower has held all its neighbour messages once (FxTD and
            ADS running).
        last_nu: (N, 3) ν̄ of the last step (the FxESO's measurement x₂ for its prediction).
        eso: FxESO state.
        td: FxTD state.
        varpi: (N, 3) ADS state ϖ.

    """

    started: Any
    last_nu: Any
    eso: ESOState
    td: TDState
    varpi: Any


class Diagnostics(NamedTuple):
    """Internal signals of one step, per follower (N, …); meaningful where ``ready``.

    ``inside``: own and neighbour outputs strictly inside the UTABF tube; ``td_finite``: α
    and the FxTD state finite; ``td_substeps``: FxTD sub-steps taken.
    """

    ready: Any
    e1: Any
    e2: Any
    alpha: Any
    f_hat: Any
    x_tilde: Any
    varpi: Any
    tau_c: Any
    inside: Any
    td_finite: Any
    td_substeps: Any


def initial_state(n: int, xp=np) -> ControllerState:
    """Every follower not started, all states zero."""
    zeros = xp.zeros((n, 3))
    return ControllerState(started=xp.zeros(n, dtype=bool), last_nu=zeros,
                           eso=ESOState(zeros, zeros), td=TDState(zeros, zeros), varpi=zeros)


def _images(cfg: TeamConfig, x1, t, xp):
    low, up, low_rate, up_rate = cfg.bounds.at(t, xp)
    return utabf_images(x1, low, up, low_rate, up_rate, np.asarray(cfg.bounds.margin_lower),
                        np.asarray(cfg.bounds.margin_upper), xp)


def step(cfg: TeamConfig, state: ControllerState, obs: Onboard, xp=np) -> tuple:
    """One step of every follower: ``(saturated τ (N, 3), new state, Diagnostics)``."""
    t = obs.step * cfg.dt
    x = obs.states
    nu_bar = x[:, NU_BAR_COLUMNS]
    inv_mass = 1.0 / (np.asarray(cfg.mass, float) if xp is np else xp.asarray(cfg.mass))
    started = state.started
    fresh = ~started[:, None]

    x_pred, f_pred = eso_predict(cfg.eso, inv_mass, state.eso.x_hat, state.eso.f_hat,
                                 state.last_nu, obs.applied, cfg.dt, ESO_SUBSTEPS, xp)
    x_hat = xp.where(fresh, nu_bar, x_pred)
    f_hat = xp.where(fresh, 0.0, f_pred)
    ready = xp.all(obs.valid | ~cfg.slots, axis=-1)

    offsets = xp.asarray(cfg.formation.offsets(t, 0.0, xp))
    offset_rates = xp.asarray(cfg.formation.offset_rates(t, 0.0, 0.0, xp))
    theta, psi, v, w = x[:, 3], x[:, 4], x[:, 6], x[:, 7]
    r1 = r1_matrix(theta, psi, cfg.ell, xp)
    r2 = r2_vector(theta, psi, v, w, xp)
    s_i, gamma_i, rho_i, inside_i = _images(cfg, virtual_point(x[:, :5], cfg.ell, xp) - offsets,
                                            t, xp)
    pi_i = gamma_i[:, :, None] * r1
    xi_i = gamma_i * (r2 - offset_rates) + rho_i

    rates = obs.payload[..., 5:10]
    pose = obs.payload[..., :5] + rates * (obs.age * cfg.dt)[..., None]  # first-order hold
    from_leader = (np.asarray(cfg.senders) == 0)[..., None]
    follower = np.maximum(np.asarray(cfg.senders) - 1, 0)
    x1_j = xp.where(from_leader, pose[..., :3],
                    virtual_point(pose, cfg.ell, xp) - offsets[follower])
    x1_dot_j = xp.where(from_leader, rates[..., :3],
                        virtual_point_rate(pose, rates, cfg.ell, xp) - offset_rates[follower])
    s_j, gamma_j, rho_j, inside_j = _images(cfg, x1_j, t, xp)
    slot = np.asarray(cfg.slots)[..., None]
    s_j = xp.where(slot, s_j, 0.0)
    s_dot_j = xp.where(slot, gamma_j * x1_dot_j + rho_j, 0.0)
    e1, zeta, weight = formation_errors(s_i, xi_i, s_j, s_dot_j, np.asarray(cfg.weights), xp)
    alpha = virtual_law(cfg.gains, e1, zeta, pi_i, weight, xp)

    phi1 = xp.where(fresh, alpha, state.td.phi1)
    phi2 = xp.where(fresh, 0.0, state.td.phi2)
    varpi = xp.where(fresh, 0.0, state.varpi)
    td_finite = xp.all(xp.isfinite(alpha) & xp.isfinite(phi1) & xp.isfinite(phi2), axis=-1)
    phi1, phi2, substeps = td_update(cfg.td, phi1, phi2, alpha, cfg.dt, TD_SUBSTEPS, xp,
                                     active=ready & td_finite)
    e2 = nu_bar - alpha
    g = cfg.gains
    tau_c = command_law(g, cfg.mass, e1, e2, pi_i, weight, f_hat, phi2, varpi, xp)
    limit = np.asarray(cfg.limit, float) if xp is np else xp.asarray(cfg.limit)
    tau = xp.clip(tau_c, -limit, limit)
    varpi = ads_update(cfg.ads_kappa2, cfg.ads_sigma, cfg.ads_gain, g.h, g.beta1, g.beta2,
                       inv_mass, ADS_SUBSTEPS, varpi, tau - tau_c, e2, cfg.dt, xp)

    hold = ready[:, None]
    new = ControllerState(
        started=started | ready,
        last_nu=nu_bar,
        eso=ESOState(x_hat, f_hat),
        td=TDState(xp.where(hold, phi1, state.td.phi1), xp.where(hold, phi2, state.td.phi2)),
        varpi=xp.where(hold, varpi, state.varpi),
    )
    inside = xp.all(inside_i, axis=-1) & xp.all(inside_j | ~slot, axis=(-2, -1))
    diag = Diagnostics(ready, e1, e2, alpha, f_hat, x_hat - nu_bar, varpi, tau_c, inside,
                       td_finite, substeps)
    return xp.where(hold, tau, 0.0), new, diag


def raise_failures(diag: Diagnostics) -> None:
    """Raise what the per-agent host controller raised, for the first follower that failed.

    Raises:
        ValueError: an output outside the UTABF tube (S undefined).
        FloatingPointError: a non-finite α or FxTD state, or more than ``TD_MAX_SUBSTEPS``
            FxTD sub-steps (a diverging input).

    """
    failed = np.asarray(diag.ready) & (~np.asarray(diag.inside) | ~np.asarray(diag.td_finite)
                                       | (np.asarray(diag.td_substeps) > TD_MAX_SUBSTEPS))
    for i in np.flatnonzero(failed):
        if not diag.inside[i]:
            raise ValueError(f"UTABF: follower {i}: an output is outside the bounds")
        if not diag.td_finite[i]:
            raise FloatingPointError(f"FxTD: non-finite input α = {diag.alpha[i]} or state "
                                     f"(follower {i})")
        raise FloatingPointError(f"FxTD: more than {TD_MAX_SUBSTEPS} sub-steps (follower {i})")
