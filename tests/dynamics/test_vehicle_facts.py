"""Every vehicle model declares its facts (pose indices, name prefix, inputs, kind), and the
rest of the package reads them instead of branching on model names."""

from __future__ import annotations

import dataclasses
import pickle
import re
from pathlib import Path

import numpy as np
import pytest

import auv_marl
from auv_marl.baselines.policy import require_kinds
from auv_marl.dynamics import KINDS, MODELS, get_model, models_of_kind

PACKAGE = Path(auv_marl.__file__).parent
UNITS = {"N", "N·m", "m/s", "rad/s", "m/s²", "rad/s²"}


@pytest.mark.parametrize("name", list(MODELS))
def test_model_declares_pose_prefix_inputs_and_kind(name):
    model = MODELS[name]
    assert len(model.pose_index) == 5
    assert model.kind in KINDS
    assert re.fullmatch(r"[a-z]+", model.prefix)
    assert len(model.input_units) == len(model.input_names) == model.input_dim
    assert set(model.input_units) <= UNITS
    # the declared indices are where position() and heading() read the state
    state = np.random.default_rng(0).uniform(-1.0, 1.0, (4, model.state_dim))
    position = model.position(state, np)
    for axis, j in enumerate(model.pose_index[:3]):
        expected = np.zeros(4) if j is None else state[:, j]
        np.testing.assert_array_equal(position[:, axis], expected)
    np.testing.assert_array_equal(model.heading(state, np), state[:, model.pose_index[4]])
    assert model.has_depth == (model.pose_index[2] is not None)
    assert model.position_index == tuple(j for j in model.pose_index[:3] if j is not None)


def test_declarations_are_checked():
    base = MODELS["usv3"]
    with pytest.raises(ValueError, match="input_units"):
        dataclasses.replace(base, input_units=("N",))
    with pytest.raises(ValueError, match="pose_index"):
        dataclasses.replace(base, pose_index=(0, 1, None, None, 7))
    with pytest.raises(ValueError, match="x, y and ψ"):
        dataclasses.replace(base, pose_index=(0, 1, None, None, None))
    with pytest.raises(ValueError, match="kind"):
        dataclasses.replace(base, kind="submarine")


def test_registry_pickles_by_name_and_lists_kinds():
    for model in MODELS.values():
        assert pickle.loads(pickle.dumps(model)) is model
    assert models_of_kind("kinematic") == ("kinematic_auv",)
    assert set(models_of_kind(*KINDS)) == set(MODELS)


def test_default_agent_prefix_is_the_models():
    scenario = auv_marl.load_scenario("drpsc_auv_usv")
    for group in scenario.team:
        assert group.agent_prefix == (group.prefix or get_model(group.model).prefix)
    assert {name.split("_")[0] for name in scenario.agent_names} == {"auv", "usv"}


def test_core_spec_reads_the_declared_pose_indices():
    spec = auv_marl.make_env("stress_hetero_16").spec_core
    for group in spec.groups:
        assert group.pose5_index == group.model.pose_index
        assert group.position_index == group.model.position_index
        rows = spec.vertical_weight[group.start : group.start + group.count, 2]
        assert np.all(rows == (1.0 if group.model.has_depth else 0.0))


def test_require_kinds_names_group_model_and_fitting_models():
    spec = auv_marl.make_env("drpsc_auv_usv").spec_core
    require_kinds(spec, ("underactuated_auv", "surface_vessel"), "drpsc")
    with pytest.raises(ValueError) as caught:
        require_kinds(spec, ("kinematic",), "empc", "[EMPC] eq. 1")
    message = str(caught.value)
    for needle in ("empc", "'auv5'", "auv_1", "not supported", "'kinematic_auv'", "[EMPC]"):
        assert needle in message


_NAME_BRANCH = re.compile(
    r"""(\.name|\bmodel|view\.model)\s*(==|!=|\bin\b|\bnot in\b)\s*\(?\s*["']"""
    r"""(kinematic_auv|double_integrator_auv|auv5|auv5_full|usv3)["']"""
)


def test_no_model_name_branches_outside_dynamics():
    """Code outside ``dynamics/`` branches on declared facts (kind, has_depth, pose_index)."""
    offenders = []
    for path in PACKAGE.rglob("*.py"):
        if "dynamics" in path.relative_to(PACKAGE).parts:
            continue
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if _NAME_BRANCH.search(line):
                offenders.append(f"{path.relative_to(PACKAGE)}:{number}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


def test_the_pattern_catches_a_name_branch():
    assert _NAME_BRANCH.search('        if group.model.name == "auv5":')
    assert _NAME_BRANCH.search('if view.model == "kinematic_auv":')
    assert _NAME_BRANCH.search('if model == "usv3":')
    assert not _NAME_BRANCH.search('if group.model.kind == "underactuated_auv":')

