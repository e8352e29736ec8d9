import math

import numpy as np
import pytest

from auv_marl.comm import (
    NEVER_AGE,
    AcousticDelay,
    BernoulliLoss,
    ChannelNoise,
    ChannelSpec,
    ChannelState,
    FixedDelay,
    GilbertElliottLoss,
    Graph,
    NetworkSpec,
    RandomDelay,
    TimeVaryingDelay,
    channel_step,
    init_channel_state,
    init_network_state,
    message_age,
    network_step,
    sample_channel_noise,
    sample_network_noise,
    transmission_cost,
)

PAIR = Graph.star_from_leader(1)  # two nodes, one link 1 <- 0


def quiet_noise(n, delay_u=0.0, loss_u=0.99):
    """Noise that keeps every message (for p < 0.99) with delay_u per link."""
    return ChannelNoise(np.full((n, n), delay_u), np.full((2, n, n), loss_u))


def run(spec, transmits, payloads=None, positions=None, noises=None, dt=0.5, state=None):
    """Step a channel through scripted inputs; return the state after every step."""
    n = spec.n_nodes
    state = init_channel_state(spec, n, np, dt=dt) if state is None else state
    positions = np.zeros((n, 3)) if positions is None else positions
    states = []
    for k, transmit in enumerate(transmits):
        payload = np.full((n, spec.payload_dim), float(k)) if payloads is None else payloads[k]
        noise = quiet_noise(n) if noises is None else noises[k]
        state = channel_step(spec, state, k, dt, np.asarray(transmit), payload, positions, noise)
        states.append(state)
    return states


@pytest.mark.parametrize("d", [0, 1, 3])
def test_fixed_delay_arrives_exactly_after_d_steps(d):
    spec = ChannelSpec("state", PAIR, 1, delay=FixedDelay(d))
    transmits = [[True, False]] + [[False, False]] * 6
    states = run(spec, transmits)
    for k, state in enumerate(states):
        arrived = k >= d
        assert state.held_send_step[1, 0] == (0 if arrived else -1), k
        assert state.deliveries[1, 0] == int(arrived), k
        assert state.held_payload[1, 0, 0] == 0.0
    assert states[0].flight_payload.shape[2] == d + 1  # S = max delay + 1


def test_time_varying_delay_arrivals():
    delay = TimeVaryingDelay(1.0, 1.0, math.pi / 2, start_time=4.0)
    spec = ChannelSpec("position", PAIR, 1, delay=delay)
    dt, n_steps = 0.5, 40
    d = [int(delay.steps(k * dt, dt, np.zeros(1), np.zeros(1), np)[0]) for k in range(n_steps)]
    assert set(d[8:]) == {0, 1, 2} and set(d[:8]) == {0}
    states = run(spec, [[True, False]] * n_steps, dt=dt)
    prev_deliveries = 0
    for k, state in enumerate(states):
        arrivals = [s for s in range(k + 1) if s + d[s] == k]
        assert state.deliveries[1, 0] - prev_deliveries == len(arrivals), k
        prev_deliveries = state.deliveries[1, 0]
        visible = [s for s in range(k + 1) if s + d[s] <= k]
        assert state.held_send_step[1, 0] == max(visible), k
        assert state.held_payload[1, 0, 0] == float(max(visible))
        assert message_age(state, k)[1, 0] <= 2  # bounded delay: m = 0, M = 2


def test_out_of_order_arrival_never_overwrites_newer():
    # message 0 takes 3 steps, message 1 takes 0 steps: 1 arrives first, 0 arrives late
    spec = ChannelSpec("state", PAIR, 2, delay=RandomDelay(0, 3))
    noises = [quiet_noise(2, 0.99), quiet_noise(2, 0.0)] + [quiet_noise(2)] * 5
    transmits = [[True, False], [True, False]] + [[False, False]] * 5
    payloads = [np.array([[10.0, 11.0], [0.0, 0.0]]), np.array([[20.0, 21.0], [0.0, 0.0]])]
    payloads += [np.full((2, 2), -5.0)] * 5  # not transmitted, must never appear
    states = run(spec, transmits, payloads, noises=noises)
    assert states[0].held_send_step[1, 0] == -1
    for k in range(1, 7):
        assert states[k].held_send_step[1, 0] == 1
        np.testing.assert_array_equal(states[k].held_payload[1, 0], [20.0, 21.0])
    assert states[2].deliveries[1, 0] == 1
    assert states[3].deliveries[1, 0] == 2  # the late one is delivered, but not held
    assert message_age(states[6], 6)[1, 0] == 5
    assert not (states[6].flight_send_step >= 0).any()  # buffer drained


def test_hold_persists_between_messages():
    spec = ChannelSpec("state", PAIR, 1, delay=FixedDelay(1))
    transmits = [[k in (0, 5), False] for k in range(9)]
    states = run(spec, transmits)
    held = [int(s.held_send_step[1, 0]) for s in states]
    assert held == [-1, 0, 0, 0, 0, 0, 5, 5, 5]
    ages = [int(message_age(s, k)[1, 0]) for k, s in enumerate(states)]
    assert ages == [NEVER_AGE, 1, 2, 3, 4, 5, 1, 2, 3]
    assert message_age(states[0], 0)[0, 1] == NEVER_AGE  # not a link


def test_lost_message_never_arrives_and_bernoulli_rate():
    p, n_steps = 0.3, 3000
    spec = ChannelSpec("state", PAIR, 1, delay=FixedDelay(2), loss=BernoulliLoss(p))
    rng = np.random.default_rng(3)
    noises = [sample_channel_noise(rng, 2) for _ in range(n_steps)]
    states = run(spec, [[True, False]] * n_steps, noises=noises)
    lost_at = {k for k in range(n_steps) if noises[k].loss[1, 1, 0] < p}
    seen = {int(s.held_send_step[1, 0]) for s in states} - {-1}
    assert seen.isdisjoint(lost_at)
    assert seen == set(range(n_steps - 2)) - lost_at  # all others arrive (last two in flight)
    final = states[-1]
    assert final.lost[1, 0] == len(lost_at)
    in_flight = int((final.flight_send_step[1, 0] >= 0).sum())
    assert in_flight == len({n_steps - 2, n_steps - 1} - lost_at)
    assert final.deliveries[1, 0] + final.lost[1, 0] + in_flight == n_steps
    tolerance = 4 * math.sqrt(p * (1 - p) / n_steps)
    assert abs(final.lost[1, 0] / n_steps - p) < tolerance


def test_gilbert_elliott_channel_loses_in_bursts():
    spec = ChannelSpec("state", PAIR, 1, loss=GilbertElliottLoss(0.05, 0.25))
    rng = np.random.default_rng(11)
    n_steps = 3000
    noises = [sample_channel_noise(rng, 2) for _ in range(n_steps)]
    states = run(spec, [[True, False]] * n_steps, noises=noises)
    lost = np.diff([0] + [int(s.lost[1, 0]) for s in states]).astype(bool)
    bad = np.array([bool(s.link_bad[1, 0]) for s in states])
    np.testing.assert_array_equal(lost, bad)
    assert not states[-1].link_bad[0, 1]  # non-links keep a clean state
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate([[0], lost, [0]]).astype(int))))[::2]
    assert 2.5 < runs.mean() < 6.0  # mean burst 1 / p_bad_to_good = 4


def test_counts_exact_on_scripted_pattern():
    graph = Graph.complete(3, pinned=(1,))  # nodes 0..3
    receive = graph.receive_matrix
    spec = ChannelSpec("state", graph, 1, delay=FixedDelay(1), loss=BernoulliLoss(0.5))
    rng = np.random.default_rng(5)
    n_steps, n = 12, 4
    transmit = rng.random((n_steps, n)) < 0.5
    drop = rng.random((n_steps, n, n)) < 0.3
    noises = [
        ChannelNoise(
            np.zeros((n, n)), np.stack([np.full((n, n), 0.5), np.where(drop[k], 0.1, 0.9)])
        )
        for k in range(n_steps)
    ]
    final = run(spec, transmit, noises=noises)[-1]
    sent = transmit[:, None, :] & receive[None]
    np.testing.assert_array_equal(final.transmissions, transmit.sum(axis=0))
    np.testing.assert_array_equal(final.lost, (sent & drop).sum(axis=0))
    delivered = (sent & ~drop)[:-1].sum(axis=0)  # delay 1: the last step is still in flight
    np.testing.assert_array_equal(final.deliveries, delivered)
    assert final.transmissions.sum() > 0 and final.lost.sum() > 0
    assert final.deliveries[0].sum() == 0 and final.lost[0].sum() == 0  # leader listens to none
    np.testing.assert_allclose(transmission_cost(spec, final), 0.0)
    costly = ChannelSpec("state", graph, 1, cost_per_transmission=0.25)
    np.testing.assert_allclose(transmission_cost(costly, final), 0.25 * transmit.sum(axis=0))


def test_sender_side_hold():
    spec = ChannelSpec("state", PAIR, 1)
    states = run(spec, [[False, True], [False, False], [True, False]])
    assert states[1].sent_step.tolist() == [-1, 0]
    assert states[2].sent_step.tolist() == [2, 0]
    assert states[2].sent_payload[:, 0].tolist() == [2.0, 0.0]
    assert states[2].transmissions.tolist() == [1, 1]
    assert states[2].deliveries.sum() == 1  # node 0 <- 1 is not a link


def test_range_limit():
    spec = ChannelSpec("state", Graph.star_from_leader(2), 1, range_limit=5.0)
    positions = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0], [0.0, 0.0, -5.1]])
    final = run(spec, [[True, False, False]], positions=positions)[-1]
    assert final.deliveries[1, 0] == 1 and final.held_send_step[1, 0] == 0  # exactly 5 m
    assert final.lost[2, 0] == 1 and final.held_send_step[2, 0] == -1


def test_max_age_drops_old_messages():
    spec = ChannelSpec("state", PAIR, 1, delay=RandomDelay(0, 5), max_age_steps=2)
    assert spec.buffer_slots() == 3
    u_for = {2: 2.5 / 6, 3: 3.5 / 6}  # RandomDelay(0, 5): floor(6 u)
    noises = [quiet_noise(2, u_for[3]), quiet_noise(2, u_for[2])] + [quiet_noise(2)] * 4
    states = run(spec, [[True, False], [True, False]] + [[False, False]] * 4, noises=noises)
    assert states[0].lost[1, 0] == 1  # delay 3 > max_age 2
    assert states[2].held_send_step[1, 0] == -1
    assert states[3].held_send_step[1, 0] == 1  # delay 2 arrives at 1 + 2
    assert states[-1].deliveries[1, 0] == 1 and states[-1].lost[1, 0] == 1


def test_acoustic_delay_through_channel():
    spec = ChannelSpec("state", PAIR, 1, delay=AcousticDelay(1500.0), range_limit=4000.0)
    dt = 0.5
    assert spec.buffer_slots(dt) == 7
    positions = np.array([[0.0, 0.0, 0.0], [1501.0, 0.0, 0.0]])  # 1.0007 s: 3 steps
    states = run(spec, [[True, False]] + [[False, False]] * 4, positions=positions, dt=dt)
    assert [int(s.held_send_step[1, 0]) for s in states] == [-1, -1, -1, 0, 0]
    with pytest.raises(ValueError, match="no finite bound"):
        init_channel_state(ChannelSpec("c", PAIR, 1, delay=AcousticDelay()), dt=dt)
    with pytest.raises(ValueError, match="no finite bound"):
        init_channel_state(spec)  # dt missing
    assert init_channel_state(spec, dt=dt).buffer_slots == 7


def test_validation_errors():
    with pytest.raises(ValueError, match="payload_dim"):
        ChannelSpec("state", PAIR, 0)
    with pytest.raises(ValueError, match="name"):
        ChannelSpec("", PAIR, 1)
    with pytest.raises(ValueError, match="max_age_steps"):
        ChannelSpec("state", PAIR, 1, max_age_steps=-1)
    with pytest.raises(ValueError, match="n_nodes=3 but the graph has 2"):
        init_channel_state(ChannelSpec("state", PAIR, 1), 3)
    spec = ChannelSpec("state", PAIR, 2)
    state = init_channel_state(spec)
    with pytest.raises(ValueError, match=r"payloads has shape \(2, 3\), expected \(2, 2\)"):
        channel_step(
            spec, state, 0, 0.1, np.ones(2, bool), np.ones((2, 3)), np.zeros((2, 3)), quiet_noise(2)
        )
    with pytest.raises(ValueError, match="ChannelState.lost"):
        ChannelState(**{**state.__dict__, "lost": np.zeros((3, 3), np.int32)})


def test_same_seed_same_sequence():
    spec = ChannelSpec(
        "state", Graph.ring(4), 2, delay=RandomDelay(0, 3), loss=GilbertElliottLoss(0.1, 0.3)
    )

    def rollout(seed):
        rng = np.random.default_rng(seed)
        state = init_channel_state(spec)
        out = []
        for k in range(60):
            transmit = rng.random(5) < 0.6
            payloads, positions = rng.normal(size=(5, 2)), rng.normal(size=(5, 3))
            state = channel_step(
                spec, state, k, 0.1, transmit, payloads, positions, sample_channel_noise(rng, 5)
            )
            out.append(state)
        return out

    a, b, c = rollout(1), rollout(1), rollout(2)
    for sa, sb in zip(a, b, strict=True):
        for name, value in sa.__dict__.items():
            np.testing.assert_array_equal(value, getattr(sb, name))
    assert not np.array_equal(a[-1].deliveries, c[-1].deliveries)


def test_two_channel_network_spec_lmi(lmi_laplacians):
    """[LMI]: separate position/velocity topologies with their own time-varying delays."""
    lap = lmi_laplacians
    tau_p = TimeVaryingDelay(1.0, 1.0, math.pi / 2, start_time=4.0)
    tau_v = TimeVaryingDelay(1.0, 1.0, math.pi / 2, -math.pi / 2, start_time=4.0)
    net = NetworkSpec(
        (
            ChannelSpec("position", Graph.from_laplacian(lap["L_p"], lap["L_p0"]), 3, tau_p),
            ChannelSpec("velocity", Graph.from_laplacian(lap["L_v"], lap["L_v0"]), 3, tau_v),
        )
    )
    assert net.names == ("position", "velocity") and net.n_nodes == 6
    for c in net.channels:
        c.graph.require_spanning_tree(f"channel {c.name!r}")
    rng = np.random.default_rng(0)
    dt, n = 0.5, 6
    states = init_network_state(net, dt=dt)
    ones = np.ones(n, dtype=bool)
    for k in range(40):
        payloads = {"position": np.full((n, 3), k), "velocity": np.full((n, 3), -k)}
        states = network_step(
            net,
            states,
            k,
            dt,
            {"position": ones, "velocity": ones},
            payloads,
            np.zeros((n, 3)),
            sample_network_noise(rng, net),
        )
        for name, channel in zip(net.names, net.channels, strict=True):
            receive = channel.graph.receive_matrix
            age = message_age(states[name], k)[receive]
            assert age.max() <= 2, (name, k)  # m = 0, M = 2
            if k < 8:
                assert (age == 0).all()  # no delay before t = 4 s
    held = states["velocity"].held_payload
    assert held[1, 3, 0] <= 0 and held[0].sum() == 0
    with pytest.raises(ValueError, match="repeats"):
        NetworkSpec((net.channels[0], net.channels[0]))
    with pytest.raises(KeyError, match="no channel 'state'"):
        net.channel("state")
    with pytest.raises(ValueError, match="transmit has channels"):
        network_step(
            net,
            states,
            40,
            dt,
            {"position": ones},
            payloads,
            np.zeros((n, 3)),
            sample_network_noise(rng, net),
        )
