"""Tests for the Lyapunov–Krasovskii LMI certificate ([LMI], Theorem 1 reconstructed)."""

import dataclasses
import json

import numpy as np
import pytest

from auv_marl.baselines import lmi
from auv_marl.baselines.input_sets import paper_input_set, radial_projection
from auv_marl.baselines.lmi import (
    ConsensusLMIProblem,
    certified_radius,
    certify,
    certify_cached,
    lift_to_paper_coordinates,
    max_certified_rate,
    paper_problem,
    rate_upper_bound,
    search_gains,
    verify_solution,
)
from auv_marl.baselines.lmi_synthesis import synthesize_gains

CERT_ALPHA1 = 0.002  # certifiable with the paper's gains; the paper's 0.136 is not (see docs)


def small_problem(**kw) -> ConsensusLMIProblem:
    """Two followers in a chain behind the leader, faster gains (cheap SDPs)."""
    L, L0 = np.array([[0.0, 0.0], [-1.0, 1.0]]), np.diag([1.0, 0.0])
    args = dict(T=0.5, m=0, M=2, k_p=0.02, k_v=0.3, alpha1=0.002)
    return ConsensusLMIProblem(L, L0, L, L0, **{**args, **kw})


def simulate(problem, tau_p, tau_v, steps, delta0, h_fn=None):
    """Per-axis error dynamics δ(k+1) = Aδ + A_p δ(k−τ_p) + A_v δ(k−τ_v), history ≡ δ0."""
    traj = [delta0.copy()] * (problem.M + 1)
    fixed = problem.stacked_dynamics()
    for k in range(steps):
        A, A_p, A_v = fixed if h_fn is None else problem.stacked_dynamics(h_fn(k))
        tp, tv = tau_p(k), tau_v(k)
        assert problem.m <= tp <= problem.M and problem.m <= tv <= problem.M
        traj.append(A @ traj[-1] + A_p @ traj[-1 - tp] + A_v @ traj[-1 - tv])
    return np.array(traj[problem.M :])


def paper_delays(T=0.5):
    """§5 schedule: 0 for t < 4 s, then 1 + cos(πt/2), 1 + sin(πt/2) rounded to steps."""
    tp = lambda k: 0 if k * T < 4 else int(round(1 + np.cos(np.pi * k * T / 2)))  # noqa: E731
    tv = lambda k: 0 if k * T < 4 else int(round(1 + np.sin(np.pi * k * T / 2)))  # noqa: E731
    return tp, tv


def envelope_ratio(problem, cert, traj):
    z = np.linalg.norm(traj[0])
    bound = cert.alpha2 * np.exp(-problem.alpha1 * np.arange(len(traj))) * z
    return float(np.max(np.linalg.norm(traj, axis=1) / bound))


@pytest.fixture(scope="module")
def paper_cert():
    problem = paper_problem(alpha1=CERT_ALPHA1)
    return problem, certify(problem)


def test_paper_configuration_is_certified(paper_cert):
    problem, cert = paper_cert
    assert cert.feasible, cert.status
    assert cert.status.startswith("certified")
    assert cert.min_eigenvalue_margin >= 1e-7
    assert 1.0 <= cert.alpha2 < 1e3
    assert set(cert.matrices) == {"P", "P2", "P3", "P4", "R_p", "R_v", "Q_p", "Q_v"}
    assert np.linalg.eigvalsh(cert.matrices["P"])[0] > 0
    assert verify_solution(problem, cert.matrices).passed
    jensen = certify(problem, method="jensen")
    assert jensen.feasible and set(jensen.matrices) == {"P", "P2", "P3", "R_p", "R_v"}


def test_paper_rate_is_not_certifiable():
    problem = paper_problem()  # alpha1 = 0.136 as printed
    bound = rate_upper_bound(problem)
    assert 0.0024 < bound < 0.0025  # constant delays (2, 0): spectral radius 0.99755
    quick = certify(problem)
    assert not quick.feasible and "necessary condition" in quick.status
    assert not certify(problem, precheck=False).feasible  # and the LMI agrees


def test_no_gains_reach_the_printed_rate_but_the_growth_reading_gives_alpha2_near_2():
    from auv_marl.evaluation.reproduce_lmi import best_decay_rate_over_gains

    problem = paper_problem()
    best, k_p, k_v = best_decay_rate_over_gains(problem)
    assert 0 < best < problem.alpha1 / 10  # 0.0113 at the best grid gains vs 0.136 printed
    growth = lmi.certify_growth_reading(problem)
    assert growth.feasible and 1.0 <= growth.alpha2 < 3.0  # paper: alpha2 = 2
    assert problem.alpha1 == 0.136  # the caller's problem is untouched


def test_certificate_is_not_vacuous():
    base = paper_problem(alpha1=0.0)
    big_gains = dataclasses.replace(base, k_p=50 * base.k_p, k_v=50 * base.k_v)
    long_delay = dataclasses.replace(base, M=40)
    assert not certify(big_gains, precheck=False).feasible
    assert not certify(long_delay, precheck=False).feasible
    assert rate_upper_bound(long_delay) < 0 and rate_upper_bound(big_gains) < 0


def test_simulation_cross_check(paper_cert):
    problem, cert = paper_cert
    rng = np.random.default_rng(0)
    tp, tv = paper_delays()
    rand = rng.integers(problem.m, problem.M + 1, size=(2000, 2))
    schedules = [(tp, tv), (lambda k: rand[k, 0], lambda k: rand[k, 1]), (lambda k: 2, lambda k: 0)]
    for _ in range(3):
        delta0 = rng.normal(size=2 * problem.n_followers)
        for f, g in schedules:
            traj = simulate(problem, f, g, 2000, delta0)
            assert envelope_ratio(problem, cert, traj) <= 1.0
            # slowest mode decays like e^{-0.00245 k}
            assert np.linalg.norm(traj[-1]) < 0.25 * np.linalg.norm(delta0)
    # an uncertified configuration (M = 40, constant worst delay): the error grows
    unstable = dataclasses.replace(problem, M=40, alpha1=0.0)
    delta0 = rng.normal(size=2 * problem.n_followers)
    traj = simulate(unstable, lambda k: 40, lambda k: 40, 2000, delta0)
    assert np.linalg.norm(traj[-1]) > 10 * np.linalg.norm(delta0)


def test_verification_rejects_perturbed_solutions(paper_cert):
    problem, cert = paper_cert
    eye = np.eye(problem.n_followers)

    def margin(gamma):
        mats = dict(cert.matrices, P2=cert.matrices["P2"] + gamma * eye)
        return verify_solution(problem, mats)

    hi = 1e-9
    while margin(hi).margin > -1e-5:
        hi *= 2

    def find(lo_target, hi_target):
        lo, up = 0.0, hi
        for _ in range(200):
            mid = 0.5 * (lo + up)
            result = margin(mid)
            if lo_target <= result.margin <= hi_target:
                return result
            lo, up = (mid, up) if result.margin > hi_target else (lo, mid)
        raise AssertionError("bisection failed")

    violated = find(-2e-6, -0.5e-6)  # Ω has an eigenvalue ≈ +1e-6 σ
    assert not violated.passed and "LMI" in violated.detail
    too_thin = find(1e-9, 5e-8)  # negative definite, but not by a margin above solver tolerance
    assert not too_thin.passed
    assert find(2e-7, 8e-7).passed
    assert not verify_solution(problem, {k: v for k, v in cert.matrices.items() if k != "P"}).passed
    skew = dict(cert.matrices, P=cert.matrices["P"] + np.triu(np.ones((10, 10)), 1))
    assert "symmetric" in verify_solution(problem, skew).detail


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(T=0.0), "T"),
        (dict(T="fast"), "T"),
        (dict(m=-1), "m"),
        (dict(m=3, M=2), "m"),
        (dict(M=1.5), "M"),
        (dict(k_p=0.0), "k_p"),
        (dict(k_v=float("nan")), "k_v"),
        (dict(alpha1=-0.1), "alpha1"),
        (dict(rho_lower=0.0), "rho_lower"),
        (dict(h_lower=1.5), "h_lower"),
        (dict(L_p=np.ones((2, 3))), "L_p"),
        (dict(L_v0=np.eye(3)), "L_v0"),
        (dict(L_p=np.array([[1.0, 0.0], [-1.0, 1.0]])), "L_p"),
        (dict(L_p0=np.array([[1.0, 0.5], [0.0, 0.0]])), "L_p0"),
        (dict(L_v=np.zeros((2, 2)), L_v0=np.diag([1.0, 0.0])), "Assumption 2"),
    ],
)
def test_invalid_input_names_the_argument(kwargs, name):
    L, L0 = np.array([[0.0, 0.0], [-1.0, 1.0]]), np.diag([1.0, 0.0])
    args = dict(L_p=L, L_p0=L0, L_v=L, L_v0=L0, T=0.5, m=0, M=2, k_p=0.02, k_v=0.3, alpha1=0.0)
    with pytest.raises(ValueError, match=name):
        ConsensusLMIProblem(**{**args, **kwargs})


def test_invalid_certify_options():
    with pytest.raises(ValueError, match="method"):
        certify(small_problem(), method="free-weighting")
    n = 9
    L = np.eye(n) - np.eye(n, k=-1)
    L[0, 0] = 0.0
    L0 = np.diag([1.0] + [0.0] * (n - 1))
    big = ConsensusLMIProblem(L, L0, L, L0, T=0.5, m=0, M=2, k_p=0.02, k_v=0.3, alpha1=0.0,
                              h_lower=0.5)
    with pytest.raises(ValueError, match="h_lower"):
        certify(big)


def test_kronecker_reduction_matches_paper_coordinates():
    problem = paper_problem()
    n, T, kp, kv = problem.n_followers, problem.T, problem.k_p, problem.k_v
    I5, Z5 = np.eye(5), np.zeros((5, 5))
    C_I = np.kron(np.eye(n), np.block([[I5, T * I5], [Z5, I5]]))  # eq. (15)/(24)
    pos = np.block([[T**2 / 2 * kp * I5, Z5], [T * kp * I5, Z5]])
    vel = np.block([[Z5, T**2 / 2 * kv * I5], [Z5, T * kv * I5]])
    B_p = -np.kron(problem.L_p + problem.L_p0, pos)
    B_v = -np.kron(problem.L_v + problem.L_v0, vel)
    A, A_p, A_v = problem.stacked_dynamics()
    np.testing.assert_allclose(lift_to_paper_coordinates(A), C_I)
    np.testing.assert_allclose(lift_to_paper_coordinates(A_p), B_p)
    np.testing.assert_allclose(lift_to_paper_coordinates(A_v), B_v)


def test_scaling_box_and_saturated_loop(paper_cert):
    rng = np.random.default_rng(3)
    boxed = small_problem(h_lower=0.5)
    cert = certify(boxed)
    assert cert.feasible, cert.status
    hs = rng.uniform(0.5, 1.0, size=(1500, 2))
    rand = rng.integers(0, 3, size=(1500, 2))
    for _ in range(3):
        delta0 = rng.normal(size=4)
        traj = simulate(boxed, lambda k: rand[k, 0], lambda k: rand[k, 1], 1500, delta0,
                        h_fn=lambda k: hs[k])
        assert envelope_ratio(boxed, cert, traj) <= 1.0
    # full 5-axis loop with S_U (paper set), started inside the certified radius
    problem, cert = paper_cert
    radius = certified_radius(problem, cert)
    assert radius > 0
    U, n, T = paper_input_set(), problem.n_followers, problem.T
    LP, LV = problem.L_p + problem.L_p0, problem.L_v + problem.L_v0
    X = rng.normal(size=(n, 5))
    V = rng.normal(size=(n, 5))
    scale = 0.9 * radius / np.sqrt(np.sum(X**2) + np.sum(V**2))
    X, V = X * scale, V * scale
    z = np.sqrt(np.sum(X**2) + np.sum(V**2))
    hist, tp, tv = [(X, V)] * (problem.M + 1), *paper_delays()
    for k in range(1500):
        Xd, Vd = hist[-1 - tp(k)][0], hist[-1 - tv(k)][1]
        pi = -problem.k_p * LP @ Xd - problem.k_v * LV @ Vd  # eq. (19)
        u = np.stack([radial_projection(row, U) for row in pi])
        assert all(U.contains(row) for row in u)
        X, V = hist[-1]
        hist.append((X + T * V + T**2 / 2 * u, V + T * u))
        err = np.sqrt(np.sum(hist[-1][0] ** 2) + np.sum(hist[-1][1] ** 2))
        assert err <= cert.alpha2 * np.exp(-problem.alpha1 * (k + 1)) * z


def test_rate_bisection_and_gain_search():
    problem = small_problem()
    rate, cert = max_certified_rate(problem, rel_tol=0.1)
    assert cert.feasible and 0 < rate < rate_upper_bound(problem)
    too_fast = dataclasses.replace(problem, alpha1=1.2 * rate_upper_bound(problem))
    assert not certify(too_fast).feasible
    search = search_gains(
        problem, k_p_grid=[0.005, 0.02], k_v_grid=[0.1, 0.3], top=2, rel_tol=0.25
    )
    assert len(search.candidates) == 4
    assert search.certificate is not None and search.certificate.feasible
    assert search.alpha1 == max(row[3] for row in search.candidates if not np.isnan(row[3]))
    no_delay = certify(small_problem(M=0, alpha1=0.01))
    assert no_delay.feasible and set(no_delay.matrices) == {"P"}


def test_cache_round_trip(tmp_path, monkeypatch):
    problem = small_problem()
    first = certify_cached(problem, cache_dir=tmp_path)
    files = list(tmp_path.glob("*.json"))
    assert len(files) == 1 and first.feasible
    stored = json.loads(files[0].read_text())
    assert stored["key"]["problem"]["k_p"] == problem.k_p

    def no_solve(*args, **kwargs):
        raise AssertionError("should have been served from the cache")

    monkeypatch.setattr(lmi, "certify", no_solve)
    second = certify_cached(problem, cache_dir=tmp_path)
    assert (second.feasible, second.alpha2, second.status) == (first.feasible, first.alpha2,
                                                              first.status)
    for name, value in first.matrices.items():
        np.testing.assert_array_equal(second.matrices[name], value)
    monkeypatch.undo()
    # a tampered cache entry fails re-verification and is recomputed
    stored["matrices"]["P"] = (-np.eye(4)).tolist()
    files[0].write_text(json.dumps(stored))
    assert certify_cached(problem, cache_dir=tmp_path).feasible
    # the environment variable moves the default root; infeasible results are cached too
    monkeypatch.setenv("AUV_MARL_CACHE", str(tmp_path / "root"))
    bad = certify_cached(paper_problem())
    assert not bad.feasible and np.isnan(bad.min_eigenvalue_margin)
    assert len(list((tmp_path / "root" / "lmi").glob("*.json"))) == 1
    assert not certify_cached(paper_problem()).feasible


def test_theorem2_synthesis_certifies_a_rate_the_starting_gains_cannot():
    start = small_problem(k_p=0.002, k_v=0.08, alpha1=0.0)
    target = 1.02 * rate_upper_bound(start)  # provably out of reach for the starting gains
    result = synthesize_gains(dataclasses.replace(start, alpha1=target), max_iterations=15)
    assert result.k_p is not None, result.status
    tuned = dataclasses.replace(start, k_p=result.k_p, k_v=result.k_v, alpha1=target)
    assert result.certificate.feasible
    assert verify_solution(tuned, result.certificate.matrices).passed
    assert rate_upper_bound(tuned) > target
    assert len(result.history) == result.iterations and result.history[-1][3]


def test_theorem2_synthesis_needs_stabilising_starting_gains():
    with pytest.raises(ValueError, match="not certified even at alpha1 = 0"):
        synthesize_gains(small_problem(k_p=2.0, k_v=20.0, alpha1=0.001))
    with pytest.raises(ValueError, match="M = 0"):
        synthesize_gains(small_problem(M=0))


@pytest.mark.slow
def test_theorem2_synthesis_beats_the_paper_gains_on_the_paper_problem():
    paper_cap = rate_upper_bound(paper_problem())
    result = synthesize_gains(paper_problem(alpha1=0.003), max_iterations=15)
    assert 0.003 > paper_cap and result.certificate is not None
    assert result.certificate.feasible, result.status


def test_slowest_mode_sets_the_one_percent_time_of_the_delay_free_loop():
    """``reproduce_lmi.slowest_modes``: the pole it reports is the decay a simulation shows."""
    from auv_marl.evaluation.reproduce_lmi import slowest_modes

    problem = lmi.paper_problem()
    modes = slowest_modes(problem)
    A, A_p, A_v = problem.stacked_dynamics()
    closed = A + A_p + A_v
    state = np.random.default_rng(0).normal(size=closed.shape[0])
    steps = 10600  # long enough for the slowest mode to dominate
    norms = [np.linalg.norm(state)]
    for _ in range(steps):
        state = closed @ state
        norms.append(np.linalg.norm(state))
    # envelope: the pair oscillates with a ~295 s period, so take maxima over 600-step windows
    early, late = max(norms[2000:2600]), max(norms[10000:10600])
    rate = np.log(late / early) / (8000 * problem.T)
    assert rate == pytest.approx(modes["delay_free_pole"][0], rel=0.05)
    assert modes["one_percent_bound_s"] == pytest.approx(np.log(100) * modes["time_constant_s"])
    assert modes["same_graph_pole"][0] < 5 * modes["delay_free_pole"][0]  # one graph: faster
