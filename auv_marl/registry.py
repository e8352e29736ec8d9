"""Versioned environment ids and the public constructors ``make_env`` / ``parallel_env``.

PettingZoo has no global registry of its own, so parallel env ids live here:
``auv_marl/Formation-v0`` (scenario chosen by the ``scenario`` argument, default
``training_small``) and one id per bundled scenario, ``auv_marl/<CamelCaseName>-v0`` (e.g.
``auv_marl/EmpcObstacles-v0``). The single-agent Gymnasium views are registered with
``gymnasium.register`` (``auv_marl/Tracking-v0``, ``auv_marl/Centralized-v0``) when
``auv_marl`` is imported.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium

from auv_marl.scenario import ENV_VERSION, Scenario, list_scenarios, scenario_env_id

FORMATION_ID = f"auv_marl/Formation-v{ENV_VERSION}"


def list_env_ids() -> list[str]:
    """Every registered parallel-env id."""
    return [FORMATION_ID] + [scenario_env_id(n) for n in list_scenarios()]


def _scenario_for_id(env_id: str) -> str | None:
    for name in list_scenarios():
        if scenario_env_id(name) == env_id:
            return name
    return None


def make_env(
    name_or_path_or_scenario: str | Path | Scenario = "training_small",
    action_mode: str = "control",
    render_mode: str | None = None,
    base_controller: Any = None,
    backend: str = "numpy",
    **overrides: Any,
):
    """Create a :class:`~auv_marl.envs.FormationEnv` (PettingZoo parallel API).

    Args:
        name_or_path_or_scenario: A bundled scenario name (``list_scenarios()``), a registered
            id (``list_env_ids()``), a YAML path, or a Scenario.
        action_mode: ``"control"`` (continuous inputs + transmit) or ``"trigger"`` (Discrete(2)
            transmit decision over ``base_controller``).
        render_mode: None, ``"rgb_array"`` or ``"human"``.
        base_controller: Policy used in trigger mode; default the built-in ``formation_pd``.
        backend: ``"numpy"`` (reference) or ``"jax"`` (jitted core).
        **overrides: Scenario field overrides, e.g. ``max_steps=100``, ``n_followers=8``.

    """
    from auv_marl.envs import FormationEnv

    target = name_or_path_or_scenario
    if isinstance(target, str) and target.startswith("auv_marl/"):
        if target == FORMATION_ID:
            target = overrides.pop("scenario", "training_small")
        else:
            resolved = _scenario_for_id(target)
            if resolved is None:
                raise ValueError(
                    f"env id {target!r}: not registered (registered: {', '.join(list_env_ids())})"
                )
            target = resolved
    if action_mode == "trigger" and base_controller is None:
        from auv_marl.baselines import make_policy

        base_controller = make_policy("formation_pd")
    return FormationEnv(
        target,
        action_mode=action_mode,
        render_mode=render_mode,
        base_controller=base_controller,
        backend=backend,
        **overrides,
    )


parallel_env = make_env


def register_gymnasium_envs() -> None:
    """Register the single-agent Gymnasium views (idempotent)."""
    for env_id, entry in (
        ("auv_marl/Tracking-v0", "auv_marl.envs.gym_views:TrackingEnv"),
        ("auv_marl/Centralized-v0", "auv_marl.envs.gym_views:CentralizedEnv"),
    ):
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry)
