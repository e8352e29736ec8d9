"""Fixed-step explicit integrators for the pure vehicle models.

``f`` is any pure function ``f(state, *args) -> state_dot`` (for a :class:`VehicleModel`:
``model.derivative`` with ``args = (tau, disturbance, current, params, xp)``); the arguments
are held constant over the step (zero-order hold). Only array arithmetic is used, so the
integrators work with numpy, ``jax.numpy`` (and inside ``jax.jit``; ``substeps`` and
``method`` must then be static Python values) or any namespace with ``+`` and ``*``.
"""

from __future__ import annotations

from collections.abc import Callable
from numbers import Integral
from typing import Any

METHODS = ("rk4", "euler")


def euler_step(f: Callable[..., Any], state: Any, dt: float, *args: Any) -> Any:
    """One explicit Euler step ``x + dt · f(x)`` (first order).

    Args:
        f: ``f(state, *args) -> state_dot``.
        state: (n, d) state.
        dt: Step [s] (scalar).
        *args: Extra arguments of ``f``, held constant.

    Returns:
        (n, d) state after ``dt``.

    """
    return state + dt * f(state, *args)


def rk4_step(f: Callable[..., Any], state: Any, dt: float, *args: Any) -> Any:
    """One classical fourth-order Runge–Kutta step (global error O(dt⁴)).

    Args:
        f: ``f(state, *args) -> state_dot``.
        state: (n, d) state.
        dt: Step [s] (scalar).
        *args: Extra arguments of ``f``, held constant.

    Returns:
        (n, d) state after ``dt``.

    """
    half = 0.5 * dt
    k1 = f(state, *args)
    k2 = f(state + half * k1, *args)
    k3 = f(state + half * k2, *args)
    k4 = f(state + dt * k3, *args)
    return state + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def integrate(
    f: Callable[..., Any], state: Any, dt: float, substeps: int, method: str, *args: Any
) -> Any:
    """Advance ``state`` by ``dt`` with ``substeps`` equal steps of ``method``.

    Args:
        f: ``f(state, *args) -> state_dot``.
        state: (n, d) state.
        dt: Total interval [s] (scalar).
        substeps: Number of substeps, a Python int ≥ 1 (each of length ``dt / substeps``).
        method: ``"rk4"`` or ``"euler"``.
        *args: Extra arguments of ``f``, held constant over the interval.

    Returns:
        (n, d) state after ``dt``.

    Raises:
        ValueError: Unknown ``method`` or ``substeps`` not an int ≥ 1.

    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if isinstance(substeps, bool) or not isinstance(substeps, Integral) or substeps < 1:
        raise ValueError(f"substeps must be an int >= 1, got {substeps!r}")
    step = rk4_step if method == "rk4" else euler_step
    h = dt / substeps
    for _ in range(int(substeps)):
        state = step(f, state, h, *args)
    return state


def integrate_model(
    model: Any, state: Any, dt: float, substeps: int, method: str, *args: Any
) -> Any:
    """:func:`integrate` of ``model.derivative``.

    Args:
        model: A :class:`~auv_marl.dynamics.base.VehicleModel`.
        state: (n, state_dim) state.
        dt: Total interval [s] (scalar).
        substeps: Number of substeps, a Python int ≥ 1.
        method: ``"rk4"`` or ``"euler"``.
        *args: ``(tau, disturbance, current, params, xp)``, held constant over the interval.

    Returns:
        (n, state_dim) state after ``dt``, the values of ``integrate(model.derivative, ...)``.

    Raises:
        ValueError: Unknown ``method`` or ``substeps`` not an int ≥ 1.

    """
    return integrate(model.derivative, state, dt, substeps, method, *args)
