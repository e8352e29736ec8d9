"""Median and p95 per-agent CBF-QP solve time ([LYAP-OPT] filter) on scenario B.

Runs the CLF–CBF filter around two nominals on scenario B (seed 0, 400 steps, 2 followers:
800 per-agent QPs per run) and times every per-agent QP (the list-based solver of
``auv_marl/baselines/qp.py``, conversion from numpy and result included): all solves, and
separately the solves where the nominal input violated a row or bound so that the QP had to
correct it. Three configurations, in the same process:

- ``default``: the filter as shipped (unconstrained minimum, one-row relaxation, relaxation
  face, then the dual method from the relaxation);
- ``warm_start``: the filter's ``warm_start=True`` (previous active rows tried first);
- ``textbook``: the same solver with ``relax_first=False`` (dual method from the
  unconstrained minimum: the reference the fast paths are measured against).

Also reported: the whole per-agent filter call (building the CLF/CBF rows + QP), and a
numpy-overhead reference (``a + a`` on a 4-vector) and the load average, since the machine
may be shared (≈ 0.4–0.6 µs when it is idle). The goal (issue 3) is a median ≤ 30 µs.
"""

from __future__ import annotations

import functools
import os
import time
import timeit

import numpy as np

import auv_marl
from auv_marl.baselines import cbf, go_to_goal  # noqa: F401
from auv_marl.baselines.policy import make_policy
from auv_marl.baselines.qp import solve_projection_qp
from auv_marl.evaluation.reproduce_lyap_opt import GOALS
from auv_marl.rollout import run_episode

CONFIGS = {
    "default": ({}, solve_projection_qp),
    "warm_start": ({"warm_start": True}, solve_projection_qp),
    "textbook": ({}, functools.partial(solve_projection_qp, relax_first=False)),
}


def _stats(values_s: np.ndarray) -> str:
    us = values_s * 1e6
    return f"median {np.median(us):.1f} us, p95 {np.percentile(us, 95):.1f} us"


def _numpy_reference() -> float:
    a = np.ones(4)
    return min(timeit.repeat(lambda: a + a, number=2000, repeat=10)) / 2000 * 1e6


def main() -> None:
    """Print the timings."""
    print(f"numpy reference: a + a on (4,) takes {_numpy_reference():.2f} us here (best of "
          f"10); load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    env = auv_marl.make_env("empc_obstacles")
    try:
        for nominal, params in (("go_to_goal", {"goals": GOALS}), ("formation_pd", {})):
            for label, (options, solver) in CONFIGS.items():
                cbf.solve_projection_qp = solver
                policy = make_policy("clf_cbf", nominal=nominal, nominal_params=params,
                                     **options)
                filter_times: list[float] = []
                inner = policy.filter_velocity

                def timed(*args, _inner=inner, _times=filter_times):
                    start = time.perf_counter()
                    out = _inner(*args)
                    _times.append(time.perf_counter() - start)
                    return out

                policy.filter_velocity = timed
                run_episode(env, policy, seed=0)
                times = np.asarray(policy._qp_times)
                corrected = np.asarray(policy._qp_corrected)
                print(f"clf_cbf({nominal}) {label:10s}: {times.size} QPs: all {_stats(times)}; "
                      f"{int(corrected.sum())} correcting: {_stats(times[corrected])}; "
                      f"infeasible {policy.stats()['infeasible_steps']}; "
                      f"whole filter call {_stats(np.asarray(filter_times))}")
    finally:
        cbf.solve_projection_qp = solve_projection_qp
    print(f"numpy reference: a + a on (4,) takes {_numpy_reference():.2f} us here (best of "
          f"10); load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
