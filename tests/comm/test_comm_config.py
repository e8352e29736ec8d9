"""comm.config builds graphs, delays, losses and channels from config mappings; every error
names the key path."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from auv_marl.comm import (
    DELAYS,
    LOSSES,
    BernoulliLoss,
    FixedDelay,
    make_channel,
    make_channels,
    make_graph,
)
from auv_marl.comm.config import construct
from auv_marl.config import ConfigError
from auv_marl.scenario import ChannelConfig, CommSpec


def test_graph_forms():
    chain = make_graph({"type": "chain", "weight": 2.0, "pinned": [1]}, 3)
    np.testing.assert_array_equal(chain.pinning, [2.0, 0.0, 0.0])
    assert list(chain.in_neighbors(2)) == [1]
    assert np.all(make_graph({"type": "star"}, 4).pinning > 0)
    adjacency = [[0, 1], [1, 0]]
    graph = make_graph({"adjacency": adjacency, "pinning": [1, 0]}, 2)
    np.testing.assert_array_equal(graph.adjacency, adjacency)


@pytest.mark.parametrize(("spec", "needles"), [
    ({"type": "tree"}, ["g.type", "tree"]),
    ({"type": "chain", "wieght": 1.0}, ["g.wieght"]),
    ({"type": "chain", "pinned": [5]}, ["g.pinned", "5"]),
    ({"type": "chain", "pinned": "some"}, ["g.pinned"]),
    ({"type": "star", "pinned": [1]}, ["g.pinned", "star"]),
    ({"adjacency": [[0, 1], [1, 0]]}, ["g.pinning", "required"]),
    ({"adjacency": [[0, 1], [1, 0]], "pinning": [1, 0], "extra": 1}, ["g.extra"]),
    ({"adjacency": [[0, 1], [1, 0]], "pinning": [1, 0]}, ["g:", "2 followers", "3"]),
])
def test_graph_errors_name_the_key(spec, needles):
    with pytest.raises(ConfigError) as caught:
        make_graph(spec, 3, "g")
    for needle in needles:
        assert needle in str(caught.value)


def test_construct_builds_and_names_bad_keys():
    assert construct(DELAYS, {"type": "fixed", "n_steps": 2}, "d") == FixedDelay(n_steps=2)
    assert construct(LOSSES, {"type": "bernoulli", "p": 0.1}, "l") == BernoulliLoss(p=0.1)
    for spec, needle in [({"n_steps": 1}, "d: expected a mapping with a 'type' key"),
                         ({"type": "warp"}, "d.type: unknown 'warp'"),
                         ({"type": "fixed", "steps": 1}, "d.steps: unknown key for 'fixed'"),
                         ({"type": "fixed", "n_steps": -1}, "d: ")]:
        with pytest.raises(ConfigError) as caught:
            construct(DELAYS, spec, "d")
        assert needle in str(caught.value)


def test_make_channels_builds_every_channel_in_order():
    comm = CommSpec(channels=(
        ChannelConfig(name="position", delay={"type": "fixed", "n_steps": 1}),
        ChannelConfig(name="velocity", loss={"type": "bernoulli", "p": 0.2}, range_limit=50.0,
                      cost_per_transmission=0.5),
    ))
    first, second = make_channels(comm, 3, 0.1, 10)
    assert (first.name, second.name) == ("position", "velocity")
    assert first.delay == FixedDelay(n_steps=1) and first.range_limit == np.inf
    assert second.loss == BernoulliLoss(p=0.2) and second.range_limit == 50.0
    assert second.cost_per_transmission == 0.5 and first.payload_dim == 10


@pytest.mark.parametrize(("change", "needle"), [
    ({"loss": {"type": "bernoulli", "p": 2.0}}, "comm.channels[1].loss"),
    ({"loss": {"type": "bernoulli", "q": 0.1}}, "comm.channels[1].loss.q"),
    ({"delay": {"type": "fixed"}}, "comm.channels[1].delay"),
    ({"graph": {"type": "ring", "pinned": [0]}}, "comm.channels[1].graph.pinned"),
    ({"range_limit": -1.0}, "comm.channels[1]:"),
])
def test_channel_errors_name_the_key_path(change, needle):
    comm = CommSpec(channels=(ChannelConfig(name="a"),
                              dataclasses.replace(ChannelConfig(name="b"), **change)))
    with pytest.raises(ConfigError) as caught:
        make_channels(comm, 3, 0.1, 10)
    assert needle in str(caught.value)


def test_make_channel_default_path():
    with pytest.raises(ConfigError, match=r"^channel\.loss"):
        make_channel(ChannelConfig(loss={"type": "nope"}), 2, 0.1, 10)
