"""The declared observation layout (envs/layout.py) is what ``core.observe`` produces.

Block by block: every named slice holds what the layout's docs say (recomputed here from the
agents' LocalViews and from a hand-set state); ``obs_dim``, the scale vector and the docs
tables come from the declaration.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
from pathlib import Path

import numpy as np
import pytest

import auv_marl
from auv_marl.dynamics import KINEMATIC_AUV, MODELS
from auv_marl.envs import core, layout
from auv_marl.envs.formation_env import FormationEnv
from auv_marl.envs.layout import (
    LAYOUT,
    V0_TYPES,
    LayoutDims,
    observation_slices,
    split_observation,
)

DOCS = Path(__file__).resolve().parents[2] / "docs" / "env.md"
SCENARIOS = auv_marl.list_scenarios()


def _random_actions(env, rng):
    return {a: rng.uniform(-1, 1, env.action_space(a).shape).astype(np.float32)
            for a in env.agents}


def _yaw(vectors, psi):
    """World vectors (..., 3) in the yaw frame of heading ψ."""
    c, s = np.cos(psi), np.sin(psi)
    v = np.asarray(vectors, float)
    return np.stack([c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1], v[..., 2]], -1)


def _clip(env, values):
    clip = env.scenario.sensing.clip
    return np.clip(values, -clip, clip)


@pytest.mark.parametrize("name", SCENARIOS)
def test_obs_dim_and_slices_come_from_the_layout(name):
    env = auv_marl.make_env(name, max_steps=5)
    spec = env.spec_core
    obs, _ = env.reset(seed=0)
    dims = spec.layout_dims
    assert dims == LayoutDims(len(V0_TYPES), spec.n_neighbor_slots, spec.sensing.k_obstacles)
    assert env.vehicle_types == spec.vehicle_types == V0_TYPES
    slices = observation_slices(spec)
    assert list(slices) == [block.name for block in LAYOUT]
    sizes = [where.stop - where.start for where in slices.values()]
    assert sizes == [block.size(dims) for block in LAYOUT]
    assert [where.start for where in slices.values()] == list(np.cumsum([0] + sizes[:-1]))
    assert spec.obs_dim == sum(sizes) == layout.obs_dim(dims)
    assert all(o.shape == (spec.obs_dim,) for o in obs.values())
    assert env.observation_space(env.agents[0]).shape == (spec.obs_dim,)
    k_n, k_o = dims.n_neighbor_slots, dims.n_obstacle_slots
    formula = layout.obs_dim_formula().replace("·K", f"*{k_n}").replace("·k", f"*{k_o}")
    assert eval(formula) == spec.obs_dim  # noqa: S307 (digits, +, * only)


def test_scale_vector_follows_the_fields():
    sensing = auv_marl.load_scenario("stress_hetero_16").sensing
    dims = LayoutDims(len(V0_TYPES), 2, 3)
    scale = layout.observation_scale(dims, sensing)
    parts = split_observation(dims, scale)
    expected = {None: 1.0, "pos": sensing.position_scale, "vel": sensing.velocity_scale,
                "age": sensing.age_scale}
    for block in LAYOUT:
        for field in block.fields:
            np.testing.assert_array_equal(parts[block.name][field.name], expected[field.scale])
    assert scale.shape == (layout.obs_dim(dims),) and not scale.flags.writeable
    assert len(set(expected.values())) == 4  # the check above tells the scales apart


def test_docs_table_and_docstring_table_are_the_generated_ones():
    text = DOCS.read_text()
    assert layout.markdown_table() in text
    assert f"obs_dim = {layout.obs_dim_formula()}" in text
    assert layout.rst_table() in inspect.cleandoc(FormationEnv.__doc__)
    # the table lists every block once, in order, with indices that match a real scenario
    rows = layout.table_rows()
    assert len(rows) == len(LAYOUT)
    slices = observation_slices(auv_marl.make_env("training_small").spec_core)  # K=1, k=2
    k_n, k_o = 1, 2
    for (index, _, _), where in zip(rows, slices.values()):
        first = index.split("…")[0].split("–")[0].replace(" (last)", "")
        first = re.sub(r"\+ \d+[sj]", "", first).replace("K", f"*{k_n}").replace("k", f"*{k_o}")
        assert eval(first.replace(" ", "").replace("+*", "+1*")) == where.start  # noqa: S307


def _expected_blocks(env, view, group):
    """Every block of one agent recomputed from its LocalView (raw, before the scale)."""
    spec, sens = env.spec_core, env.scenario.sensing
    model = group.model
    psi = view.heading
    known = float(view.leader_known)
    vertical = np.array([1.0, 1.0, 1.0 if model.has_depth else 0.0])
    error = (view.position - (view.leader_position + view.offset)) * vertical
    heading_error = np.arctan2(np.sin(psi - view.leader_heading), np.cos(psi - view.leader_heading))
    velocity = np.zeros(5)
    nu = model.body_velocity(view.state[None], view.applied[None], np)[0]
    velocity[: nu.size] = nu
    held = view.messages[spec.channels[0].name]
    neighbours = np.zeros((spec.n_neighbor_slots, 8))
    slot = 0
    for sender, payload, age, valid in zip(held.senders, held.payload, held.age_steps,
                                           held.valid):
        if sender == 0:
            continue  # the leader link is not a slot
        if valid:
            neighbours[slot] = np.concatenate([
                _yaw(payload[:3] - view.position, psi) / sens.position_scale,
                _yaw(payload[5:8], psi) / sens.velocity_scale,
                [age / sens.age_scale, 1.0],
            ])
        slot += 1
    obstacles = np.zeros((sens.k_obstacles, 5))
    for j in range(sens.k_obstacles):
        if view.obstacle_valid[j]:
            obstacles[j] = np.concatenate([
                _yaw(view.obstacle_vectors[j], psi) / sens.position_scale,
                [view.obstacle_distances[j] / sens.position_scale, 1.0],
            ])
    onehot = np.zeros(len(env.vehicle_types))
    onehot[env.vehicle_types.index(model.name)] = 1.0
    steps = min(view.steps_since_transmit, 10**6)
    return {
        "vehicle_type": {"one_hot": onehot},
        "formation_error": {"error": _yaw(error, psi) * known / sens.position_scale},
        "heading_error": {"sin_cos": np.array([np.sin(heading_error * known),
                                               np.cos(heading_error * known)])},
        "own_velocity": {"velocity": velocity / sens.velocity_scale},
        "leader_velocity": {"velocity": _yaw(view.leader_velocity, psi) / sens.velocity_scale},
        "leader_known": {"flag": np.array([known])},
        "neighbors": {"position": neighbours[:, :3], "velocity": neighbours[:, 3:6],
                      "age": neighbours[:, 6:7], "valid": neighbours[:, 7:8]},
        "obstacles": {"vector": obstacles[:, :3], "distance": obstacles[:, 3:4],
                      "valid": obstacles[:, 4:5]},
        "steps_since_transmit": {"steps": np.array([steps / sens.age_scale])},
    }


@pytest.mark.parametrize(("name", "neighbours_seen", "obstacles_seen"), [
    ("stress_hetero_16", True, False),  # auv5 and usv3 groups; K = k = 2
    ("tracking_single", False, True),
    ("lmi_spiral_delay", True, False),
    ("drpsc_auv_usv", True, False),
])
def test_every_named_block_holds_what_the_layout_says(name, neighbours_seen, obstacles_seen):
    """Each field of each block, read through ``split_observation``, equals its definition."""
    env = auv_marl.make_env(name, max_steps=40)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    groups = {a: g for g in env.spec_core.groups for a in g.agent_names}
    seen_valid = {"neighbors": False, "obstacles": False}
    for _ in range(25):
        obs, *_ = env.step(_random_actions(env, rng))
    for agent, view in env.local_views().items():
        got = split_observation(env.spec_core, obs[agent])
        want = _expected_blocks(env, view, groups[agent])
        assert list(got) == list(want)
        for block, fields in want.items():
            assert list(got[block]) == list(fields), block
            for field, value in fields.items():
                np.testing.assert_allclose(got[block][field], _clip(env, value), rtol=2e-6,
                                           atol=2e-6, err_msg=f"{agent} {block}.{field}")
        for block in seen_valid:
            if got[block]["valid"].size:
                seen_valid[block] |= bool(got[block]["valid"].any())
    assert seen_valid == {"neighbors": neighbours_seen, "obstacles": obstacles_seen}


def test_known_state_lands_in_the_named_slices():
    """Move one follower by a known world offset: its formation error and its neighbour slots
    change by that offset in its yaw frame ÷ pos; its other blocks and other agents' formation
    errors do not."""
    env = auv_marl.make_env("training_small")  # chain leader → auv_1 → auv_2 → auv_3
    env.reset(seed=0)
    transmit = np.array([0.0, 0.0, 0.0, 0.0, 1.0], np.float32)  # hold still, broadcast
    for _ in range(5):
        env.step({a: transmit for a in env.agents})
    spec, state = env.spec_core, env.core_state
    shift = np.array([0.3, -0.2, 0.1])
    agent = 1  # auv_2: hears auv_1, so its neighbour slot is valid
    group = spec.groups[0]
    x = np.array(state.groups[0], copy=True)
    x[agent, list(group.position_index)] += shift
    moved = state._replace(groups=(x,) + tuple(state.groups[1:]))
    before = split_observation(spec, core.observe(spec, state, np))
    after = split_observation(spec, core.observe(spec, moved, np))
    psi = float(group.model.heading(x[agent : agent + 1], np)[0])
    step = _yaw(shift, psi) / spec.sensing.position_scale
    np.testing.assert_allclose(
        after["formation_error"]["error"][agent] - before["formation_error"]["error"][agent],
        step, rtol=1e-5, atol=1e-6)
    valid = before["neighbors"]["valid"][agent, :, 0] > 0
    assert valid.any()
    delta = after["neighbors"]["position"][agent] - before["neighbors"]["position"][agent]
    np.testing.assert_allclose(delta[valid], -step[None], rtol=1e-5, atol=1e-6)
    for block in ("vehicle_type", "heading_error", "own_velocity", "leader_velocity",
                  "leader_known", "steps_since_transmit"):
        for field in before[block]:
            np.testing.assert_array_equal(after[block][field], before[block][field])
    others = [i for i in range(spec.n_followers) if i != agent]
    np.testing.assert_array_equal(after["formation_error"]["error"][others],
                                  before["formation_error"]["error"][others])


def test_block_and_field_declarations_are_checked():
    with pytest.raises(ValueError, match="scale"):
        layout.Field("f", 1, "speed", "none", "")
    with pytest.raises(ValueError, match="frame"):
        layout.Field("f", 1, None, "world", "")
    with pytest.raises(ValueError, match="count"):
        layout.Block("b", (layout.Field("f", 1, None, "none", ""),), count="many")
    with pytest.raises(ValueError, match="distinct"):
        field = layout.Field("f", 1, None, "none", "")
        layout.Block("b", (field, field))


def test_a_new_vehicle_type_changes_only_the_scenarios_that_use_it(monkeypatch):
    """Registering a model adds a one-hot column to teams that use it, and nothing elsewhere."""
    before = {name: auv_marl.make_env(name).spec_core.obs_dim for name in SCENARIOS}
    glider = dataclasses.replace(KINEMATIC_AUV, name="glider_test", prefix="glider")
    monkeypatch.setitem(MODELS, "glider_test", glider)
    assert {name: auv_marl.make_env(name).spec_core.obs_dim for name in SCENARIOS} == before
    scenario = auv_marl.load_scenario("training_small")
    team = (scenario.team[0], dataclasses.replace(scenario.team[0], model="glider_test",
                                                  count=1, initial_states=None))
    env = auv_marl.make_env(dataclasses.replace(scenario, team=team))
    assert env.vehicle_types == V0_TYPES + ("glider_test",)
    assert env.spec_core.obs_dim == before["training_small"] + 1
    obs, _ = env.reset(seed=0)
    glider_agent = env.spec_core.groups[1].agent_names[0]
    assert glider_agent.startswith("glider_")
    for agent, o in obs.items():
        onehot = split_observation(env.spec_core, o)["vehicle_type"]["one_hot"]
        glider = agent == glider_agent
        assert onehot.tolist() == [not glider, 0, 0, 0, 0, glider]


def test_v0_types_are_registered_in_registry_order():
    assert V0_TYPES == tuple(name for name in MODELS if name in V0_TYPES)
    assert layout.vehicle_types(["usv3", "auv5"]) == V0_TYPES
