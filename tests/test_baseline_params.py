"""The scenario ``baseline:`` section: typed parameter sets, strict keys, named errors, and the
controllers reading their set (baseline_params.py)."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import pytest
import yaml

import auv_marl
from auv_marl.baseline_params import (
    PARAMETER_SETS,
    BaselineParams,
    CBFParams,
    ConsensusParams,
    EMPCParams,
    PTADRCParams,
    known_baseline_keys,
)
from auv_marl.baselines import make_policy
from auv_marl.baselines.consensus import sampling_ratio
from auv_marl.config import ConfigError
from auv_marl.scenario import SCENARIO_DIR


def _yaml(name):
    return yaml.safe_load((SCENARIO_DIR / f"{name}.yaml").read_text())


def _write(tmp_path, name, edit):
    data = copy.deepcopy(_yaml(name))
    edit(data.setdefault("baseline", {}))
    path = tmp_path / f"edited_{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("name", auv_marl.list_scenarios())
def test_every_shipped_baseline_section_loads_with_its_values(name):
    section = _yaml(name).get("baseline", {})
    assert set(section) <= set(known_baseline_keys())
    baseline = auv_marl.load_scenario(name).baseline
    assert isinstance(baseline, BaselineParams)
    expected = {k: tuple(v) if isinstance(v, list) else v for k, v in section.items()}
    assert dict(baseline) == expected
    for key, value in expected.items():
        for set_name in known_baseline_keys()[key]:
            assert getattr(getattr(baseline, set_name), key) == value


def test_the_sets_receive_the_shipped_values():
    obstacles = auv_marl.load_scenario("empc_obstacles").baseline
    assert obstacles.empc == EMPCParams(safe_distance=1.0, obstacle_horizon=15.0)
    assert obstacles.clf_cbf == CBFParams(safe_distance=1.0)
    assert obstacles["safe_distance"] == 1.0 and "T_c" not in obstacles
    free = auv_marl.load_scenario("empc_obstacle_free").baseline
    assert free.empc.target == (20.0, 20.0, 20.0)
    path = auv_marl.load_scenario("coop_path_following").baseline.coop_path_following
    assert path.path_speed == 1.0 and path.path_direction == (1.0, 0.0, 0.0)
    auv5 = auv_marl.load_scenario("lmi_spiral_delay_auv5").baseline.lmi_consensus
    assert auv5 == ConsensusParams(k_p=0.002, k_v=0.08, alpha1=0.136, sampling_period=0.5)
    assert auv_marl.load_scenario("pt_adrc_spiral_dive").baseline.pt_adrc == PTADRCParams(T_c=6.0)
    assert auv_marl.load_scenario("training_small").baseline == BaselineParams()
    assert len(auv_marl.load_scenario("training_small").baseline) == 0


def test_every_parameter_set_is_a_frozen_dataclass():
    for params_type in PARAMETER_SETS.values():
        params = params_type()
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(params, dataclasses.fields(params)[0].name, 1.0)
    assert [f.name for f in dataclasses.fields(BaselineParams)] == list(PARAMETER_SETS)
    assert known_baseline_keys()["safe_distance"] == ("empc", "clf_cbf")


def test_a_misspelt_key_names_key_file_and_the_known_keys(tmp_path):
    path = _write(tmp_path, "empc_obstacles", lambda b: b.update(safe_distnace=1.0))
    with pytest.raises(ConfigError) as caught:
        auv_marl.load_scenario(path)
    message = str(caught.value)
    assert str(path) in message
    assert "baseline.safe_distnace: unknown key" in message
    for key in known_baseline_keys():
        assert key in message


@pytest.mark.parametrize(("edit", "needles"), [
    (lambda b: b.update(T_c="six"), ["baseline.T_c", "expected a number", "'six'"]),
    (lambda b: b.update(T_c=True), ["baseline.T_c", "expected a number", "True"]),
    (lambda b: b.update(T_c=0.0), ["T_c", "> 0", "0.0"]),
    (lambda b: b.update(T_c=float("nan")), ["baseline.T_c", "finite"]),
    (lambda b: b.update(safe_distance=-1.0), ["safe_distance", ">= 0", "-1.0"]),
    (lambda b: b.update(obstacle_horizon=0.0), ["obstacle_horizon", "> 0"]),
    (lambda b: b.update(target=[20.0, 20.0]), ["baseline.target", "3 items", "got 2"]),
    (lambda b: b.update(target=20.0), ["baseline.target", "expected a list", "20.0"]),
    (lambda b: b.update(target=[1.0, "x", 2.0]), ["baseline.target[1]", "'x'"]),
    (lambda b: b.update(path_direction=[0.0, 0.0, 0.0]), ["path_direction", "non-zero"]),
    (lambda b: b.update(path_speed=-1.0), ["path_speed", "> 0", "-1.0"]),
    (lambda b: b.update(sampling_period=0.0), ["sampling_period", "> 0"]),
    (lambda b: b.update(k_p=-0.1), ["k_p", ">= 0", "-0.1"]),
    (lambda b: b.update(alpha1=[0.1]), ["baseline.alpha1", "expected a number"]),
], ids=["str", "bool", "zero-Tc", "nan", "negative-safe", "zero-horizon", "short-vector",
        "scalar-vector", "str-in-vector", "zero-direction", "negative-speed",
        "zero-period", "negative-gain", "list-number"])
def test_a_wrong_value_names_key_expected_and_got(tmp_path, edit, needles):
    path = _write(tmp_path, "empc_obstacles", edit)
    with pytest.raises(ConfigError) as caught:
        auv_marl.load_scenario(path)
    message = str(caught.value)
    assert str(path) in message
    for needle in needles:
        assert needle in message, f"{needle!r} not in {message!r}"


def test_a_section_that_is_not_a_mapping_is_named(tmp_path):
    data = _yaml("training_small")
    data["baseline"] = [1.0]
    path = tmp_path / "list_baseline.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match="baseline: expected a mapping"):
        auv_marl.load_scenario(path)


def test_scenario_stays_frozen_picklable_and_comparable():
    scenario = auv_marl.load_scenario("empc_obstacles")
    clone = pickle.loads(pickle.dumps(scenario))
    assert clone == scenario and clone.baseline == scenario.baseline
    assert hash(clone.baseline) == hash(scenario.baseline)
    with pytest.raises(dataclasses.FrozenInstanceError):
        scenario.baseline = BaselineParams()
    changed = dataclasses.replace(scenario, baseline={"T_c": 3.0})
    assert changed.baseline.pt_adrc.T_c == 3.0 and "safe_distance" not in changed.baseline
    with pytest.raises(ConfigError, match="baseline.T_cc: unknown key"):
        dataclasses.replace(scenario, baseline={"T_cc": 3.0})


def test_sets_that_disagree_on_a_shared_key_are_rejected():
    with pytest.raises(ValueError, match="safe_distance"):
        BaselineParams(empc=EMPCParams(safe_distance=1.0), clf_cbf=CBFParams(safe_distance=2.0))


def _reset(policy_name, scenario, **params):
    env = auv_marl.make_env(scenario)
    policy = make_policy(policy_name, **params)
    env.reset(seed=0)
    policy.reset(env, 0)
    return policy


def test_pt_adrc_reads_t_c_from_its_set():
    assert _reset("pt_adrc", "pt_adrc_spiral_dive").t_c_used == 6.0
    scenario = auv_marl.load_scenario("pt_adrc_spiral_dive", **{"baseline.T_c": 3.0})
    assert _reset("pt_adrc", scenario).t_c_used == 3.0
    assert _reset("adrc", scenario).t_c_used == 3.0
    assert _reset("pt_adrc", scenario, t_c=4.0).t_c_used == 4.0
    unset = dataclasses.replace(scenario, baseline={})
    assert _reset("fixed_time", unset).t_c_used == 6.0


def test_empc_and_clf_cbf_read_safe_distance_from_their_sets():
    scenario = auv_marl.load_scenario("empc_obstacles", **{"baseline.safe_distance": 1.5})
    empc = _reset("empc", scenario)
    assert empc.safe == 1.5 and empc.h == 15.0
    assert _reset("clf_cbf", scenario)._d_obs == 1.5
    unset = dataclasses.replace(scenario, baseline={})
    empc = _reset("empc", unset)
    assert empc.safe == unset.collision_radius and empc.h == float("inf")
    assert _reset("clf_cbf", unset)._d_obs == max(unset.vehicle_radius, unset.collision_radius)


def test_coop_path_following_reads_its_set_and_needs_both_keys():
    scenario = auv_marl.load_scenario("coop_path_following",
                                      **{"baseline.path_speed": 0.5,
                                         "baseline.path_direction": [0.0, 2.0, 0.0]})
    policy = _reset("coop_path_following", scenario)
    assert policy.v_d == 0.5 and list(policy.direction) == [0.0, 1.0, 0.0]
    missing = dataclasses.replace(scenario, baseline={"path_speed": 1.0})
    with pytest.raises(ValueError, match="path_direction"):
        _reset("coop_path_following", missing)


def test_lmi_consensus_reads_the_sampling_period_from_its_set():
    assert _reset("lmi_consensus", "lmi_spiral_delay_auv5").sampling_steps == 10
    scenario = auv_marl.load_scenario("lmi_spiral_delay_auv5",
                                      **{"baseline.sampling_period": 0.25})
    assert _reset("lmi_consensus", scenario).sampling_steps == 5
    assert sampling_ratio(0.1, None, ConsensusParams(), 1) == 1
    assert sampling_ratio(0.1, None, ConsensusParams(sampling_period=0.3), 3) == 3
    assert sampling_ratio(0.1, 0.2, ConsensusParams(sampling_period=0.3), 2) == 2
