"""Communication through the env: a message exists only if sent, arrives after the link delay,
is held between messages (zero-order hold) and carries its age."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import auv_marl
from auv_marl.envs.layout import observation_slices

K_TX = 3  # the step at which auv_1 transmits


def _chain_env(delay: dict | None = None, loss: dict | None = None):
    """training_small (chain leader → auv_1 → auv_2 → auv_3), optionally with another delay
    or loss model on its channel."""
    base = auv_marl.load_scenario("training_small")
    channel = base.comm.channels[0]
    changes = {}
    if delay is not None:
        changes["delay"] = delay
    if loss is not None:
        changes["loss"] = loss
    channel = dataclasses.replace(channel, **changes)
    scenario = dataclasses.replace(base, comm=dataclasses.replace(base.comm, channels=(channel,)))
    env = auv_marl.make_env(scenario)
    env.reset(seed=3)
    return env


def _action(env, agent, transmit):
    x = np.zeros(env.action_space(agent).shape, np.float32)
    x[-1] = 1.0 if transmit else -1.0
    return x


def _record(env, steps, transmit_at):
    """Run ``steps`` steps in which only auv_1 transmits, at the steps in ``transmit_at``.

    Returns per state step k: (auv_2's held message from auv_1 (valid, age, payload),
    auv_1's message row [x, y, z, θ, ψ] at k, auv_2's observation).
    """
    log = []
    for _ in range(steps):
        k = env.core_state.step
        view = env.local_views()["auv_2"].messages["state"]
        (slot,) = np.flatnonzero(view.senders == 1)
        auv_1 = env.local_views()["auv_1"]
        log.append(dict(k=k, valid=bool(view.valid[slot]), age=int(view.age_steps[slot]),
                        payload=view.payload[slot].copy(),
                        pose=np.concatenate([auv_1.position, [0.0, auv_1.heading]]),
                        obs=env.local_views()["auv_2"].observation.copy()))
        env.step({a: _action(env, a, a == "auv_1" and k in transmit_at) for a in env.agents})
    return log


def test_auv_2_listens_to_auv_1_only():
    env = _chain_env()
    views = env.local_views()
    assert list(views["auv_1"].messages["state"].senders) == [0]  # the leader
    assert list(views["auv_2"].messages["state"].senders) == [1]
    assert list(views["auv_3"].messages["state"].senders) == [2]


@pytest.mark.parametrize("delay_steps", [0, 1, 3])
def test_message_arrives_after_the_link_delay_and_is_held_with_its_age(delay_steps):
    """Timing of core.py: the transmit decision at step k broadcasts the state at k + 1
    (send step k + 1); with link delay d it is in the observation at k + 1 + d, age d."""
    env = _chain_env(delay={"type": "fixed", "n_steps": delay_steps}, loss={"type": "none"})
    log = _record(env, 14, transmit_at={K_TX})
    sent = K_TX + 1
    arrival = sent + delay_steps
    assert [r["valid"] for r in log] == [r["k"] >= arrival for r in log]  # not before, then held
    for r in log[arrival:]:
        assert r["age"] == r["k"] - sent  # age counts steps since it was sent
        np.testing.assert_allclose(r["payload"][:5], log[sent]["pose"])  # auv_1's sent state
    assert log[arrival]["age"] == delay_steps
    # the observation's neighbour slot shows it too: valid flag and scaled age
    slot0 = observation_slices(env.spec_core)["neighbors"].start  # fields: pos 3, vel 3, age, valid
    age_index, valid_index = slot0 + 6, slot0 + 7
    age_scale = env.scenario.sensing.age_scale
    for r in log:
        assert r["obs"][valid_index] == float(r["valid"])
        assert r["obs"][age_index] == pytest.approx(r["age"] / age_scale if r["valid"] else 0.0)


def test_training_small_one_step_delay_message_arrives_one_step_later_with_age_1():
    """training_small's own channel (chain, 1-step delay; loss switched off): auv_1 transmits in
    the step k → k + 1; auv_2 sees that message one step later, at k + 2, with age 1."""
    env = _chain_env(loss={"type": "none"})
    assert env.scenario.comm.channels[0].delay == {"type": "fixed", "n_steps": 1}
    log = _record(env, 8, transmit_at={K_TX})
    assert not any(r["valid"] for r in log[: K_TX + 2])  # not before
    assert log[K_TX + 2]["valid"] and log[K_TX + 2]["age"] == 1
    np.testing.assert_allclose(log[K_TX + 2]["payload"][:5], log[K_TX + 1]["pose"])
    # auv_3 (one more hop) hears nothing: auv_2 never transmitted
    assert not env.local_views()["auv_3"].messages["state"].valid.any()


def test_a_new_message_replaces_the_held_one():
    env = _chain_env(delay={"type": "none"}, loss={"type": "none"})
    log = _record(env, 12, transmit_at={2, 7})
    np.testing.assert_allclose(log[6]["payload"][:5], log[3]["pose"])
    assert log[6]["age"] == 3
    np.testing.assert_allclose(log[8]["payload"][:5], log[8]["pose"])
    assert log[8]["age"] == 0
    assert not np.allclose(log[3]["pose"], log[8]["pose"])  # auv_1 moved in between


def test_no_transmission_no_message():
    env = _chain_env(loss={"type": "none"})
    log = _record(env, 20, transmit_at=set())
    assert not any(r["valid"] for r in log)
    assert env.episode_metrics()["transmissions"] == 0


def test_lost_messages_never_arrive():
    env = _chain_env(delay={"type": "none"}, loss={"type": "bernoulli", "p": 1.0})
    log = _record(env, 10, transmit_at=set(range(10)))
    assert not any(r["valid"] for r in log)
    assert env.episode_metrics()["transmissions"] == 10  # sent (and costed) all the same
