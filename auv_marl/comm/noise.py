"""Per-step channel noise: the uniform samples that make a channel step deterministic.

The caller owns randomness: it draws a :class:`ChannelNoise` per channel and step (numpy
``Generator`` or JAX PRNG key) and passes it in, so the same noise gives the same channel
trajectory under numpy and JAX.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np


class ChannelNoise(NamedTuple):
    """Uniform U[0, 1) samples that drive one channel step (a JAX pytree).

    Attributes:
        delay: ``(n, n)`` per-link samples for the delay model.
        loss: ``(2, n, n)`` per-link samples for the loss model (transition, loss draw).

    """

    delay: Any
    loss: Any


def sample_channel_noise(rng: np.random.Generator, n_nodes: int) -> ChannelNoise:
    """Draw one step of channel noise from a numpy ``Generator`` (float64)."""
    return ChannelNoise(rng.random((n_nodes, n_nodes)), rng.random((2, n_nodes, n_nodes)))


def sample_channel_noise_jax(key: Any, n_nodes: int) -> ChannelNoise:
    """Draw one step of channel noise from a JAX PRNG key (default float dtype).

    One ``jax.random.uniform`` draw of shape ``(3, n, n)``: slice 0 is the delay noise,
    slices 1–2 the loss noise. ``n_nodes`` must be static under ``jit``.
    """
    import jax

    u = jax.random.uniform(key, (3, n_nodes, n_nodes))
    return ChannelNoise(u[0], u[1:])
