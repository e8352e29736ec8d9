"""The projection QP solver (``auv_marl/baselines/qp.py``): every exact path (unconstrained
minimum, guessed face, one-row relaxation, relaxation face, dual method) returns the same
certified KKT point, on random problems and on problems recorded from the CLF–CBF filter in
scenario B; a guessed face, right or wrong, never changes the answer."""

from __future__ import annotations

import numpy as np
import pytest

import auv_marl
from auv_marl.baselines import cbf, go_to_goal  # noqa: F401  (registers the policies)
from auv_marl.baselines import qp as qp_module
from auv_marl.baselines.policy import make_policy
from auv_marl.baselines.qp import solve_projection_qp
from auv_marl.rollout import run_episode

GOALS = {"auv_1": [60.0, 33.0, -5.0], "auv_2": [60.0, 33.0, -5.0]}


def _normals(result, m, n, a):
    rows = []
    for j in result.active:
        e = np.zeros(n)
        if j < m:
            e = a[j]
        elif j < m + n:
            e[j - m] = 1.0
        else:
            e[j - m - n] = -1.0
        rows.append(e)
    return np.array(rows).reshape(-1, n)


def _assert_kkt(problem, result, tol=1e-7):
    """Independent optimality certificate: feasibility, multipliers ≥ 0, active constraints
    tight, and stationarity W(x − x₀) = Σ multiplier · normal (bound normals ±e_i)."""
    x0, w, a, b, lower, upper = problem
    m, n = a.shape
    x = result.x
    scale = 1.0 + np.abs(x).max()
    assert result.feasible
    assert np.all(a @ x - b >= -tol * scale * (1 + np.linalg.norm(a, axis=1)))
    assert np.all(x >= lower - tol * scale) and np.all(x <= upper + tol * scale)
    assert np.all(result.multipliers >= -1e-12)
    normals = _normals(result, m, n, a)
    targets = [b[j] if j < m else (lower[j - m] if j < m + n else -upper[j - m - n])
               for j in result.active]
    np.testing.assert_allclose(normals @ x, targets, atol=tol * scale * 10)
    np.testing.assert_allclose(w * (x - x0), normals.T @ result.multipliers,
                               atol=1e-6 * (1 + np.abs(w * (x - x0)).max()))


def test_relaxation_path_and_textbook_dual_method_agree_and_are_kkt_points(
        random_projection_qp):
    rng = np.random.default_rng(11)
    n_feasible = 0
    for _ in range(300):
        problem = random_projection_qp(rng)
        fast = solve_projection_qp(*problem)
        textbook = solve_projection_qp(*problem, relax_first=False)
        assert fast.feasible == textbook.feasible
        if not fast.feasible:
            continue
        n_feasible += 1
        _assert_kkt(problem, fast)
        _assert_kkt(problem, textbook)
        np.testing.assert_allclose(fast.x, textbook.x, atol=1e-7)
    assert 100 < n_feasible < 300


def test_warm_start_from_right_and_wrong_faces_returns_the_cold_answer():
    """A sequence of slowly drifting problems: warm-started from the previous active set
    (right most of the time), and from random wrong guesses (bounds on both sides of a
    coordinate, dependent rows, too many constraints), the answer is the cold one."""
    rng = np.random.default_rng(5)
    n, m = 4, 5
    a = rng.normal(size=(m, n))
    b = rng.normal(size=m) + 1.0
    x0 = rng.normal(size=n)
    w = np.array([1.0, 2.0, 0.5, 1.0])
    upper = np.array([1.5, 1.5, 1.5, np.inf])
    lower = -upper
    previous: tuple[int, ...] = ()
    hits = 0
    for _ in range(150):
        a = a + 0.05 * rng.normal(size=a.shape)
        b = b + 0.05 * rng.normal(size=m)
        x0 = x0 + 0.1 * rng.normal(size=n)
        problem = (x0, w, a, b, lower, upper)
        cold = solve_projection_qp(*problem)
        warm = solve_projection_qp(*problem, warm_start=previous)
        assert warm.feasible == cold.feasible
        if cold.feasible:
            _assert_kkt(problem, warm)
            np.testing.assert_allclose(warm.x, cold.x, atol=1e-8)
        hits += sum(j < m for j in previous) >= 2 and warm.iterations == 1
        for size in (2, 3, 4, 5, 7):
            wrong = tuple(int(j) for j in rng.choice(m + 2 * n, size, replace=size > 5))
            guessed = solve_projection_qp(*problem, warm_start=wrong)
            assert guessed.feasible == cold.feasible
            if cold.feasible:
                np.testing.assert_allclose(guessed.x, cold.x, atol=1e-8)
        previous = cold.active
    assert hits > 10  # the right guess is taken as such (one face check, nothing else)


def test_warm_start_index_out_of_range_raises():
    with pytest.raises(ValueError, match="warm_start: constraint index 9"):
        solve_projection_qp(np.zeros(2), np.ones(2), np.ones((1, 2)), np.ones(1),
                            warm_start=(0, 9))


def test_infeasible_relaxation_is_reported():
    """One row that the box cannot reach, next to a harmless one: the relaxation on the
    violated row is empty, so (QP) is infeasible."""
    box = np.ones(2)
    result = solve_projection_qp(np.zeros(2), np.ones(2), np.array([[1.0, 1.0], [1.0, 0.0]]),
                                 np.array([3.0, -5.0]), -box, box)
    assert not result.feasible
    assert not solve_projection_qp(np.zeros(2), np.ones(2), np.array([[1.0, 1.0], [1.0, 0.0]]),
                                   np.array([3.0, -5.0]), -box, box, relax_first=False).feasible


@pytest.fixture(scope="module")
def recorded_filter_problems():
    """Per-agent QPs the filter builds in scenario B around both nominals (first 150 steps)."""
    problems = []
    original = cbf.solve_projection_qp

    def record(x0, w, a, b, lower, upper, **kwargs):
        problems.append((x0.copy(), w.copy(), a.copy(), b.copy(), lower.copy(), upper.copy()))
        return original(x0, w, a, b, lower, upper, **kwargs)

    env = auv_marl.make_env("empc_obstacles")
    cbf.solve_projection_qp = record
    try:
        for nominal, params in (("go_to_goal", {"goals": GOALS}), ("formation_pd", {})):
            run_episode(env, make_policy("clf_cbf", nominal=nominal, nominal_params=params),
                        seed=0, steps=150)
    finally:
        cbf.solve_projection_qp = original
    return problems


def test_recorded_filter_problems_every_path_agrees(recorded_filter_problems, monkeypatch):
    """On the filter's own problems every path is exercised, and each returns the certified
    KKT point of the textbook dual method; warm starts from the previous problem's active
    rows, taken by index (right when the rows kept their order, wrong when an obstacle came
    into or left sensing range), change nothing."""
    calls = {"_one_row": 0, "_face": 0, "_dual_active_set": 0}
    for name in calls:
        inner = getattr(qp_module, name)

        def counted(*args, _inner=inner, _name=name):
            calls[_name] += 1
            return _inner(*args)

        monkeypatch.setattr(qp_module, name, counted)
    previous: tuple[int, ...] = ()
    n_corrected = 0
    for problem in recorded_filter_problems:
        m = problem[2].shape[0]
        fast = solve_projection_qp(*problem)
        textbook = solve_projection_qp(*problem, relax_first=False)
        warm = solve_projection_qp(*problem, warm_start=tuple(j for j in previous if j < m))
        assert fast.feasible and textbook.feasible and warm.feasible
        _assert_kkt(problem, fast)
        np.testing.assert_allclose(fast.x, textbook.x, atol=1e-8)
        np.testing.assert_allclose(warm.x, textbook.x, atol=1e-8)
        n_corrected += bool(fast.active)
        previous = fast.active
    assert n_corrected > 100
    assert all(count > 10 for count in calls.values()), calls


def test_matches_daqp_on_random_problems(random_projection_qp):
    """Cross-check against an independent dual active-set solver, DAQP (Arnström et al. 2022).

    Same minimiser (1e-6) wherever DAQP finds the problem feasible, and the same verdict.
    """
    import daqp  # dev extra: the cross-check runs wherever the README install ran
    rng = np.random.default_rng(2026)
    compared = infeasible = 0
    for _ in range(400):
        x0, w, a, b, lower, upper = random_projection_qp(rng, max_n=7, max_m=8)
        n = len(x0)
        big = 1e30
        lo = np.concatenate([np.where(np.isfinite(lower), lower, -big), b])
        hi = np.concatenate([np.where(np.isfinite(upper), upper, big), np.full(len(b), big)])
        x_ref, _, exitflag, _ = daqp.solve(np.diag(w), -w * x0, a.reshape(len(b), n), hi, lo,
                                           np.zeros(n + len(b), dtype=np.int32))
        ours = solve_projection_qp(x0, w, a, b, lower, upper)
        if exitflag == -1:  # DAQP: infeasible
            assert not ours.feasible
            infeasible += 1
            continue
        assert exitflag == 1 and ours.feasible
        np.testing.assert_allclose(ours.x, x_ref, atol=1e-6)
        compared += 1
    assert compared > 250 and infeasible > 5, (compared, infeasible)
