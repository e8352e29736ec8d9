"""DRPSC (SPEC §4): shortened closed-loop checks of the paper's qualitative claims."""

from __future__ import annotations

import numpy as np
import pytest

import auv_marl
import auv_marl.baselines.drpsc  # noqa: F401
from auv_marl.baselines.drpsc.triggers import MemoryTrigger, RelativeTrigger
from auv_marl.baselines.policy import list_policies, make_policy
from auv_marl.envs import core

STEPS = 500  # 5 s = T_ob


def _run(name: str, steps: int = STEPS):
    env = auv_marl.make_env("drpsc_auv_usv", max_steps=steps)
    policy = make_policy(name)
    env.reset(seed=0)
    policy.reset(env, 0)
    usv_err, est_err = [], []
    for _ in range(steps):
        env.step(policy.act(env.local_views()))
        state, spec = env.core_state, env.spec_core
        lead = np.asarray(state.leader)
        pos = core.positions(spec, state, np)
        offsets = core.formation_offsets(spec, state.step * spec.dt, np.full(5, lead[3]), np)
        usv_err.append(np.linalg.norm((pos - lead[:3] - offsets)[1:, :2], axis=1))
        if hasattr(policy, "observer"):
            est_err.append(np.linalg.norm(policy.observer.estimate[:, :3] - lead[:3], axis=1))
    return policy, np.array(usv_err), np.array(est_err)


@pytest.fixture(scope="module")
def drpsc_run():
    return _run("drpsc")


def test_policies_registered():
    assert {"drpsc", "drpsc_memoryless", "ftsmc", "smc"} <= set(list_policies())


def test_usvs_converge_and_zero_policy_does_not(drpsc_run):
    # Paper: USVs converge within 3–5 s. Tolerance: 0.1 m over the last second of 5 s.
    _, err, _ = drpsc_run
    assert err[-100:].max() < 0.1
    _, zero_err, _ = _run("zero", 300)
    assert zero_err[-1].max() > 0.1  # the same assertion fails without the controller


def test_ptso_error_below_one_percent_by_t_ob(drpsc_run):
    policy, _, est = drpsc_run
    initial = np.linalg.norm(policy.observer._initial[:, :3] - np.array([8.0, 0.0, -10.0]),
                             axis=1)
    assert np.all(est[-1] < 0.01 * initial)


def test_min_inter_event_positive_and_counts(drpsc_run):
    policy, _, _ = drpsc_run
    stats = policy.stats()
    for agent, chans in stats["min_inter_event_s"].items():
        for ch, gap in chans.items():
            assert gap > 0, (agent, ch)
            assert 1 <= stats["transmissions"][agent][ch] <= STEPS


def test_memory_trigger_without_memory_is_relative():
    rng = np.random.default_rng(0)
    signal = np.cumsum(rng.normal(0, 0.05, (400, 2, 3)), axis=0)
    metm = MemoryTrigger(0.1, 0.04, 0.0, 0.06, 0.5, (2, 3), 0.01)
    rel = RelativeTrigger(0.1, 0.04, (2, 3), 0.01)
    for k, value in enumerate(signal):
        assert np.array_equal(metm.update(k, value), rel.update(k, value))
    assert np.all(rel.count < 400) and np.all(rel.count >= 1)
    assert np.all(np.isfinite(rel.min_inter_event_s()) | (rel.count < 2))


def test_rejects_unsupported_scenario():
    env = auv_marl.make_env("training_small")
    env.reset(seed=0)
    policy = make_policy("drpsc")
    models = {g.model.name for g in env.spec_core.groups}
    if models <= {"auv5", "usv3"}:
        pytest.skip("training_small uses supported vehicles")
    with pytest.raises(ValueError, match="not supported"):
        policy.reset(env, 0)
