"""The world the vehicles live in: leader references, formations, obstacles, ocean.

Everything here is pure and evaluable with ``numpy`` or ``jax.numpy`` (an ``xp`` argument),
in the world frame with **z up** (docs/architecture.md).  Parameters are frozen, validated
dataclasses; ``make_*`` builders turn config mappings into them and reject unknown keys.

Modules:
    references: ``LineReference``, ``HelixReference`` and the paper presets ([EMPC]–[DRPSC]).
    formations: ``FixedOffsets``, ``LengthAzimuthFormation``, ``RotatingOffsets``.
    obstacles: ``Sphere``, ``VerticalCylinder``, ``Box``, ``ObstacleField`` (exact SDF).
    ocean: ``SinusoidalDisturbance``, ``ConstantCurrent``, ``GaussMarkovCurrent``.
"""

from auv_marl.world.formations import (
    FixedOffsets,
    Formation,
    LengthAzimuthFormation,
    RotatingOffsets,
    drpsc_formation,
    empc_triangle,
    formation_targets,
    lmi_formation,
    make_formation,
    pt_adrc_formation,
    ring_formation,
)
from auv_marl.world.obstacles import (
    Box,
    ObstacleField,
    Sphere,
    VerticalCylinder,
    empc_obstacles,
    make_obstacles,
)
from auv_marl.world.ocean import (
    ConstantCurrent,
    GaussMarkovCurrent,
    SinusoidalDisturbance,
    drpsc_auv_disturbance,
    drpsc_usv_disturbance,
    empc_disturbance,
    make_current,
    make_disturbance,
    pt_adrc_disturbance,
    zero_disturbance,
)
from auv_marl.world.references import (
    HelixReference,
    LineReference,
    Reference,
    ReferenceSample,
    circle_reference,
    drpsc_circle,
    empc_reference,
    lmi_spiral,
    make_reference,
    pt_adrc_spiral_dive,
)

__all__ = [
    "Box",
    "ConstantCurrent",
    "FixedOffsets",
    "Formation",
    "GaussMarkovCurrent",
    "HelixReference",
    "LengthAzimuthFormation",
    "LineReference",
    "ObstacleField",
    "Reference",
    "ReferenceSample",
    "RotatingOffsets",
    "SinusoidalDisturbance",
    "Sphere",
    "VerticalCylinder",
    "circle_reference",
    "drpsc_auv_disturbance",
    "drpsc_circle",
    "drpsc_formation",
    "drpsc_usv_disturbance",
    "empc_disturbance",
    "empc_obstacles",
    "empc_reference",
    "empc_triangle",
    "formation_targets",
    "lmi_formation",
    "lmi_spiral",
    "make_current",
    "make_disturbance",
    "make_formation",
    "make_obstacles",
    "make_reference",
    "pt_adrc_disturbance",
    "pt_adrc_formation",
    "pt_adrc_spiral_dive",
    "ring_formation",
    "zero_disturbance",
]
