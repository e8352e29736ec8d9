"""Scripted baseline controllers, all behind the one Policy protocol (``policy.py``).

``list_policies()`` names them; ``make_policy(name, env, **params)`` builds one. Baselines need
no RL stack; they act on the same LocalViews as learned agents.

========================  ============================================================  =======
policy                    what                                                          source
========================  ============================================================  =======
zero, random              no input / uniform random actions                             –
formation_pd              per-model formation-keeping law (built-in base controller)    –
empc, mpc                 event-triggered / time-triggered distributed MPC (CasADi)     [EMPC]
backstepping,             kinematic backstepping (k_xy = 3, k_z = k_φ = 6)              [EMPC]
backstepping_saturated
triggered                 any base policy + scripted broadcast trigger                  –
lmi_consensus             delayed dual-topology consensus with S_U (eq. 18)             [LMI]
pt_adrc, adrc, fixed_time predefined-time ADRC formation control and comparators        [PT-ADRC]
drpsc, drpsc_memoryless,  predefined-time sliding mode + METM, comparators              [DRPSC]
ftsmc, smc
clf_cbf                   CLF–CBF QP safety filter around any nominal policy            [LYAP-OPT]
go_to_goal                straight-line rendezvous (an unsafe nominal for the filter)   –
lyapunov_backstepping     backstepping tracking for the underactuated 5-DOF AUV         [LYAP-OPT]
coop_path_following       γ-coordination with event-triggered communication             [LYAP-OPT]
point_stabilization       τ = −JᵀK_P e − K_D ν + g(η), fully actuated 5-DOF AUV         [LYAP-OPT]
========================  ============================================================  =======
"""

from auv_marl.baselines import (
    backstepping,
    broadcast_triggers,
    cbf,
    consensus,
    drpsc,
    empc,
    formation_pd,
    go_to_goal,
    lyapunov,
    path_following,
    point_stabilization,
    pt_adrc,
    triggers,
)
from auv_marl.baselines.policy import Policy, list_policies, make_policy, register_policy

__all__ = [
    "Policy",
    "backstepping",
    "broadcast_triggers",
    "cbf",
    "consensus",
    "drpsc",
    "empc",
    "formation_pd",
    "go_to_goal",
    "list_policies",
    "lyapunov",
    "make_policy",
    "path_following",
    "point_stabilization",
    "pt_adrc",
    "register_policy",
    "triggers",
]
