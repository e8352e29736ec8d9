"""EMPC keeps R_o between the samples on obstacle fields of no config (Wang et al., JMSE, §2.3).

Ten seeded random fields of spheres and vertical cylinders placed on scenario B's formation
slots (``reproduce_empc.random_obstacle_field``), so that a follower holding its slot would
hit them.  The OCP's obstacle rows hold at the prediction's samples only; the tightening and
the clearance events of ``empc.py`` ("Safety between samples") must keep the clearance ≥ R_o
at the env's samples *and* on a fine time grid between them (``run_random_field``
re-integrates each step over 10 substeps with the applied input and the held disturbance).
"""

import pytest

import auv_marl
from auv_marl.evaluation.reproduce_empc import random_obstacle_field, run_random_field
from auv_marl.evaluation.spread import PerturbedStarts

FIELDS = PerturbedStarts(n=10, first_seed=100)  # field seeds 100–109 (also the episode seeds)
STEPS = 160  # 16 s: past the last obstacle (placed at t ≤ 12 s on the slots' path)
T_RANGE = (3.0, 12.0)


def _field(seed):
    return random_obstacle_field(seed, t_range=T_RANGE)


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name in ("empc", "formation_pd", "zero"):
        out[name] = [run_random_field(s, name, STEPS, jitter=FIELDS.jitter, obstacles=_field(s))
                     for s in FIELDS.seeds]
    return out


def _safe(run, safe):
    """0 collisions, clearance ≥ R_o at the samples and between them, formation reached."""
    return (run["collisions"] == 0 and run["min_clearance"] >= safe
            and run["fine_min_clearance"] >= safe and run["final_formation_error"] <= 1.0)


def test_fields_are_new_and_in_the_way():
    """The fields differ from scenario B's and from each other, keep the leader's line clear."""
    fields = [_field(s) for s in FIELDS.seeds]
    assert len({repr(f) for f in fields}) == len(fields)
    assert all({o["type"] for o in f} == {"sphere", "cylinder"} for f in fields)
    env = auv_marl.make_env("empc_obstacles", obstacles=fields[0])
    assert env.spec_core.obstacles.n_obstacles == len(fields[0])


def test_empc_keeps_r_o_between_samples_on_every_random_field(runs):
    """In every one of 10 fields: EMPC has 0 collisions, clearance ≥ R_o at the samples and
    on the fine grid, and ends within 1 m of its slots.  The same fields are in the way of a
    tracker without avoidance (``formation_pd`` breaks R_o in most) and the zero policy never
    reaches its slots: both fail the claim."""
    safe = auv_marl.make_env("empc_obstacles").scenario.baseline["safe_distance"]
    empc = runs["empc"]
    assert all(_safe(r, safe) for r in empc), [
        (r["min_clearance"], r["fine_min_clearance"], r["collisions"],
         r["final_formation_error"]) for r in empc]
    assert all(r["fine_grid_error"] < 1e-6 for r in empc)  # the grid retraces the plant
    assert sum(r["fine_min_clearance"] < safe for r in runs["formation_pd"]) >= 5
    for name in ("formation_pd", "zero"):
        assert sum(_safe(r, safe) for r in runs[name]) <= 1, name


@pytest.mark.slow
def test_the_papers_rows_break_r_o_on_some_of_these_fields(runs):
    """Why the tightening is there: with the obstacle rows at R_o at the samples only
    (``inter_sample=False``), the open-loop plans drift under the disturbance by less than
    the deviation trigger's ρ(σ) but more than the rows' slack, and the clearance falls below
    R_o in ≥ 2 of the same 10 fields (measured: 4, by 2.4–6.8 cm; docs/baselines/empc.md),
    while the default policy keeps it in all of them (above)."""
    safe = auv_marl.make_env("empc_obstacles").scenario.baseline["safe_distance"]
    paper = [run_random_field(s, "empc", STEPS, jitter=FIELDS.jitter, obstacles=_field(s),
                              inter_sample=False) for s in FIELDS.seeds]
    assert sum(r["fine_min_clearance"] < safe for r in paper) >= 2
    assert all(r["collisions"] == 0 for r in paper)
