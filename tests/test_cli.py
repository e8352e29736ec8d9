"""Subprocess smoke tests of the ``auv-marl`` command line (``python -m auv_marl.cli``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import auv_marl

METRIC_KEYS = {"formation_rmse", "min_clearance", "collisions", "transmissions", "steps"}


def _cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "auv_marl.cli", *args],
        capture_output=True, text=True, timeout=300, cwd=cwd,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )


def test_scenarios_lists_every_bundled_scenario(tmp_path):
    result = _cli("scenarios", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    listed = [line.split()[0] for line in result.stdout.splitlines() if line.strip()]
    assert listed == auv_marl.list_scenarios()


def _rollout_json(tmp_path, *extra):
    result = _cli("rollout", "training_small", "--policy", "zero", "--steps", "20", "--seed", "1",
                  "--json", *extra, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    lines = [line for line in result.stdout.splitlines() if line.strip()]
    assert len(lines) == 1, result.stdout  # exactly one JSON object
    return json.loads(lines[0])


def test_rollout_json_is_one_object_with_the_metrics_and_is_reproducible(tmp_path):
    first = _rollout_json(tmp_path)
    assert METRIC_KEYS <= set(first)
    assert first["steps"] == 20
    assert first["transmissions"] == 0  # the zero policy never transmits
    assert first["collisions"] == 0
    assert first["formation_rmse"] > 0
    assert first["scenario"] == "training_small" and first["policy"] == "zero"
    second = _rollout_json(tmp_path)
    for timing in ("wall_time_s", "policy_wall_time_s"):
        first.pop(timing)
        second.pop(timing)
    assert first == second


def test_rollout_seed_matters(tmp_path):
    a = _rollout_json(tmp_path)
    result = _cli("rollout", "training_small", "--policy", "zero", "--steps", "20", "--seed", "2",
                  "--json", cwd=tmp_path)
    b = json.loads(result.stdout)
    assert a["formation_rmse"] != b["formation_rmse"]


def test_rollout_text_output(tmp_path):
    result = _cli("rollout", "training_small", "--steps", "5", "--seed", "0", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "formation_rmse" in result.stdout and "transmissions" in result.stdout


def test_rollout_writes_plot_and_video(tmp_path):
    result = _cli("rollout", "training_small", "--steps", "3", "--seed", "0",
                  "--plot", "out.png", "--video", "out.gif", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    png, gif = tmp_path / "out.png", tmp_path / "out.gif"
    assert png.stat().st_size > 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert gif.stat().st_size > 0 and gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_bad_scenario_name_fails_naming_it(tmp_path):
    result = _cli("rollout", "no_such_scenario", "--steps", "2", cwd=tmp_path)
    assert result.returncode != 0
    assert "no_such_scenario" in result.stderr


def test_bad_arguments_fail(tmp_path):
    assert _cli("rollout", "training_small", "--steps", "0", cwd=tmp_path).returncode != 0
    bad_policy = _cli("rollout", "training_small", "--policy", "nope", cwd=tmp_path)
    assert bad_policy.returncode != 0 and "nope" in bad_policy.stderr


def test_bad_scenario_name_is_a_clean_error(tmp_path):
    result = _cli("rollout", "no_such_scenario", "--steps", "2", cwd=tmp_path)
    assert "Traceback" not in result.stderr
    assert result.returncode == 2


def test_reproduce_says_what_it_runs_on_stderr_and_keeps_stdout_json(monkeypatch, capsys):
    """A status line goes to stderr before the (possibly long, compiling) run; ``--json``
    output on stdout stays one parseable object."""
    import json
    import types

    import auv_marl.cli as cli

    seen = {}

    def reproduce(quick, plots_dir, seed, starts):
        seen["starts"] = starts.n
        return {"figure": 1.5}

    fake = types.SimpleNamespace(reproduce=reproduce, format_report=str)
    monkeypatch.setattr(cli.importlib, "import_module", lambda name: fake)
    assert cli.main(["reproduce", "lmi", "--quick", "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out) == {"figure": 1.5} and seen["starts"] == 2
    assert "reproduce lmi: 2 perturbed start(s) per figure (quick)" in err


def test_rollout_set_overrides_the_scenario(tmp_path):
    """``--set PATH=VALUE`` (repeatable) reaches the scenario: four followers, not three."""
    result = _cli("rollout", "training_small", "--policy", "zero", "--steps", "5", "--json",
                  "--set", "team[0].count=4", "--set", "comm.channels[0].loss.p=0.5",
                  cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert sorted(json.loads(result.stdout)["path_length"]) == [
        "auv_1", "auv_2", "auv_3", "auv_4"]
