"""Numpy fast paths of the env's hot loop: each equals the generic code it replaces, bit for bit."""


import numpy as np
import pytest

import auv_marl
from auv_marl.envs import core
from auv_marl.world.obstacles import select_nearest


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("shape", [(7, 5), (1, 1), (4, 9), (3, 0)])
@pytest.mark.parametrize("k", [0, 2, 5, 12])
def test_select_nearest_integer_gather_equals_take_along_axis(shape, k):
    """(m, K) inputs take the integer-index gather; a leading batch axis of 1 takes the generic
    ``take_along_axis`` path, with the same values (ties, out-of-range and padded slots)."""
    rng = np.random.default_rng(sum(shape) + k)
    sd = np.round(rng.normal(0.0, 5.0, shape), 0)  # rounded: many ties
    sd[rng.random(shape) < 0.2] = -0.0
    grad = rng.normal(size=shape + (3,))
    fast = select_nearest(sd, grad, k, 4.0, np)
    generic = select_nearest(sd[None], grad[None], k, 4.0, np)
    for a, b in zip(fast, generic, strict=True):
        _same(a, b[0])


@pytest.mark.parametrize("scenario", auv_marl.list_scenarios())
def test_cached_message_index_equals_the_listed_columns(scenario):
    """``core._message_index`` gathers the columns the per-step Python list named."""
    env = auv_marl.make_env(scenario)
    env.reset(seed=0)
    spec, state = env.spec_core, env.core_state
    rows = []
    for group, x, applied in zip(spec.groups, state.groups, state.applied, strict=True):
        model = group.model
        dist = np.zeros((group.count, model.disturbance_dim))
        current = np.ones((group.count, 1)) * state.current
        eta_dot = model.derivative(x, applied, dist, current, group.params_nominal, np)
        width, zero_column = x.shape[-1], x.shape[-1] + eta_dot.shape[-1]
        index = [zero_column if j is None else j for j in group.pose5_index]
        index += [zero_column if j is None else width + j for j in group.pose5_index]
        zero = np.zeros((group.count, 1))
        rows.append(np.concatenate([x, eta_dot, zero], axis=-1)[:, index])
    _same(core.group_messages(spec, state, np), np.concatenate(rows, axis=0))
