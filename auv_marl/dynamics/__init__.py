"""Pure vehicle models for marine formation control ([EMPC]–[DRPSC]).

Every model is a :class:`VehicleModel` in :data:`MODELS` (look one up with :func:`get_model`):

==========================  =====  =====  =========================================  =========
name                        state  input  input channels                             work
==========================  =====  =====  =========================================  =========
``kinematic_auv``           4      4      u, v, w [m/s], r [rad/s]                   EMPC
``double_integrator_auv``   10     5      pose accelerations [m/s², rad/s²]          LMI
``auv5``                    10     3      τ_u [N], τ_q, τ_r [N·m] (underactuated)    PT-ADRC, DRPSC
``auv5_full``               10     5      τ_u, τ_v, τ_w [N], τ_q, τ_r [N·m]          PT-ADRC, DRPSC
``usv3``                    6      3      τ_x, τ_y [N], τ_ψ [N·m]                    DRPSC
==========================  =====  =====  =========================================  =========

Each model also declares the facts the rest of the package reads instead of its name:
``pose_index`` (state index of each of [x, y, z, θ, ψ], None where absent), ``prefix`` of its
agent names (``auv``, ``usv``), ``input_names``/``input_units``, and ``kind`` (one of
:data:`KINDS`: the dynamic structure a controller may require; :func:`models_of_kind`).
Adding a model: build a :class:`VehicleModel` and list it in ``registry.MODELS``.

Conventions (see :mod:`auv_marl.dynamics.base`): batched over a leading vehicle axis, array
namespace ``xp`` argument (numpy or ``jax.numpy``), world z up, pitch positive nose-down,
dynamic-model velocities relative to the water. Call :func:`register_jax_pytrees` before
passing params objects through ``jax.jit``/``jax.vmap`` as arguments.
"""

from auv_marl.dynamics import auv5, double_integrator, kinematic, usv3
from auv_marl.dynamics.auv5 import AUV5, AUV5_FULL, AUV5Params, computed_torque_auv5
from auv_marl.dynamics.base import KINDS, VehicleModel, register_jax_pytrees
from auv_marl.dynamics.double_integrator import (
    DOUBLE_INTEGRATOR_AUV,
    DoubleIntegratorParams,
    discrete_matrices,
    double_integrator_step,
)
from auv_marl.dynamics.integrators import euler_step, integrate, integrate_model, rk4_step
from auv_marl.dynamics.kinematic import KINEMATIC_AUV, KinematicAUVParams
from auv_marl.dynamics.registry import MODELS, get_model, models_of_kind
from auv_marl.dynamics.uncertainty import perturb_params, physical_fields
from auv_marl.dynamics.usv3 import USV3, USV3Params

__all__ = [
    "AUV5",
    "AUV5_FULL",
    "DOUBLE_INTEGRATOR_AUV",
    "KINDS",
    "KINEMATIC_AUV",
    "MODELS",
    "USV3",
    "AUV5Params",
    "DoubleIntegratorParams",
    "KinematicAUVParams",
    "USV3Params",
    "VehicleModel",
    "auv5",
    "computed_torque_auv5",
    "discrete_matrices",
    "double_integrator",
    "double_integrator_step",
    "euler_step",
    "get_model",
    "integrate",
    "integrate_model",
    "kinematic",
    "models_of_kind",
    "perturb_params",
    "physical_fields",
    "register_jax_pytrees",
    "rk4_step",
    "usv3",
]
