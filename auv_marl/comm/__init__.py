"""Acoustic communication network: graphs, delays, losses and channels as pure transitions.

Node 0 is the leader (real or virtual), nodes ``1..N`` the followers; links ``i <- j`` mean
node ``i`` receives node ``j``. See :mod:`auv_marl.comm.network` for the step semantics.
"""

from auv_marl.comm.config import (
    DELAYS,
    LOSSES,
    make_channel,
    make_channels,
    make_graph,
)
from auv_marl.comm.delay import (
    MAX_DELAY_STEPS,
    AcousticDelay,
    DelayModel,
    FixedDelay,
    NoDelay,
    RandomDelay,
    TimeVaryingDelay,
)
from auv_marl.comm.graph import Graph
from auv_marl.comm.loss import BernoulliLoss, GilbertElliottLoss, LossModel, NoLoss
from auv_marl.comm.multi import (
    NetworkSpec,
    init_network_state,
    network_step,
    sample_network_noise,
    sample_network_noise_jax,
)
from auv_marl.comm.network import (
    NEVER_AGE,
    ChannelNoise,
    ChannelSpec,
    ChannelState,
    channel_step,
    ideal_channel_step,
    init_channel_state,
    message_age,
    register_jax_pytrees,
    sample_channel_noise,
    sample_channel_noise_jax,
    transmission_cost,
)

__all__ = [
    "DELAYS",
    "LOSSES",
    "MAX_DELAY_STEPS",
    "NEVER_AGE",
    "AcousticDelay",
    "BernoulliLoss",
    "ChannelNoise",
    "ChannelSpec",
    "ChannelState",
    "DelayModel",
    "FixedDelay",
    "GilbertElliottLoss",
    "Graph",
    "LossModel",
    "NetworkSpec",
    "NoDelay",
    "NoLoss",
    "RandomDelay",
    "TimeVaryingDelay",
    "channel_step",
    "ideal_channel_step",
    "init_channel_state",
    "init_network_state",
    "make_channel",
    "make_channels",
    "make_graph",
    "message_age",
    "register_jax_pytrees",
    "network_step",
    "sample_channel_noise",
    "sample_channel_noise_jax",
    "sample_network_noise",
    "sample_network_noise_jax",
    "transmission_cost",
]
