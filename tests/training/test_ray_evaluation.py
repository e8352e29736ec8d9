"""``evaluate --engine ray``: the same episodes as parallel Ray tasks, identical results."""

import json
import sys
from pathlib import Path

import pytest

import auv_marl
from auv_marl.evaluation.ray_engine import chunks
from auv_marl.evaluation.triggers import evaluate

SPECS = ["learned", "always", "periodic:3", "et:0.1"]


def _short_scenario(tmp_path: Path, max_steps: int = 40) -> str:
    """training_small with shorter episodes, as a YAML path (Ray workers read it too)."""
    source = Path(auv_marl.__file__).resolve().parent.parent / "configs" / "scenarios"
    text = (source / "training_small.yaml").read_text(encoding="utf-8")
    assert "max_steps: 200" in text
    path = tmp_path / "training_small_short.yaml"
    path.write_text(text.replace("max_steps: 200", f"max_steps: {max_steps}"), encoding="utf-8")
    return str(path)


def test_chunks_keep_seed_order_and_cover_every_seed():
    seeds = list(range(100, 107))
    for n in (1, 2, 3, 7, 20):
        parts = chunks(seeds, n)
        assert len(parts) <= n and [s for p in parts for s in p] == seeds


def test_ray_engine_without_ray_names_the_extra(monkeypatch, capsys):
    from auv_marl.cli import main

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray → ImportError
    assert main(["evaluate", "training_small", "--policies", "always", "--episodes", "2",
                 "--engine", "ray"]) == 2
    assert "auv_marl[distributed]" in capsys.readouterr().err
    with pytest.raises(ValueError, match="engine"):
        evaluate("training_small", ["always"], episodes=2, engine="dask")


@pytest.mark.slow
def test_ray_engine_gives_identical_results_to_serial(tmp_path, capsys):
    ray = pytest.importorskip("ray")
    from auv_marl.cli import main
    from auv_marl.training.ray_cluster import init_ray

    scenario = _short_scenario(tmp_path)
    serial = evaluate(scenario, SPECS, episodes=3, seed=7)
    init_ray(num_cpus=2)
    try:
        parallel = evaluate(scenario, SPECS, episodes=3, seed=7, engine="ray")
        assert parallel == serial, "same seeds → bit-identical metrics and CIs"
        assert main(["evaluate", scenario, "--policies", ",".join(SPECS), "--episodes", "3",
                     "--seed", "7", "--engine", "ray", "--json"]) == 0
    finally:
        ray.shutdown()
    from_cli = json.loads(capsys.readouterr().out)
    assert from_cli["triggers"]["et:0.1"]["formation_rmse"]["mean"] == \
        serial["triggers"]["et:0.1"]["formation_rmse"]["mean"]
