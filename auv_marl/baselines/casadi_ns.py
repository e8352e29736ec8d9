"""A thin CasADi array namespace, so the plant's model function is the MPC's prediction model.

DESIGN principle 1: vehicle models are pure functions written against an array namespace
``xp``.  The kinematic AUV (``auv_marl/dynamics/kinematic.py``) uses only ``xp.cos``,
``xp.sin``, ``xp.stack(list, axis=-1)`` and batched column reads ``state[:, k]``.  CasADi
``SX``/``MX`` matrices support ``M[:, k]`` directly, so a state of shape ``(n, d)`` is simply
an ``n × d`` CasADi matrix; the OCP uses ``n = 1`` (one vehicle, one row) through
:func:`casadi_model_rhs`, which transposes between CasADi's column convention and the model's
row convention.  ``stack(..., axis=-1)`` of ``n × 1`` columns is ``horzcat``; ``axis=0`` of
rows is ``vertcat``.

Only the operations the dynamics modules need are provided; anything else raises
``AttributeError`` naming the missing operation, so a model that grows a new operation fails
loudly here instead of silently diverging from the plant.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np


class CasadiNamespace:
    """Array-API subset over CasADi symbols (``SX``/``MX``/``DM``), row-batched like numpy."""

    pi = np.pi
    inf = np.inf

    @staticmethod
    def asarray(x: Any, dtype: Any = None) -> Any:
        """CasADi values pass through; numbers and numpy arrays become ``DM``."""
        del dtype
        if isinstance(x, (ca.SX, ca.MX, ca.DM)):
            return x
        return ca.DM(np.asarray(x, dtype=float))

    @staticmethod
    def stack(arrays: list, axis: int = 0) -> Any:
        """Stack ``n × 1`` columns (``axis=-1``/``1``) or ``1 × m`` rows (``axis=0``)."""
        if axis in (-1, 1):
            return ca.horzcat(*arrays)
        if axis == 0:
            return ca.vertcat(*arrays)
        raise ValueError(f"CasadiNamespace.stack: axis {axis} unsupported (2-D only)")

    @staticmethod
    def concatenate(arrays: list, axis: int = 0) -> Any:
        """Concatenate 2-D CasADi matrices along rows (0) or columns (-1/1)."""
        return CasadiNamespace.stack(arrays, axis)

    cos = staticmethod(ca.cos)
    sin = staticmethod(ca.sin)
    tan = staticmethod(ca.tan)
    arctan2 = staticmethod(ca.atan2)
    sqrt = staticmethod(ca.sqrt)
    exp = staticmethod(ca.exp)
    tanh = staticmethod(ca.tanh)
    abs = staticmethod(ca.fabs)
    sign = staticmethod(ca.sign)
    maximum = staticmethod(ca.fmax)
    minimum = staticmethod(ca.fmin)

    @staticmethod
    def zeros_like(x: Any) -> Any:
        """Zeros of the same shape as ``x``."""
        return ca.DM.zeros(x.shape[0], x.shape[1])

    @staticmethod
    def where(cond: Any, a: Any, b: Any) -> Any:
        """Elementwise ``if_else`` (both branches evaluated, as in numpy)."""
        return ca.if_else(cond, a, b)


CASADI_NS = CasadiNamespace()


def casadi_model_rhs(model: Any, params: Any) -> Callable[[Any, Any, Any], Any]:
    """Continuous-time right-hand side ``f(x, u, w)`` for one vehicle, as CasADi columns.

    Args:
        model: A :class:`~auv_marl.dynamics.base.VehicleModel` (its ``derivative`` is called
            unchanged with ``xp = CASADI_NS``).
        params: The *nominal* parameters of the vehicle's group.

    Returns:
        ``f(x, u, w)`` with ``x`` (state_dim × 1), ``u`` (input_dim × 1), ``w``
        (disturbance_dim × 1, the nominal disturbance, normally zero) → (state_dim × 1).
        The water current is zero in the nominal prediction model.

    """

    def rhs(x: Any, u: Any, w: Any) -> Any:
        current = ca.DM.zeros(1, 3)
        row = model.derivative(x.T, u.T, w.T, current, params, CASADI_NS)
        return row.T

    return rhs


def rk4_step(rhs: Callable[[Any, Any, Any], Any], x: Any, u: Any, w: Any, h: float) -> Any:
    """One classical RK4 step of ``ẋ = rhs(x, u, w)`` with ``u``, ``w`` held over ``h``."""
    k1 = rhs(x, u, w)
    k2 = rhs(x + 0.5 * h * k1, u, w)
    k3 = rhs(x + 0.5 * h * k2, u, w)
    k4 = rhs(x + h * k3, u, w)
    return x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)


class BufferedFunction:
    """A CasADi ``Function`` evaluated in place on preallocated numpy arrays.

    ``Function.call`` from Python converts every argument to a ``DM`` and every result back
    (tens of µs per argument, measured in docs/baselines/empc.md); a ``FunctionBuffer`` reads
    and writes numpy memory directly.  ``inputs[i]`` / ``outputs[i]`` are flat float64 arrays
    of each argument's / result's ``numel``, owned by this object: write the inputs in place
    (``f.inputs[0][:] = x``), call :meth:`evaluate`, read the outputs (copy what you keep:
    the next evaluation overwrites them).

    Args:
        function: The CasADi function (dense arguments and results).

    """

    def __init__(self, function: ca.Function) -> None:
        sparse = [f"input {i}" for i in range(function.n_in())
                  if not function.sparsity_in(i).is_dense()]
        sparse += [f"output {i}" for i in range(function.n_out())
                   if not function.sparsity_out(i).is_dense()]
        if sparse:
            raise ValueError(f"BufferedFunction {function.name()!r}: {', '.join(sparse)} "
                             "not dense (the buffers are flat dense arrays)")
        self.function = function
        self.inputs = [np.zeros(function.numel_in(i)) for i in range(function.n_in())]
        self.outputs = [np.zeros(function.numel_out(i)) for i in range(function.n_out())]
        self._buffer, self._evaluate = function.buffer()
        for i, array in enumerate(self.inputs):
            self._buffer.set_arg(i, memoryview(array))
        for i, array in enumerate(self.outputs):
            self._buffer.set_res(i, memoryview(array))

    def evaluate(self) -> list[np.ndarray]:
        """Evaluate on the current inputs; returns the output arrays (overwritten next time)."""
        self._evaluate()
        return self.outputs

    def stats(self) -> dict:
        """The function's statistics for the last evaluation (``Function.stats``)."""
        return self._buffer.stats()
