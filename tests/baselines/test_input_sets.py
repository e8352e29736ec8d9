"""Tests for the nonconvex input sets and the radial constraint operator S_U ([LMI])."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from auv_marl.baselines.input_sets import (
    MembershipSet,
    StarShapedSet,
    UnionOfBalls,
    paper_input_set,
    radial_projection,
    radial_projection_batch,
    radial_scaling,
)

U = paper_input_set()
vectors5 = arrays(np.float64, 5, elements=st.floats(-50, 50, allow_nan=False))


def _bisection_twin(ball_set: UnionOfBalls, tol: float = 1e-10) -> MembershipSet:
    c, r = ball_set.centers, ball_set.radii
    outer = float(np.max(np.linalg.norm(c, axis=1) + r))

    def strict(y):  # exact membership, no tolerance
        return bool(np.any(np.linalg.norm(y - c, axis=1) <= r))

    return MembershipSet(strict, outer_radius=outer, tol=tol, dim=ball_set.dim)


def test_protocol_and_paper_set_geometry():
    assert isinstance(U, StarShapedSet)
    assert isinstance(_bisection_twin(U), StarShapedSet)
    a = np.array([1.0, 1.0, 0, 0, 0]) / np.sqrt(2)
    assert U.radial_limit(a) == pytest.approx(1 + np.sqrt(2))
    assert U.radial_limit(-a) == pytest.approx(1 + np.sqrt(2))
    for e in np.eye(5)[2:]:  # orthogonal to (1,1,0,0,0): only the central ball, rho_lower = 1
        assert U.radial_limit(e) == pytest.approx(1.0)
    assert U.radial_limit(np.array([1.0, -1, 0, 0, 0])) == pytest.approx(1.0)
    rng = np.random.default_rng(0)
    dirs = rng.normal(size=(2000, 5))
    limits = [U.radial_limit(d / np.linalg.norm(d)) for d in dirs]
    assert min(limits) >= 1.0 - 1e-12 and max(limits) <= 1 + np.sqrt(2) + 1e-12


@settings(max_examples=300, deadline=None)
@given(vectors5)
def test_projection_lands_in_set_and_is_a_shrunk_copy(y):
    p = radial_projection(y, U)
    assert U.contains(p)
    norm = np.linalg.norm(y)
    if norm == 0:
        assert np.all(p == 0)
        return
    scale = float(p @ y) / norm**2
    assert -1e-12 <= scale <= 1 + 1e-12
    np.testing.assert_allclose(p, scale * y, atol=1e-12 * (1 + norm))
    assert radial_scaling(y, U) == pytest.approx(scale, abs=1e-12)
    if U.contains(y):
        np.testing.assert_array_equal(p, y)
    else:  # on the boundary (possibly tangent to a ball): a little further out is outside
        assert not U.contains(p * (1 + 1e-3))


@settings(max_examples=60, deadline=None)
@given(vectors5)
def test_bisection_agrees_with_exact_union_of_balls(y):
    if np.linalg.norm(y) < 1e-9:
        return
    d = y / np.linalg.norm(y)
    # tol 1e-6: along directions tangent to a sphere (e.g. e1 and the side balls) membership
    # is numerically flat, so no bisection can resolve the limit below ~sqrt(eps) ~ 1e-8
    twin = _bisection_twin(U, tol=1e-6)
    exact, approx = U.radial_limit(d), twin.radial_limit(d)
    assert abs(approx - exact) <= twin.tol


def test_bisection_is_tight_on_generic_directions():
    twin = _bisection_twin(U, tol=1e-10)
    rng = np.random.default_rng(1)
    for d in rng.normal(size=(50, 5)):
        d /= np.linalg.norm(d)
        exact = U.radial_limit(d)
        assert exact - 1e-10 - 1e-12 <= twin.radial_limit(d) <= exact + 1e-12


def test_gap_case_uses_first_connected_segment():
    # ball around 0 (reach 1 along +x) and a detached ball on [2, 3] along +x
    gap = UnionOfBalls(centers=[[0.0, 0.0], [2.5, 0.0]], radii=[1.0, 0.5])
    ex = np.array([1.0, 0.0])
    assert gap.radial_limit(ex) == pytest.approx(1.0)  # not the max over balls (3.0)
    assert _bisection_twin(gap).radial_limit(ex) == pytest.approx(1.0, abs=1e-9)
    far = np.array([2.5, 0.0])  # inside the detached ball, beyond the gap
    assert gap.contains(far)
    np.testing.assert_allclose(radial_projection(far, gap), [1.0, 0.0])
    # touching balls (no gap) merge into one segment
    touch = UnionOfBalls(centers=[[0.0, 0.0], [2.0, 0.0]], radii=[1.0, 1.0])
    assert touch.radial_limit(ex) == pytest.approx(3.0)
    # overlapping balls: the segment continues through the second ball
    chain = UnionOfBalls(centers=[[0.0, 0.0], [1.5, 0.0], [3.0, 0.0]], radii=[1.0, 1.0, 1.0])
    assert chain.radial_limit(ex) == pytest.approx(4.0)
    assert chain.radial_limit(-ex) == pytest.approx(1.0)


def test_ball_not_containing_origin_but_star_shaped_union():
    # the paper's side balls do not contain 0 yet their ray intervals start inside [0, 1]
    side = UnionOfBalls(centers=[[0.0, 0.0], [1.0, 1.0]], radii=[1.0, 1.0])
    d = np.array([1.0, 1.0]) / np.sqrt(2)
    assert side.radial_limit(d) == pytest.approx(1 + np.sqrt(2))


def test_origin_outside_raises():
    with pytest.raises(ValueError, match="origin"):
        UnionOfBalls(centers=[[2.0, 0.0]], radii=[1.0])
    with pytest.raises(ValueError, match="origin"):
        MembershipSet(lambda y: np.linalg.norm(y - 3) <= 1, outer_radius=5.0, dim=2)
    lazy = MembershipSet(lambda y: np.linalg.norm(y - 3) <= 1, outer_radius=5.0)
    with pytest.raises(ValueError, match="origin"):
        lazy.radial_limit(np.array([1.0, 0.0]))


def test_invalid_arguments_name_the_argument():
    with pytest.raises(ValueError, match="radii"):
        UnionOfBalls(centers=[[0.0, 0.0]], radii=[-1.0])
    with pytest.raises(ValueError, match="centers"):
        UnionOfBalls(centers=[[0.0, 0.0]], radii=[1.0, 1.0])
    with pytest.raises(ValueError, match="outer_radius"):
        MembershipSet(lambda y: True, outer_radius=0.0)
    with pytest.raises(ValueError, match="tol"):
        MembershipSet(lambda y: True, outer_radius=1.0, tol=0.0)
    with pytest.raises(ValueError, match="direction"):
        U.radial_limit(np.zeros(5))
    with pytest.raises(ValueError, match="shape"):
        U.radial_limit(np.ones(3))


def test_membership_set_full_ray_and_batch():
    box = MembershipSet(lambda y: bool(np.all(np.abs(y) <= 1.0)), outer_radius=2.0, tol=1e-9)
    d = np.array([1.0, 1.0]) / np.sqrt(2)
    assert box.radial_limit(d) == pytest.approx(np.sqrt(2), abs=1e-8)
    whole = MembershipSet(lambda y: True, outer_radius=3.0)
    assert whole.radial_limit(np.array([0.0, 1.0])) == 3.0
    ys = np.array([[0.0, 0.0, 0, 0, 0], [0.3, 0.1, 0, 0, 0], [10.0, 0, 0, 0, 0], [0, 0, 0, 0, -7]])
    out = radial_projection_batch(ys, U)
    np.testing.assert_array_equal(out[0], 0)
    np.testing.assert_array_equal(out[1], ys[1])
    for row in out:
        assert U.contains(row)
    assert radial_scaling(np.zeros(5), U) == 1.0
    assert radial_projection_batch(np.zeros((0, 5)), U).shape == (0, 5)
    with pytest.raises(ValueError):
        radial_projection_batch(np.zeros(5), U)
