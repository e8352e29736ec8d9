"""Structures build_core_spec precomputes: they equal what the core would compute each step."""

import dataclasses

import numpy as np
import pytest

import auv_marl
from auv_marl.envs import core

SCENARIOS = auv_marl.list_scenarios()


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_static_base_offsets_are_the_formation_offsets_at_every_time(scenario):
    spec = auv_marl.make_env(scenario).spec_core
    if not spec.formation.time_invariant:
        assert spec.static_base_offsets is None
        return
    assert spec.static_base_offsets is not None
    for step in (0, 1, 37, spec.scenario.max_steps):
        t = step * spec.dt
        fresh = np.asarray(spec.formation.offsets(t, np.zeros(()), np))
        assert fresh.tobytes() == np.asarray(core.base_offsets(spec, t, np)).tobytes()


def test_empc_scenarios_take_the_fast_paths():
    for name in ("empc_obstacles", "empc_obstacle_free"):
        spec = auv_marl.make_env(name).spec_core
        assert spec.static_base_offsets is not None
        assert all(ch.is_ideal for ch in spec.channels)
        assert spec.leader_model.rk4_step is not None
        assert all(g.model.rk4_step is not None for g in spec.groups)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_leader_always_held_estimate_equals_the_full_estimate(scenario):
    env = auv_marl.make_env(scenario, max_steps=40)
    spec = env.spec_core
    if not spec.leader_always_held:
        return
    full = dataclasses.replace(spec, leader_always_held=False)
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    while env.agents:
        state = env.core_state
        fast, slow = core.leader_estimate(spec, state, np), core.leader_estimate(full, state, np)
        assert np.all(slow.known)
        for a, b in zip(fast, slow):
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
        shape = env.action_space(env.agents[0]).shape
        env.step({a: rng.uniform(-1.0, 1.0, size=shape).astype(np.float32) for a in env.agents})
