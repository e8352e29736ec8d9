"""PT-ADRC ([PT-ADRC]): predefined-time formation control of underactuated 5-DOF AUVs.

Components (each small and tested): :mod:`.virtual_point` (eq. (3)–(4)), :mod:`.utabf`
(eq. (6)–(9)), :mod:`.formation_error` (eq. (10)–(11)), :mod:`.terms` (eq. (15) and the
predefined-time terms), :mod:`.observers` (FxTD eq. (20), FxESO eq. (24)), :mod:`.ads`
(eq. (21)–(22)), :mod:`.laws` (eq. (14), (25)), each batched over agents in an array
namespace ``xp``; :mod:`.controller` wires them into one pure step of the whole team (numpy
on the host, ``jax.numpy`` under ``jax.jit``); :mod:`.policy` registers the policies
``pt_adrc``, ``adrc`` and ``fixed_time`` that run it.
"""

from auv_marl.baselines.pt_adrc.policy import (
    PTADRC,
    ADRCFormation,
    FixedTimeFormation,
    PTADRCFamily,
)

__all__ = ["ADRCFormation", "FixedTimeFormation", "PTADRC", "PTADRCFamily"]
