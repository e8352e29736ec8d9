"""The benchmarks run against the versions a fresh install resolves: their imports and references.

Benchmarks print figures and are not run by the suite; this only checks that every module in
``bench/`` imports (its own code and each library it measures against) and that the mpe2
reference env it names exists and steps, so an API change upstream fails here, not in a user's
first benchmark run.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(f"bench_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("path", sorted(BENCH.glob("*.py")), ids=lambda p: p.stem)
def test_bench_module_imports_and_has_main(path):
    module = _load(path)
    assert callable(getattr(module, "main", None)), f"{path.name}: no main()"


def test_env_step_reference_is_the_installed_mpe2_simple_spread():
    module = _load(BENCH / "env_step.py")
    simple_spread = module.mpe_simple_spread()
    env = simple_spread.parallel_env(N=3, max_cycles=25)
    env.reset(seed=0)
    steps = module.random_action_loop(env, 0.05)
    assert steps > 0 and np.isfinite(steps)
