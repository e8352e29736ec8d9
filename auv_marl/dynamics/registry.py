"""Registry of the vehicle models by name (the ``model`` key of a scenario's team group)."""

from __future__ import annotations

from auv_marl.dynamics.auv5 import AUV5, AUV5_FULL
from auv_marl.dynamics.base import VehicleModel
from auv_marl.dynamics.double_integrator import DOUBLE_INTEGRATOR_AUV
from auv_marl.dynamics.kinematic import KINEMATIC_AUV
from auv_marl.dynamics.usv3 import USV3

MODELS: dict[str, VehicleModel] = {
    model.name: model for model in (KINEMATIC_AUV, DOUBLE_INTEGRATOR_AUV, AUV5, AUV5_FULL, USV3)
}
"""Every registered model by name: kinematic_auv, double_integrator_auv, auv5, auv5_full, usv3."""


def get_model(name: str) -> VehicleModel:
    """Return the registered model called ``name``.

    Raises:
        ValueError: Unknown name; the message lists the valid names.

    """
    try:
        return MODELS[name]
    except (KeyError, TypeError):
        valid = ", ".join(repr(k) for k in MODELS)
        raise ValueError(f"unknown vehicle model {name!r}; valid models: {valid}") from None
