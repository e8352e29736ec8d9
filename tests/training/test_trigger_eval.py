"""Scripted broadcast triggers and the trigger comparison."""

import math

import numpy as np
import pytest

import auv_marl
from auv_marl.baselines.broadcast_triggers import TriggeredPolicy, parse_trigger
from auv_marl.evaluation.triggers import dominated_by, evaluate
from auv_marl.rollout import run_episode


def _run(trigger, seed=5, steps=120):
    env = auv_marl.make_env("training_small", max_steps=steps)
    return run_episode(env, TriggeredPolicy(trigger), seed)


def test_periodic_trigger_rate_is_exact():
    metrics = _run("periodic:4")
    assert metrics["transmission_rate"] == pytest.approx(0.25, abs=1 / 120)
    assert _run("always")["transmission_rate"] == 1.0


def test_deviation_trigger_saves_messages_at_small_accuracy_cost():
    """A rate over 10 seeds: one episode's RMSE ratio ranges 1.00–1.28 (seed 0 is the worst)."""
    ratios = []
    for seed in range(10):
        always, et, silent = (_run(t, seed) for t in ("always", "et:0.1", "periodic:1000"))
        ratios.append((et["transmission_rate"] / always["transmission_rate"],
                       et["formation_rmse"] / always["formation_rmse"],
                       silent["formation_rmse"] / always["formation_rmse"]))
    messages, accuracy, silence = np.array(ratios).T
    assert np.all(messages < 0.4), messages
    assert np.sum(accuracy < 1.2) >= 8 and np.median(accuracy) < 1.1, accuracy
    assert np.all(silence > 1.5), "without broadcasts the chain's downstream agents lose the leader"


def test_trigger_specs_are_validated():
    assert parse_trigger("et:0.2") == ("deviation", 0.2)
    for bad in ("periodic:0", "et:-1", "sometimes"):
        with pytest.raises(ValueError, match="trigger"):
            parse_trigger(bad)


def test_evaluate_reports_confidence_intervals_and_domination():
    calls = []
    result = evaluate("training_small", ["always", "periodic:2"], episodes=2, seed=0,
                      progress=lambda *call: calls.append(call))
    assert calls == [("always", 1, 2), ("always", 2, 2), ("periodic:2", 1, 2),
                     ("periodic:2", 2, 2)], "one progress call per finished episode"
    for name in ("always", "periodic:2"):
        r = result["triggers"][name]
        assert r["episodes"] == 2 and math.isfinite(r["formation_rmse"]["ci95"])
    fake = {
        "a": {"transmission_rate": {"mean": 0.5, "ci95": 0.01},
              "formation_rmse": {"mean": 2.0, "ci95": 0.01}},
        "b": {"transmission_rate": {"mean": 0.2, "ci95": 0.01},
              "formation_rmse": {"mean": 1.0, "ci95": 0.01}},
    }
    assert dominated_by(fake) == {"a": ["b"], "b": []}
