"""One agent's PT-ADRC controller: the blocks of [PT-ADRC] wired for one step.

Per step (time t, own state, held neighbour messages):

1. own virtual point x_{i,1} = η̄_i − δ_i(t) and ẋ_{i,1} = R₁ν̄ + R₂ − δ̇_i (eq. (3)–(5));
2. UTABF images S, Γ, ρ of self and of each in-neighbour (eq. (6)–(7)); a neighbour's
   η̄_j, η̄̇_j come from its broadcast pose and pose rates, extrapolated over the message age
   (first-order hold); the leader (node 0) is the point itself, η̄_0 = p_0;
3. e_{i,1}, ζ_{i,2} (eq. (10)–(11)), α (eq. (14)), FxTD (eq. (20)), e_{i,2} = ν̄ − α;
4. FxESO (eq. (24)) driven by ν̄ and the *applied* input of the last step;
5. τ_c (eq. (25)), saturation (eq. (2)), ADS (eq. (21)–(22)) with Δτ = τ − τ_c.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from auv_marl.baselines.pt_adrc.ads import AuxiliarySystem
from auv_marl.baselines.pt_adrc.formation_error import formation_error
from auv_marl.baselines.pt_adrc.laws import LawGains, command_law, virtual_law
from auv_marl.baselines.pt_adrc.observers import ESOGains, FixedTimeESO, FixedTimeTD, TDGains
from auv_marl.baselines.pt_adrc.utabf import SinusoidalBounds, utabf
from auv_marl.baselines.pt_adrc.virtual_point import (
    r1_matrix,
    r2_vector,
    virtual_point,
    virtual_point_rate,
)

NU_BAR_ROWS = (0, 3, 4)  # ν rows [u, q, r] of the auv5 state's ν block


@dataclass(frozen=True)
class ControllerConfig:
    """Everything one agent's controller needs (all known onboard).

    Attributes:
        gains: Law gains of eqs. (14), (25).
        td: FxTD gains.
        eso: FxESO gains.
        ads_kappa2: κ₂ of the ADS.
        ads_sigma: σ of the ADS.
        ads_gain: k_pt of the ADS' W term.
        ell: Virtual-point distance ℓ [m].
        bounds: Output bounds of the UTABF.
        mass: (3,) nominal M̄ = diag(m11, m55, m66).
        limit: (3,) saturation bounds [N, N·m, N·m].
        dt: Control step [s].

    """

    gains: LawGains
    td: TDGains
    eso: ESOGains
    ads_kappa2: float
    ads_sigma: float
    ads_gain: float
    ell: float
    bounds: SinusoidalBounds
    mass: np.ndarray
    limit: np.ndarray
    dt: float


class AgentController:
    """State and step of one follower (see the module docstring)."""

    def __init__(self, config: ControllerConfig, formation: Any, index: int) -> None:
        self.cfg, self.formation, self.index = config, formation, index
        inv_mass = 1.0 / np.asarray(config.mass, float)
        self.td = FixedTimeTD(config.td)
        self.eso = FixedTimeESO(config.eso, inv_mass)
        g = config.gains
        self.ads = AuxiliarySystem(config.ads_kappa2, config.ads_sigma, config.ads_gain, g.h,
                                   g.beta1, g.beta2, inv_mass)
        self.started = False
        self.diag: dict[str, np.ndarray] = {}

    def _utabf(self, x: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        b = self.cfg.bounds
        low, up, low_rate, up_rate = b.at(t)
        return utabf(x, low, up, low_rate, up_rate, np.asarray(b.margin_lower),
                     np.asarray(b.margin_upper))

    def _neighbor(self, sender: int, row: np.ndarray, age_s: float, t: float,
                  offsets: np.ndarray, offset_rates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(S_j, Ṡ_j) of an in-neighbour from its held message."""
        rates = row[5:10]
        pose = row[:5] + rates * age_s  # first-order hold over the message age
        if sender == 0:
            x1, x1_dot = pose[:3], rates[:3]
        else:
            x1 = virtual_point(pose, self.cfg.ell) - offsets[sender - 1]
            x1_dot = virtual_point_rate(pose, rates, self.cfg.ell) - offset_rates[sender - 1]
        s, gamma, rho = self._utabf(x1, t)
        return s, gamma * x1_dot + rho

    def step(self, view: Any, offsets: np.ndarray, offset_rates: np.ndarray) -> np.ndarray:
        """Saturated τ (3,) for this step from the agent's LocalView."""
        cfg = self.cfg
        t, state = view.t, np.asarray(view.state, float)
        nu_bar = state[5:10][list(NU_BAR_ROWS)]
        if not self.started:
            self.eso.reset(nu_bar)
        else:
            self.eso.predict(self._last_nu, np.asarray(view.applied, float), cfg.dt)
        f_hat = self.eso.correct(nu_bar)
        self._last_nu = nu_bar

        msgs = view.messages["state"]
        if not np.all(msgs.valid):
            self.diag = {}
            return np.zeros(3)  # no neighbour information yet: no input

        theta, psi, v, w = state[3], state[4], state[6], state[7]
        r1 = r1_matrix(theta, psi, cfg.ell)
        r2 = r2_vector(theta, psi, v, w)
        x1 = virtual_point(state[:5], cfg.ell) - offsets[self.index]
        s_i, gamma_i, rho_i = self._utabf(x1, t)
        pi_i = gamma_i[:, None] * r1
        xi_i = gamma_i * (r2 - offset_rates[self.index]) + rho_i
        nbr = [self._neighbor(int(j), row, age * cfg.dt, t, offsets, offset_rates)
               for j, row, age in zip(msgs.senders, msgs.payload, msgs.age_steps)]
        err = formation_error(s_i, xi_i, pi_i, np.array([n[0] for n in nbr]),
                              np.array([n[1] for n in nbr]), msgs.weights)
        alpha = virtual_law(cfg.gains, err.e1, err.zeta, err.pi, err.weight)
        if not self.started:
            self.td.reset(alpha)
            self.ads.reset()
            self.started = True
        _, alpha_dot = self.td.update(alpha, cfg.dt)
        e2 = nu_bar - alpha
        tau_c = command_law(cfg.gains, cfg.mass, err.e1, e2, err.pi, err.weight, f_hat,
                            alpha_dot, self.ads.state)
        tau = np.clip(tau_c, -cfg.limit, cfg.limit)
        self.ads.update(tau - tau_c, e2, cfg.dt)
        self.diag = {"e1": err.e1, "e2": e2, "alpha": alpha, "f_hat": f_hat,
                     "x_tilde": self.eso.error, "varpi": self.ads.state.copy(),
                     "tau_c": tau_c}
        return tau
