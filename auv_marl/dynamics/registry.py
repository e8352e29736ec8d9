"""Registry of the vehicle models by name (the ``model`` key of a scenario's team group)."""

from __future__ import annotations

import copyreg

from auv_marl.dynamics.auv5 import AUV5, AUV5_FULL
from auv_marl.dynamics.base import VehicleModel
from auv_marl.dynamics.double_integrator import DOUBLE_INTEGRATOR_AUV
from auv_marl.dynamics.kinematic import KINEMATIC_AUV
from auv_marl.dynamics.usv3 import USV3

MODELS: dict[str, VehicleModel] = {
    model.name: model for model in (KINEMATIC_AUV, DOUBLE_INTEGRATOR_AUV, AUV5, AUV5_FULL, USV3)
}
"""Every registered model by name: kinematic_auv, double_integrator_auv, auv5, auv5_full, usv3."""


def _reduce(model: VehicleModel) -> tuple:
    """Pickle and copy a registry model by name (its presets mapping is not picklable)."""
    return (get_model, (model.name,))


copyreg.pickle(VehicleModel, _reduce)


def models_of_kind(*kinds: str) -> tuple[str, ...]:
    """Names of the registered models whose ``kind`` is one of ``kinds``, registry order."""
    return tuple(name for name, model in MODELS.items() if model.kind in kinds)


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
