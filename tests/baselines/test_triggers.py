"""Trigger rules ([EMPC] eq. 27–29): first step fires, σ ≤ inter-event ≤ T, thresholds."""

import numpy as np
import pytest

from auv_marl.baselines.triggers import (
    DeviationTrigger,
    PeriodicTrigger,
    RelativeThresholdTrigger,
    rho,
)


def _fire_steps(rule, deviations, external=None):
    external = external or [False] * len(deviations)
    return [k for k, (d, e) in enumerate(zip(deviations, external)) if rule.decide(k, d, 1.0, e)]


def test_periodic_every_period():
    assert _fire_steps(PeriodicTrigger(3), [0.0] * 10) == [0, 3, 6, 9]
    with pytest.raises(ValueError):
        PeriodicTrigger(0)


def test_deviation_threshold_is_rho_sigma():
    rule = DeviationTrigger(c0=0.05, a=2.0, sigma=0.5, horizon=2.0, dt=0.1)
    assert rule.threshold == pytest.approx(0.05 * 0.5 * np.exp(1.0))
    assert rho(0.5, 0.05, 2.0) == pytest.approx(rule.threshold)


def test_deviation_min_and_max_inter_event_time():
    rule = DeviationTrigger(c0=0.05, a=2.0, sigma=0.5, horizon=2.0, dt=0.1)
    # Always above threshold: fires every sigma (5 steps), never faster (no Zeno).
    assert _fire_steps(rule, [1.0] * 21) == [0, 5, 10, 15, 20]
    rule.reset()
    # Never above threshold: fires at t0 and then every T (20 steps), eq. (29).
    assert _fire_steps(rule, [0.0] * 41) == [0, 20, 40]
    rule.reset()
    # A crossing before sigma is remembered and fires at sigma.
    dev = [0.0] * 30
    dev[2] = 1.0
    assert _fire_steps(rule, dev) == [0, 5, 25]


def test_external_request_obeys_sigma():
    rule = DeviationTrigger(c0=0.05, a=2.0, sigma=0.5, horizon=2.0, dt=0.1)
    ext = [False] * 12
    ext[7] = True
    assert _fire_steps(rule, [0.0] * 12, ext) == [0, 7]


def test_relative_threshold():
    rule = RelativeThresholdTrigger(rel=0.1, floor=0.01)
    assert rule.decide(0, 0.0, 5.0)  # first call fires
    assert not rule.decide(1, 0.4, 5.0)  # 0.4 < 0.51
    assert rule.decide(2, 0.6, 5.0)
    assert rule.events == 2
