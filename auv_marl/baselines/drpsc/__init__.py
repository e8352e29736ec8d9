"""DRPSC ([DRPSC]; Liu et al., JMSE 2025, 13, 1428) and its FTSMC / SMC comparators.

Importing this package registers the policies ``"drpsc"`` (PTSO + predefined-time sliding
mode + PTADS + H∞ + METM), ``"drpsc_memoryless"`` (the same with the memoryless relative
trigger), ``"ftsmc"`` and ``"smc"`` (comparators with the relative trigger).
"""

from auv_marl.baselines.drpsc.policy import SlidingModeFormation

__all__ = ["SlidingModeFormation"]
