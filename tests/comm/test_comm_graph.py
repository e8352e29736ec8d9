import math

import numpy as np
import pytest

from auv_marl.comm import ChannelSpec, Graph


def test_spec_laplacians_have_spanning_trees(lmi_laplacians):
    L_P, L_P0 = lmi_laplacians["L_p"], lmi_laplacians["L_p0"]
    L_V, L_V0 = lmi_laplacians["L_v"], lmi_laplacians["L_v0"]
    g_p = Graph.from_laplacian(L_P, L_P0)
    g_v = Graph.from_laplacian(L_V, L_V0)
    assert g_p.has_spanning_tree_from_leader()
    assert g_v.has_spanning_tree_from_leader()
    g_p.require_spanning_tree("position")
    np.testing.assert_array_equal(g_p.laplacian, L_P)
    np.testing.assert_array_equal(g_v.laplacian, L_V)
    # follower node 3 hears node 1, node 5 hears node 2; nodes 1 and 2 hear the leader
    assert g_p.in_neighbors(3) == (1,)
    assert g_p.in_neighbors(5) == (2,)
    assert g_p.in_neighbors(1) == (0,)
    assert g_p.in_neighbors(0) == ()
    assert g_v.in_neighbors(1) == (3,)
    assert g_v.in_neighbors(5) == (0, 4)
    assert g_v.max_in_degree == 2
    assert not g_p.is_undirected


def test_pinning_vector_equals_matrix(lmi_laplacians):
    L_P, L_P0 = lmi_laplacians["L_p"], lmi_laplacians["L_p0"]
    assert Graph.from_laplacian(L_P, L_P0) == Graph.from_laplacian(L_P, np.diag(L_P0))


def test_missing_spanning_tree_names_unreachable_followers(lmi_laplacians):
    L_P = lmi_laplacians["L_p"]
    g = Graph.from_laplacian(L_P, np.diag([1.0, 0.0, 0.0, 0.0, 0.0]))
    assert not g.has_spanning_tree_from_leader()
    assert g.unreachable_followers() == (2, 5)
    with pytest.raises(ValueError, match=r"position: follower node\(s\) \[2, 5\]"):
        g.require_spanning_tree("position")


def test_from_laplacian_row_sum_error_names_row(lmi_laplacians):
    L_P, L_P0 = lmi_laplacians["L_p"], lmi_laplacians["L_p0"]
    bad = L_P.copy()
    bad[3, 3] = 2.0  # row 3 sums to 1
    with pytest.raises(ValueError, match=r"row 3 \(follower node 4\) sums to 1"):
        Graph.from_laplacian(bad, L_P0)


def test_from_laplacian_positive_off_diagonal_names_row(lmi_laplacians):
    L_P, L_P0 = lmi_laplacians["L_p"], lmi_laplacians["L_p0"]
    bad = L_P.copy()
    bad[4, 0] = 1.0
    bad[4, 4] = 0.0  # row sums to 0 but has a positive off-diagonal
    bad[4, 1] = -1.0
    with pytest.raises(ValueError, match=r"row 4 \(follower node 5\).*L\[4, 0\]"):
        Graph.from_laplacian(bad, L_P0)


def test_from_laplacian_shape_errors():
    with pytest.raises(ValueError, match="square"):
        Graph.from_laplacian(np.zeros((2, 3)), np.zeros(2))
    with pytest.raises(ValueError, match="diagonal"):
        Graph.from_laplacian(np.zeros((2, 2)), np.ones((2, 2)))


@pytest.mark.parametrize(
    ("adjacency", "pinning", "message"),
    [
        (np.zeros((2, 3)), np.zeros(2), "square"),
        (np.zeros((3, 3)), np.zeros(2), r"pinning must have shape \(3,\)"),
        (np.array([[0.0, -1.0], [0.0, 0.0]]), np.zeros(2), r"adjacency\[0, 1\] = -1"),
        (np.zeros((2, 2)), np.array([0.0, -0.5]), r"pinning\[1\] = -0.5"),
        (np.array([[0.0, 1.0], [0.0, 2.0]]), np.zeros(2), r"adjacency\[1, 1\].*self-loops"),
        (np.array([[0.0, math.nan], [0.0, 0.0]]), np.zeros(2), "finite"),
        (np.zeros((0, 0)), np.zeros(0), "at least one follower"),
    ],
)
def test_graph_validation(adjacency, pinning, message):
    with pytest.raises(ValueError, match=message):
        Graph(adjacency, pinning)


def test_receive_matrix_layout():
    g = Graph.chain(3)
    expected = np.zeros((4, 4), dtype=bool)
    expected[1, 0] = expected[2, 1] = expected[3, 2] = True
    np.testing.assert_array_equal(g.receive_matrix, expected)
    assert not g.receive_matrix[0].any()  # the leader listens to nobody
    assert g.n_followers == 3 and g.n_nodes == 4
    assert g.has_spanning_tree_from_leader()


def test_constructors():
    complete = Graph.complete(4, pinned=(1, 3))
    assert complete.is_undirected
    assert complete.in_neighbors(2) == (1, 3, 4)
    assert complete.in_neighbors(3) == (0, 1, 2, 4)
    assert complete.max_in_degree == 4
    ring = Graph.ring(4)
    assert ring.in_neighbors(1) == (0, 4)
    assert ring.in_neighbors(3) == (2,)
    assert not ring.is_undirected
    assert Graph.ring(4, bidirectional=True).is_undirected
    assert Graph.chain(4, bidirectional=True).in_neighbors(2) == (1, 3)
    star = Graph.star_from_leader(3)
    assert all(star.in_neighbors(i) == (0,) for i in (1, 2, 3))
    assert Graph.ring(1).has_spanning_tree_from_leader()
    with pytest.raises(ValueError, match="pinned node 5"):
        Graph.complete(3, pinned=(5,))
    with pytest.raises(ValueError, match="node 4 out of range"):
        Graph.chain(3).in_neighbors(4)


def test_graph_is_immutable_and_hashable_by_value():
    a = Graph.chain(3)
    b = Graph(a.adjacency.copy(), a.pinning.copy())
    assert a == b and hash(a) == hash(b)
    assert a != Graph.ring(3)
    with pytest.raises(ValueError):
        a.adjacency[0, 0] = 1.0  # read-only array
    with pytest.raises(AttributeError):
        a.pinning = np.zeros(3)
    spec = ChannelSpec("state", a, 2)
    assert hash(spec) == hash(ChannelSpec("state", b, 2))
