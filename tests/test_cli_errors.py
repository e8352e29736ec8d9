"""Every user error of the command line is one line on stderr and exit status 2, before any run."""

from __future__ import annotations

import pytest

from auv_marl.cli import main

CASES = {
    "rollout": [
        (["rollout", "nosuch"], "no such file, and not a bundled scenario"),
        (["rollout", "training_small", "--policy", "pt_adrc"], "does not fit scenario"),
        (["rollout", "training_small", "--policy", "nosuch"], "invalid choice"),
        (["rollout", "training_small", "--seed", "-1"], "seeds are integers >= 0"),
        (["rollout", "training_small", "--steps", "0"], "--steps must be >= 1"),
        (["rollout", "training_small", "--plot", "/nonexistent/x.png"], "does not exist"),
        (["rollout", "training_small", "--plot", "."], "is a directory"),
        (["rollout", "training_small", "--video", "/nonexistent/run.gif"], "does not exist"),
        (["rollout", "training_small", "--max_steps", "3"], "unrecognized arguments"),
        (["rollout", "training_small", "--set", "bogus=1"], "scenario has no field 'bogus'"),
        (["rollout", "training_small", "--set", "noequals"], "expected PATH=VALUE"),
        (["rollout", "training_small", "--set", "team[7].count=2"], "team[7]"),
    ],
    "evaluate": [
        (["evaluate", "nosuch"], "not a bundled scenario"),
        (["evaluate", "training_small", "--policies", "bogus:3"], "trigger 'bogus:3'"),
        (["evaluate", "training_small", "--policies", "periodic:0"], "period >= 1"),
        (["evaluate", "training_small", "--policies", ","], "names no policy"),
        (["evaluate", "training_small", "--policies", "learned:missing.zip"], "does not exist"),
        (["evaluate", "empc_obstacles", "--policies", "learned"], "trained on observations"),
        (["evaluate", "training_small", "--episodes", "1"], "--episodes must be >= 2"),
        (["evaluate", "training_small", "--seed", "-1"], "seeds are integers >= 0"),
        (["evaluate", "training_small", "--plot", "/nonexistent/p.png"], "does not exist"),
        (["evaluate", "training_small", "--address", "auto"], "--address needs --engine ray"),
    ],
    "train": [
        (["train", "missing"], "no such file or bundled config"),
        (["train", "trigger_training_small", "--resume", "missing.zip"], "no such checkpoint"),
        (["train", "trigger_training_small", "--device", "bogus"], "unknown torch device"),
        (["train", "trigger_training_small", "--seed", "-1"], "seeds are integers >= 0"),
        (["train", "trigger_training_small", "--total-timesteps", "0"], ">= 1"),
        (["train", "trigger_training_small", "--address", "auto"], "--address needs"),
    ],
    "reproduce": [
        (["reproduce", "nosuch"], "invalid choice"),
        (["reproduce", "lmi", "--starts", "0"], "PerturbedStarts.n"),
        (["reproduce", "lmi", "--jitter", "-1"], "PerturbedStarts.jitter"),
        (["reproduce", "lmi", "--seed", "-2"], "seeds are integers >= 0"),
    ],
    "top": [
        ([], "the following arguments are required"),
        (["nosuch"], "invalid choice"),
    ],
}


@pytest.mark.parametrize(
    ("argv", "message"),
    [case for cases in CASES.values() for case in cases],
    ids=lambda value: " ".join(value) if isinstance(value, list) else None,
)
def test_user_error_is_one_line_and_exit_2(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("auv-marl"), err
    assert "error:" in lines[0] and message in lines[0], lines[0]
    assert "Traceback" not in err and out == ""
    assert list(tmp_path.iterdir()) == [], "nothing may be written before the inputs are checked"


def test_version_and_help_exit_0(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0 and capsys.readouterr().out.startswith("auv-marl ")
    with pytest.raises(SystemExit) as exit_:
        main(["rollout", "--help"])
    assert exit_.value.code == 0 and "fit" in capsys.readouterr().out


def test_checkpoint_errors_name_the_path(tmp_path, capsys):
    import zipfile

    not_a_model = tmp_path / "notes.zip"
    with zipfile.ZipFile(not_a_model, "w") as archive:
        archive.writestr("readme.txt", "hello")
    folder = tmp_path / "some_dir"
    folder.mkdir()
    for spec, needle in ((f"learned:{not_a_model}", "not a stable-baselines3 PPO model"),
                         (f"learned:{folder}", "neither an RLlib algorithm checkpoint")):
        assert main(["evaluate", "training_small", "--policies", spec]) == 2
        err = capsys.readouterr().err
        assert needle in err and str(tmp_path) in err and len(err.strip().splitlines()) == 1


def test_a_model_path_with_a_comma_goes_through_policy(tmp_path, capsys):
    import shutil

    from auv_marl.training.learned import BUNDLED_TRIGGER

    odd = tmp_path / "a,b.zip"
    shutil.copy(BUNDLED_TRIGGER, odd)
    assert main(["evaluate", "training_small", "--policy", f"learned:{odd}", "--policies",
                 "always", "--episodes", "2", "--json"]) == 0
    import json

    report = json.loads(capsys.readouterr().out)
    assert set(report["triggers"]) == {"always", f"learned:{odd}"}
