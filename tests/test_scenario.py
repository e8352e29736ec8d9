"""Scenario loading: bundled scenarios load; bad YAML and bad overrides fail with ConfigError
messages that name the key and the file."""

from __future__ import annotations

import copy
import dataclasses

import pytest
import yaml

import auv_marl
from auv_marl.config import ConfigError
from auv_marl.scenario import SCENARIO_DIR, Scenario, parse_override, parse_override_path

BASE = yaml.safe_load((SCENARIO_DIR / "training_small.yaml").read_text())


def test_config_error_is_a_value_error():
    assert issubclass(ConfigError, ValueError)


@pytest.mark.parametrize("name", auv_marl.list_scenarios())
def test_every_bundled_scenario_loads(name):
    scenario = auv_marl.load_scenario(name)
    assert isinstance(scenario, Scenario)
    assert scenario.name == name  # the file name and the declared name agree
    assert scenario.n_followers == len(scenario.agent_names) >= 1
    assert len(set(scenario.agent_names)) == scenario.n_followers
    assert scenario.description and scenario.paper
    # a path works as well as the name, and a Scenario passes through
    assert auv_marl.load_scenario(SCENARIO_DIR / f"{name}.yaml") == scenario
    assert auv_marl.load_scenario(scenario) is scenario


def test_list_scenarios_matches_the_bundled_files():
    assert auv_marl.list_scenarios() == sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def _mutate(edit):
    data = copy.deepcopy(BASE)
    edit(data)
    return data


def _random_to_fixed(rows):
    def edit(d):
        group = d["team"][0]
        del group["initial_low"], group["initial_high"]
        group["initial_states"] = rows
    return edit


def _graph(graph):
    def edit(d):
        d["comm"]["channels"][0]["graph"] = graph
    return edit


# (case id, edit of training_small's YAML mapping, substrings the message must contain)
BAD = [
    ("unknown top-level key", lambda d: d.update(max_step=5), ["max_step", "unknown"]),
    ("unknown nested key", lambda d: d["sensing"].update(rnage=5.0), ["sensing.rnage"]),
    ("unknown team key", lambda d: d["team"][0].update(cout=3), ["team[0].cout"]),
    ("unknown vehicle param", lambda d: d["team"][0].update(params={"mass": 1.0}),
     ["team[0].params.mass"]),
    ("unknown reference key", lambda d: d["leader"]["reference"].update(radus=1.0),
     ["leader.reference", "radus"]),
    ("unknown delay key", lambda d: d["comm"]["channels"][0]["delay"].update(steps=1),
     ["comm.channels[0].delay.steps"]),
    ("missing required key", lambda d: d.pop("name"), ["name", "missing"]),
    ("wrong type int", lambda d: d["team"][0].update(count="two"), ["team[0].count", "two"]),
    ("wrong type float", lambda d: d.update(dt="fast"), ["dt", "fast"]),
    ("wrong type bool", lambda d: d.update(terminate_on_collision="yes"),
     ["terminate_on_collision"]),
    ("wrong type list", lambda d: d["team"][0].update(initial_low=3.0), ["team[0].initial_low"]),
    ("negative dt", lambda d: d.update(dt=-0.1), ["dt", "-0.1"]),
    ("zero max_steps", lambda d: d.update(max_steps=0), ["max_steps"]),
    ("negative count", lambda d: d["team"][0].update(count=-2), ["count", "-2"]),
    ("negative sensing range", lambda d: d["sensing"].update(range=-1.0), ["range", "-1.0"]),
    ("negative reward weight", lambda d: d["reward"].update(comm=-1.0), ["comm", "-1.0"]),
    ("negative vehicle radius", lambda d: d.update(vehicle_radius=-0.5), ["vehicle_radius"]),
    ("loss probability above 1", lambda d: d["comm"]["channels"][0]["loss"].update(p=1.5),
     ["comm.channels[0].loss", "1.5"]),
    ("initial_states count", _random_to_fixed([[0, 0, 0, 0], [1, 1, 1, 0]]),
     ["initial_states", "3", "2"]),
    ("initial_states width", _random_to_fixed([[0, 0, 0]] * 3), ["team[0].initial_states"]),
    ("initial_low length", lambda d: d["team"][0].update(initial_low=[0.0, 0.0, 0.0]),
     ["team[0].initial_low"]),
    ("unknown model", lambda d: d["team"][0].update(model="submarine"),
     ["team[0].model", "submarine"]),
    ("formation row count", lambda d: d.update(formation={"type": "fixed",
                                                          "offsets": [[0, 0, 0]]}),
     ["formation", "offsets"]),
    ("unknown obstacle type", lambda d: d.update(obstacles=[{"type": "cone"}]),
     ["obstacles[0]", "cone"]),
    ("graph type", _graph({"type": "tree"}), ["comm.channels[0].graph.type", "tree"]),
    ("graph key", _graph({"type": "chain", "wieght": 1.0}), ["comm.channels[0].graph.wieght"]),
    ("graph size", _graph({"adjacency": [[0, 1], [1, 0]], "pinning": [1, 0]}),
     ["comm.channels[0].graph", "2 followers"]),
    ("graph pinned 0", _graph({"type": "chain", "pinned": [0]}),
     ["comm.channels[0].graph.pinned", "0"]),
    ("graph pinned N+1", _graph({"type": "chain", "pinned": [4]}),
     ["comm.channels[0].graph.pinned", "4"]),
    ("graph pinned negative", _graph({"type": "ring", "pinned": [-1]}),
     ["comm.channels[0].graph.pinned", "-1"]),
    ("duplicate channel names", lambda d: d["comm"].update(
        channels=[d["comm"]["channels"][0], d["comm"]["channels"][0]]), ["channels", "unique"]),
]


NON_FINITE = [
    ("reward weight nan", lambda d: d.setdefault("reward", {}).update(formation=float("nan")),
     ["reward.formation", "finite"]),
    ("reward weight inf", lambda d: d.setdefault("reward", {}).update(comm=float("inf")),
     ["reward.comm", "finite"]),
    ("collision_radius nan", lambda d: d.update(collision_radius=float("nan")),
     ["collision_radius", "finite"]),
    ("initial_low nan", lambda d: d["team"][0]["initial_low"].__setitem__(0, float("nan")),
     ["team[0].initial_low[0]", "finite"]),
    ("leader gain nan", lambda d: d["leader"].update(gain=float("nan")), ["leader.gain"]),
    ("leader max_speed negative", lambda d: d["leader"].update(max_speed=-2.0),
     ["leader", "max_speed", "> 0"]),
    ("seed negative", lambda d: d.update(seed=-1), ["seed", ">= 0"]),
    ("too many followers", lambda d: d["team"][0].update(count=20_000), ["20000 followers"]),
]
BAD += NON_FINITE


@pytest.mark.parametrize(("edit", "needles"), [(e, n) for _, e, n in BAD],
                         ids=[case for case, _, _ in BAD])
def test_bad_yaml_is_rejected_naming_key_and_file(tmp_path, edit, needles):
    path = tmp_path / "bad_scenario.yaml"
    path.write_text(yaml.safe_dump(_mutate(edit)))
    with pytest.raises(ConfigError) as caught:
        auv_marl.load_scenario(path)
    message = str(caught.value)
    assert str(path) in message, message
    for needle in needles:
        assert needle in message, f"{needle!r} not in {message!r}"




@pytest.mark.parametrize("graph", [
    {"adjacency": [[0, -1, 0], [1, 0, 0], [0, 1, 0]], "pinning": [1, 0, 0]},
    {"adjacency": [[0, 1, 0], [1, 0, 0], [0, 1, 0]]},
    {"adjacency": [[0, 1, 0], [1, 0]], "pinning": [1, 0, 0]},
    {"type": "chain", "pinned": "first"},
], ids=["negative-weight", "no-pinning", "ragged-adjacency", "pinned-not-a-list"])
def test_bad_graph_is_rejected_naming_the_graph_key(tmp_path, graph):
    path = tmp_path / "bad_graph.yaml"
    path.write_text(yaml.safe_dump(_mutate(_graph(graph))))
    with pytest.raises(ConfigError) as caught:
        auv_marl.load_scenario(path)
    assert str(path) in str(caught.value)
    assert "comm.channels[0].graph" in str(caught.value)


def test_bad_yaml_top_level_and_missing_file(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping"):
        auv_marl.load_scenario(path)
    with pytest.raises(ConfigError, match="no_such_scenario"):
        auv_marl.load_scenario("no_such_scenario")


def test_a_yaml_path_loads_and_an_edit_takes_effect(tmp_path):
    data = copy.deepcopy(BASE)
    data["max_steps"] = 17
    data["team"][0]["prefix"] = "glider"
    path = tmp_path / "custom.yaml"
    path.write_text(yaml.safe_dump(data))
    scenario = auv_marl.load_scenario(path)
    assert scenario.max_steps == 17
    assert scenario.agent_names == ("glider_1", "glider_2", "glider_3")
    env = auv_marl.make_env(str(path))
    assert env.possible_agents == ["glider_1", "glider_2", "glider_3"]


def test_overrides_work():
    scenario = auv_marl.load_scenario("training_small", max_steps=5, n_followers=4)
    assert scenario.max_steps == 5 and scenario.n_followers == 4
    assert scenario.agent_names == ("auv_1", "auv_2", "auv_3", "auv_4")
    assert auv_marl.load_scenario("training_small").max_steps == 200  # the file is untouched
    env = auv_marl.make_env("training_small", max_steps=5, n_followers=4)
    env.reset(seed=0)
    steps = 0
    while env.agents:
        env.step({a: env.action_space(a).sample() for a in env.agents})
        steps += 1
    assert steps == 5 and len(env.possible_agents) == 4
    nested = auv_marl.load_scenario("training_small", sensing={"range": 5.0, "k_obstacles": 1})
    assert nested.sensing.range == 5.0 and nested.sensing.k_obstacles == 1


@pytest.mark.parametrize(("overrides", "needle"), [
    ({"max_step": 5}, "max_step"),
    ({"max_steps": 0}, "max_steps"),
    ({"dt": -1.0}, "dt"),
    ({"sensing": {"rnage": 5.0}}, "rnage"),
    ({"comm": {"channels": [{"graph": {"type": "tree"}}]}}, "tree"),
])
def test_bad_overrides_are_rejected(overrides, needle):
    with pytest.raises(ConfigError, match=needle):
        auv_marl.load_scenario("training_small", **overrides)


@pytest.mark.parametrize("name", ["empc_obstacles", "drpsc_auv_usv"])
def test_n_followers_override_needs_a_resizable_scenario(name):
    with pytest.raises(ConfigError, match="n_followers"):
        auv_marl.load_scenario(name, n_followers=4)




@pytest.mark.parametrize(("overrides", "needle"), [
    ({"max_steps": "5"}, "max_steps"),
    ({"max_steps": 5.5}, "max_steps"),
    ({"terminate_on_collision": "no"}, "terminate_on_collision"),
    ({"n_followers": 0}, "n_followers"),
    ({"n_followers": "4"}, "n_followers"),
    ({"n_followers": 2.5}, "n_followers"),
    ({"sensing": {"rnage": 5.0}}, "training_small.yaml"),
], ids=["str-int", "float-int", "str-bool", "zero-followers", "str-followers",
        "float-followers", "nested-source"])
def test_badly_typed_overrides_are_rejected_with_config_error(overrides, needle):
    with pytest.raises(ConfigError, match=needle):
        auv_marl.load_scenario("training_small", **overrides)


@pytest.mark.parametrize(("content", "needle"), [
    (b"name: a\nname: b\n", "duplicate key 'name' (line 2)"),
    (b"name: [unclosed\n", "invalid YAML"),
    (b"name: x\n\tdt: 0.1\n", "invalid YAML"),
    (b"name: !!python/object/apply:os.system ['true']\n", "invalid YAML"),
    (b"name: caf\xe9\n", "not UTF-8"),
    (b"a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
     b"c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: &d [*c, *c, *c, *c, *c, *c, *c, *c]\n"
     b"e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d, *d]\nf: [*e, *e, *e, *e, *e, *e, *e, *e]\n",
     "expands to more than"),
], ids=["duplicate-key", "syntax", "tab", "python-tag", "latin-1", "alias-bomb"])
def test_unreadable_yaml_is_a_config_error_naming_the_file(tmp_path, content, needle):
    path = tmp_path / "broken.yaml"
    path.write_bytes(content)
    with pytest.raises(ConfigError) as caught:
        auv_marl.load_scenario(path)
    assert str(path) in str(caught.value) and needle in str(caught.value), caught.value


def test_directory_and_non_string_names_are_config_errors(tmp_path):
    folder = tmp_path / "looks_like.yaml"
    folder.mkdir()
    with pytest.raises(ConfigError, match="is a directory"):
        auv_marl.load_scenario(folder)
    with pytest.raises(ConfigError, match="expected a bundled name, a .yaml path or a Scenario"):
        auv_marl.load_scenario(42)


def test_numpy_integers_are_accepted_where_ints_are_expected():
    import numpy as np

    assert auv_marl.load_scenario("training_small", n_followers=np.int64(4)).n_followers == 4
    assert auv_marl.load_scenario("training_small", max_steps=np.int32(7)).max_steps == 7


def test_nested_overrides_change_exactly_the_named_field():
    base = auv_marl.load_scenario("training_small")
    lossy = auv_marl.load_scenario("training_small", **{"comm.channels[0].loss.p": 0.2})
    assert lossy.comm.channels[0].loss == {"type": "bernoulli", "p": 0.2}
    channel = dataclasses.replace(base.comm.channels[0], loss={"type": "bernoulli", "p": 0.2})
    assert lossy == dataclasses.replace(base, comm=dataclasses.replace(base.comm,
                                                                       channels=(channel,)))
    assert base.comm.channels[0].loss["p"] == 0.05  # the loaded scenario is not mutated
    four = auv_marl.load_scenario("training_small", **{"team[0].count": 4})
    assert four == dataclasses.replace(base, team=(dataclasses.replace(base.team[0], count=4),))
    assert four.agent_names == ("auv_1", "auv_2", "auv_3", "auv_4")
    tc = auv_marl.load_scenario("pt_adrc_spiral_dive", **{"baseline.T_c": 3.0})
    assert tc.baseline.pt_adrc.T_c == 3.0 and tc.baseline["T_c"] == 3.0
    low = auv_marl.load_scenario("training_small", **{"team[0].initial_low[1]": -9})
    assert low.team[0].initial_low == (15.0, -9.0, -7.0, 0.5)
    assert isinstance(low.team[0].initial_low[1], float)
    radius = auv_marl.load_scenario("training_small", **{"leader.reference.radius": 30.0,
                                                         "sensing.range": 5.0})
    assert radius.leader.reference["radius"] == 30.0 and radius.sensing.range == 5.0
    assert radius.sensing.k_obstacles == base.sensing.k_obstacles  # a path keeps the rest
    passed = auv_marl.load_scenario(base, **{"max_steps": 9, "reward.comm": 0.5})
    assert passed.max_steps == 9 and passed.reward.comm == 0.5
    assert passed.reward.formation == base.reward.formation
    direction = auv_marl.load_scenario("coop_path_following",
                                       **{"baseline.path_direction[1]": 1.0})
    assert direction.baseline.coop_path_following.path_direction == (1.0, 1.0, 0.0)


def test_nested_overrides_are_validated_together_and_applied_in_order():
    rows = [[20.0, float(k), -5.0, 0.0] for k in range(4)]
    resized = auv_marl.load_scenario("training_small", **{"team[0].initial_states": rows,
                                                          "team[0].count": 4})
    assert resized.n_followers == 4 and resized.team[0].initial_states[3] == (20.0, 3.0, -5.0,
                                                                              0.0)
    ordered = auv_marl.load_scenario("training_small", sensing={"range": 5.0},
                                     **{"sensing.k_obstacles": 1})
    assert ordered.sensing.range == 5.0 and ordered.sensing.k_obstacles == 1
    with pytest.raises(ConfigError, match=r"team\[0\]: initial_states: expected 3 rows"):
        auv_marl.load_scenario("training_small", **{"team[0].initial_states": rows})


@pytest.mark.parametrize(("path", "value", "needles"), [
    ("max_stepz", 5, ["override max_stepz", "scenario has no field 'max_stepz'", "n_followers"]),
    ("team[0].cout", 4, ["override team[0].cout", "team[0] has no field 'cout'", "count"]),
    ("team[1].count", 4, ["override team[1].count", "team[1]: index out of range", "1 item"]),
    ("comm.channels[5].loss.p", 0.2, ["comm.channels[5]: index out of range"]),
    ("comm.channels[0].los.p", 0.2, ["comm.channels[0] has no field 'los'"]),
    ("comm.channels[0].loss.q", 0.2, ["comm.channels[0].loss.q"]),
    ("leader.reference.centre.x", 1.0, ["leader.reference has no key 'centre'"]),
    ("team.count", 4, ["override team.count", "team is a list"]),
    ("sensing[0]", 4, ["override sensing[0]", "sensing has no field [0]"]),
    ("leader.reference[0]", 4, ["leader.reference is a mapping"]),
    ("ocean.current.speed", 1.0, ["ocean.current is null"]),
    ("dt.x", 1.0, ["override dt.x", "dt is 0.1"]),
    ("baseline.T_cc", 3.0, ["override baseline.T_cc", "baseline.T_cc: unknown key", "T_c"]),
    ("baseline.T_c", "fast", ["override baseline.T_c", "baseline.T_c", "expected a number",
                              "'fast'"]),
    ("baseline.target[0]", 1.0, ["baseline.target is not set"]),
    ("baseline.T_cc.x", 1.0, ["baseline.T_cc: unknown key", "T_c"]),
    ("team[0].count", "four", ["override team[0].count", "team[0].count", "'four'"]),
    ("team[0].count", 0, ["override team[0].count", "count", "expected >= 1"]),
    ("comm..channels", 1, ["'comm..channels'", "not a key path"]),
    ("team[-1].count", 1, ["'team[-1].count'", "not a key path"]),
], ids=lambda case: case if isinstance(case, str) else None)
def test_bad_override_paths_are_named(path, value, needles):
    with pytest.raises(ConfigError) as caught:
        auv_marl.load_scenario("training_small", **{path: value})
    message = str(caught.value)
    assert "training_small.yaml" in message, message
    for needle in needles:
        assert needle in message, f"{needle!r} not in {message!r}"


def test_parse_override_reads_the_value_as_yaml():
    assert parse_override("baseline.T_c=3.0") == ("baseline.T_c", 3.0)
    assert parse_override("team[0].count = 4") == ("team[0].count", 4)
    assert parse_override("comm.channels[0].loss={type: none}") == (
        "comm.channels[0].loss", {"type": "none"})
    assert parse_override("baseline.path_direction=[0, 1, 0]")[1] == [0, 1, 0]
    assert parse_override_path("comm.channels[0].loss.p") == ("comm", "channels", 0, "loss", "p")
    path, value = parse_override("comm.channels[0].loss.p=0.2")
    assert auv_marl.load_scenario("training_small", **{path: value}).comm.channels[0].loss[
        "p"] == 0.2
    with pytest.raises(ConfigError, match="PATH=VALUE"):
        parse_override("baseline.T_c")
    with pytest.raises(ConfigError, match="not a key path"):
        parse_override("baseline..T_c=1")
    with pytest.raises(ConfigError, match="invalid YAML"):
        parse_override("baseline.T_c=[1")
