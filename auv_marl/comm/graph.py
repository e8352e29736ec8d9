"""Directed communication graphs among followers, with leader pinning.

Node convention (shared by all of :mod:`auv_marl.comm`): node ``0`` is the leader (a real
vehicle or a virtual leader on a reference), nodes ``1..N`` are the followers. Links are
directed and written ``i <- j``: node ``i`` receives (listens to) node ``j``.

A :class:`Graph` stores the follower-to-follower adjacency ``a_ij`` (row ``i`` = receiver,
column ``j`` = sender, both *follower* indices ``0..N-1``, i.e. node ``i+1`` and node ``j+1``)
and the leader pinning gains ``b_i`` (follower ``i`` hears the leader iff ``b_i > 0``). This is
the usual algebraic-graph-theory pair ``(L, B)`` with ``L = D - A`` the in-degree Laplacian and
``B = diag(b)`` the pinning matrix ([LMI]: ``L_p``, ``L_p0``; [PT-ADRC]: eq. (10)).

Graphs are immutable, validated on construction and hashable by value, so a :class:`Graph`
(and a :class:`~auv_marl.comm.network.ChannelSpec` holding one) can be a static argument of
``jax.jit``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

_ROW_SUM_RTOL = 1e-9


def _readonly(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=np.float64, copy=True)
    array.setflags(write=False)
    return array


def _node_list(nodes: Iterable[int]) -> list[int]:
    return sorted(int(n) for n in nodes)


@dataclass(frozen=True, eq=False)
class Graph:
    """Weighted directed graph among ``N`` followers plus leader pinning gains.

    Equality and hashing are by value (array contents), so graphs can be static ``jit``
    arguments. The stored arrays are read-only float64 copies.

    Attributes:
        adjacency: ``(N, N)`` array, ``adjacency[i, j] = a_ij >= 0``: weight with which
            follower ``i`` (node ``i+1``) uses the message of follower ``j`` (node ``j+1``);
            ``a_ij > 0`` means the link ``i+1 <- j+1`` exists. Diagonal must be zero.
        pinning: ``(N,)`` array, ``pinning[i] = b_i >= 0``: gain with which follower ``i``
            uses the leader's message; ``b_i > 0`` means the link ``i+1 <- 0`` exists.

    Raises:
        ValueError: If shapes do not match, an entry is negative or not finite, or the
            diagonal of ``adjacency`` is not zero. The message names the offending entry.

    """

    adjacency: np.ndarray
    pinning: np.ndarray

    def __post_init__(self) -> None:
        a = np.asarray(self.adjacency, dtype=np.float64)
        b = np.asarray(self.pinning, dtype=np.float64)
        if a.ndim != 2 or a.shape[0] != a.shape[1]:
            raise ValueError(f"Graph: adjacency must be a square (N, N) array, got shape {a.shape}")
        if a.shape[0] < 1:
            raise ValueError("Graph: need at least one follower, got an empty adjacency")
        if b.shape != (a.shape[0],):
            raise ValueError(
                f"Graph: pinning must have shape ({a.shape[0]},) to match adjacency "
                f"{a.shape}, got {b.shape}"
            )
        for name, arr in (("adjacency", a), ("pinning", b)):
            bad = np.argwhere(~np.isfinite(arr) | (arr < 0))
            if bad.size:
                idx = tuple(int(k) for k in bad[0])
                raise ValueError(
                    f"Graph: {name}{list(idx)} = {float(arr[idx])!r}, expected a finite weight >= 0"
                )
        diag = np.flatnonzero(np.diag(a))
        if diag.size:
            i = int(diag[0])
            raise ValueError(
                f"Graph: adjacency[{i}, {i}] = {float(a[i, i])!r}, expected 0 (no self-loops; "
                f"follower node {i + 1} cannot receive from itself)"
            )
        object.__setattr__(self, "adjacency", _readonly(a))
        object.__setattr__(self, "pinning", _readonly(b))

    def __repr__(self) -> str:
        return f"Graph(adjacency={self.adjacency.tolist()}, pinning={self.pinning.tolist()})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Graph):
            return NotImplemented
        return np.array_equal(self.adjacency, other.adjacency) and np.array_equal(
            self.pinning, other.pinning
        )

    def __hash__(self) -> int:
        return hash((self.adjacency.shape, self.adjacency.tobytes(), self.pinning.tobytes()))

    # ----------------------------------------------------------------- constructors
    @classmethod
    def from_laplacian(cls, laplacian: np.ndarray, leader_pinning: np.ndarray) -> Graph:
        """Build a graph from an in-degree Laplacian ``L = D - A`` and the pinning gains.

        Args:
            laplacian: ``(N, N)`` array; off-diagonal ``L_ij = -a_ij <= 0``, rows sum to 0.
            leader_pinning: ``(N,)`` gains ``b_i`` or the ``(N, N)`` diagonal matrix
                ``B = diag(b)`` (as printed in papers, e.g. [LMI] ``L_p0``).

        Returns:
            The graph with ``a_ij = -L_ij`` (``i != j``) and ``b = leader_pinning``.

        Raises:
            ValueError: If ``L`` is not square, an off-diagonal entry is positive, a row does
                not sum to zero, or ``leader_pinning`` is a non-diagonal matrix. The message
                names the row (and the follower node it belongs to).

        """
        lap = np.asarray(laplacian, dtype=np.float64)
        if lap.ndim != 2 or lap.shape[0] != lap.shape[1]:
            raise ValueError(f"Laplacian must be a square (N, N) array, got shape {lap.shape}")
        n = lap.shape[0]
        off = lap - np.diag(np.diag(lap))
        for r in range(n):
            positive = np.flatnonzero(off[r] > 0)
            if positive.size:
                c = int(positive[0])
                raise ValueError(
                    f"Laplacian row {r} (follower node {r + 1}): off-diagonal entry "
                    f"L[{r}, {c}] = {float(lap[r, c])!r} > 0, expected <= 0 (L_ij = -a_ij)"
                )
            total = float(np.sum(lap[r]))
            scale = max(1.0, float(np.max(np.abs(lap[r]))))
            if not abs(total) <= _ROW_SUM_RTOL * scale:
                raise ValueError(
                    f"Laplacian row {r} (follower node {r + 1}) sums to {total!r}, expected 0 "
                    f"(diagonal must equal the in-degree sum of -L[{r}, j])"
                )
        b = np.asarray(leader_pinning, dtype=np.float64)
        if b.ndim == 2:
            if b.shape != (n, n) or np.any(b - np.diag(np.diag(b))):
                raise ValueError(
                    f"leader_pinning matrix must be diagonal with shape ({n}, {n}), "
                    f"got shape {b.shape}"
                )
            b = np.diag(b)
        return cls(-off, b)

    @classmethod
    def complete(cls, n_followers: int, weight: float = 1.0, pinned: Iterable[int] = (1,)) -> Graph:
        """All-to-all graph among followers; ``pinned`` followers hear the leader.

        Args:
            n_followers: ``N >= 1``.
            weight: Weight ``a_ij`` of every follower link and ``b_i`` of every pinned one.
            pinned: Node indices (``1..N``) of the followers that receive the leader.

        """
        a = weight * (np.ones((n_followers, n_followers)) - np.eye(n_followers))
        return cls(a, _pinning(n_followers, weight, pinned))

    @classmethod
    def chain(cls, n_followers: int, weight: float = 1.0, bidirectional: bool = False) -> Graph:
        """Path ``0 -> 1 -> 2 -> ... -> N``: node ``k`` receives node ``k-1``.

        Args:
            n_followers: ``N >= 1``.
            weight: Weight of every link (including the leader pinning of node 1).
            bidirectional: Also add the reverse follower links ``k <- k+1``.

        """
        a = np.zeros((n_followers, n_followers))
        for k in range(1, n_followers):
            a[k, k - 1] = weight
            if bidirectional:
                a[k - 1, k] = weight
        return cls(a, _pinning(n_followers, weight, (1,)))

    @classmethod
    def ring(cls, n_followers: int, weight: float = 1.0, bidirectional: bool = False) -> Graph:
        """Directed cycle ``1 -> 2 -> ... -> N -> 1`` among followers, leader pins node 1.

        Args:
            n_followers: ``N >= 1`` (``N <= 2`` degenerates to a chain, no self-loops).
            weight: Weight of every link (including the leader pinning of node 1).
            bidirectional: Also add the reverse links (an undirected ring).

        """
        a = np.zeros((n_followers, n_followers))
        for k in range(n_followers):
            prev = (k - 1) % n_followers
            if prev != k:
                a[k, prev] = weight
                if bidirectional:
                    a[prev, k] = weight
        return cls(a, _pinning(n_followers, weight, (1,)))

    @classmethod
    def star_from_leader(cls, n_followers: int, weight: float = 1.0) -> Graph:
        """Every follower hears only the leader (no follower-to-follower links)."""
        return cls(np.zeros((n_followers, n_followers)), np.full(n_followers, float(weight)))

    # ------------------------------------------------------------------- properties
    @property
    def n_followers(self) -> int:
        """Number of followers ``N``; the network has ``N + 1`` nodes."""
        return int(self.adjacency.shape[0])

    @property
    def n_nodes(self) -> int:
        """Number of nodes ``N + 1`` (leader included)."""
        return self.n_followers + 1

    @property
    def laplacian(self) -> np.ndarray:
        """``(N, N)`` in-degree Laplacian ``L = diag(A 1) - A`` among followers."""
        return np.diag(self.adjacency.sum(axis=1)) - self.adjacency

    @cached_property
    def receive_matrix(self) -> np.ndarray:
        """``(N+1, N+1)`` bool over nodes: ``[i, j]`` True iff node ``i`` listens to node ``j``.

        Row 0 (the leader) is all False; column 0 is ``pinning > 0``; the follower block is
        ``adjacency > 0``. The diagonal is False.
        """
        n = self.n_nodes
        receive = np.zeros((n, n), dtype=bool)
        receive[1:, 0] = self.pinning > 0
        receive[1:, 1:] = self.adjacency > 0
        receive.setflags(write=False)
        return receive

    @property
    def max_in_degree(self) -> int:
        """Largest number of nodes any follower listens to (leader link counted, unweighted)."""
        return int(self.receive_matrix.sum(axis=1).max())

    @property
    def is_undirected(self) -> bool:
        """True iff the follower adjacency is symmetric (``a_ij == a_ji``); pinning ignored."""
        return bool(np.array_equal(self.adjacency, self.adjacency.T))

    def in_neighbors(self, node: int) -> tuple[int, ...]:
        """Node indices that ``node`` listens to, ascending (``0`` = leader, if pinned).

        Args:
            node: Node index in ``0..N`` (``0`` = leader, which listens to nobody).

        Raises:
            ValueError: If ``node`` is out of range.

        """
        if not 0 <= int(node) < self.n_nodes:
            raise ValueError(f"node {node} out of range 0..{self.n_nodes - 1}")
        return tuple(int(j) for j in np.flatnonzero(self.receive_matrix[int(node)]))

    def unreachable_followers(self) -> tuple[int, ...]:
        """Follower node indices with no directed path from the leader (node 0), ascending."""
        receive = self.receive_matrix
        reached = {0}
        frontier = [0]
        while frontier:
            j = frontier.pop()
            for i in np.flatnonzero(receive[:, j]):
                if int(i) not in reached:
                    reached.add(int(i))
                    frontier.append(int(i))
        return tuple(i for i in range(1, self.n_nodes) if i not in reached)

    def has_spanning_tree_from_leader(self) -> bool:
        """Return True iff every follower is reachable from the leader along directed links.

        Equivalent to the augmented graph (leader + followers) containing a directed spanning
        tree rooted at the leader, i.e. ``L + B`` being nonsingular (M-matrix) — the standard
        assumption of leader-follower consensus ([LMI] LMI, §4 DRPSC Assumption 1).
        """
        return not self.unreachable_followers()

    def require_spanning_tree(self, context: str) -> None:
        """Raise unless the leader reaches every follower.

        Args:
            context: Prefix naming where the graph came from (e.g. ``"channel 'position'"``).

        Raises:
            ValueError: Naming the follower nodes that cannot be reached from the leader.

        """
        missing = self.unreachable_followers()
        if missing:
            raise ValueError(
                f"{context}: follower node(s) {_node_list(missing)} are not reachable from the "
                "leader (node 0) along directed links; pin them (b_i > 0) or add a path"
            )


def _pinning(n_followers: int, weight: float, pinned: Iterable[int]) -> np.ndarray:
    b = np.zeros(n_followers)
    for node in pinned:
        if not 1 <= int(node) <= n_followers:
            raise ValueError(f"pinned node {node} out of range 1..{n_followers}")
        b[int(node) - 1] = weight
    return b
