"""The env's shared per-step perception: same values as the standalone core functions."""

import numpy as np
import pytest

import auv_marl
from auv_marl.envs import core
from auv_marl.envs.views import build_views


def _assert_same_views(a, b):
    assert list(a) == list(b)
    for name in a:
        va, vb = a[name], b[name]
        for field in va.__dataclass_fields__:
            x, y = getattr(va, field), getattr(vb, field)
            if field == "messages":
                assert list(x) == list(y)
                for channel in x:
                    for part in ("senders", "payload", "age_steps", "valid", "weights"):
                        np.testing.assert_array_equal(
                            getattr(x[channel], part), getattr(y[channel], part)
                        )
            elif isinstance(x, np.ndarray):
                np.testing.assert_array_equal(x, y, err_msg=f"{name}.{field}")
            else:
                assert type(x) is type(y) and x == y, f"{name}.{field}: {x!r} != {y!r}"


@pytest.mark.parametrize("scenario", ["empc_obstacles", "empc_obstacle_free", "stress_hetero_16"])
def test_shared_perception_matches_standalone_core(scenario, helpers):
    """observe / step_terms / local_views with the env's cached perception are bit-identical
    to the standalone core functions computed from scratch, step by step."""
    env = auv_marl.make_env(scenario, max_steps=80)
    rng = np.random.default_rng(0)
    env.reset(seed=1)
    spec = env.spec_core
    while env.agents:
        state = env.core_state
        obs = core.observe(spec, state, np)
        np.testing.assert_array_equal(obs, np.stack([env._obs[i] for i in range(len(obs))]))
        terms = core.step_terms(spec, state, np)
        cached = core.step_terms(spec, state, np, env._perception)
        for a, b in zip(terms, cached, strict=True):
            np.testing.assert_array_equal(a, b)
        _assert_same_views(env.local_views(), build_views(spec, state, env._obs))
        _, _, _, _, infos = env.step(helpers.sample_actions(env, rng))
        for i, agent in enumerate(env.possible_agents):
            if agent in infos:
                assert infos[agent]["obstacle_clearance"] == float(
                    core.step_terms(spec, env.core_state, np).obstacle_clearance[i]
                )


def test_local_views_are_read_only_and_repeatable():
    env = auv_marl.make_env("empc_obstacles")
    env.reset(seed=0)
    first = env.local_views()
    view = first["auv_1"]
    for array in (view.position, view.leader_position, view.obstacle_vectors, view.offset):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0
    _assert_same_views(first, env.local_views())
