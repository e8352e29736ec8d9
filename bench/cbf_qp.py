"""Median and p95 per-agent CBF-QP solve time (SPEC §5 filter) on scenario B.

Runs the CLF–CBF filter around the go-to-goal nominal of the reproduction and times every
per-agent QP (the dense active-set solver of ``auv_marl/baselines/qp.py``), reporting all
solves and the solves with an active CBF separately, plus a numpy-overhead reference
(``a + a`` on a 4-vector) measured in the same process, since the machine may be shared.
"""

from __future__ import annotations

import timeit

import numpy as np

import auv_marl
from auv_marl.baselines import cbf, go_to_goal  # noqa: F401
from auv_marl.baselines.policy import make_policy
from auv_marl.cli import run_episode
from auv_marl.evaluation.reproduce_lyap_opt import GOALS


def main() -> None:
    """Print the timings."""
    env = auv_marl.make_env("empc_obstacles")
    for nominal, params in (("go_to_goal", {"goals": GOALS}), ("formation_pd", {})):
        policy = make_policy("clf_cbf", nominal=nominal, nominal_params=params)
        run_episode(env, policy, seed=0)
        times = np.asarray(policy._qp_times) * 1e6
        print(f"clf_cbf({nominal}): {times.size} QPs, median {np.median(times):.1f} us, "
              f"p95 {np.percentile(times, 95):.1f} us, infeasible "
              f"{policy.stats()['infeasible_steps']}")
    a = np.ones(4)
    ref = timeit.timeit(lambda: a + a, number=20000) / 20000 * 1e6
    print(f"numpy reference: a + a on (4,) takes {ref:.2f} us here")


if __name__ == "__main__":
    main()
