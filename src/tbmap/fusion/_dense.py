"""Dense, vectorised helpers: log-commonalities of a team, their recovery, sparse weights."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import networkx as nx
import numpy as np
from numpy.typing import NDArray

from tbmap.belief import Frame, MassFunction, superset_sum

# Stands for log(0) in sums that BLAS computes: 0 * LOG_ZERO is 0, a sum of up to
# 10**8 of them stays finite, and exp of anything this negative is exactly 0.
LOG_ZERO = -1e300

_CACHE_BYTES = 1 << 20


def dense_masses(assignments: Sequence[MassFunction]) -> NDArray[np.float64]:
    """Return the masses as a (robots, 2**n) array indexed by subset mask."""
    size = 1 << len(assignments[0].frame)
    dense = np.zeros((len(assignments), size))
    for row, m in enumerate(assignments):
        dense[row, m.masks.astype(np.int64)] = m.values
    return dense


def log_commonalities(
    assignments: Sequence[MassFunction],
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Return each robot's log-commonality (0 where q = 0) and its zero flags, (R, 2**n)."""
    q = superset_sum(dense_masses(assignments))
    zero = q <= 0.0  # sums of non-negative masses: exactly 0 iff no focal superset
    logs = np.log(np.where(zero, 1.0, q))
    return logs, zero


def masses_from_log_commonality(
    log_q: NDArray[np.float64],
    zero: NDArray[np.bool_] | None = None,
    scale: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Return the (R, 2**n) masses whose commonalities are exp(log_q), 0 where ``zero``.

    With ``scale`` (shape (R,)), row r's log-commonalities are first multiplied by
    ``scale[r]`` (consensus: the team size times the average).

    The consensus rounds call this on every robot's vector every round, so it works on a
    subsets-by-robots copy: the inverse Möbius transform's passes then run over
    contiguous rows of robots, about twice as fast as over strided subsets. The result
    is a transposed view.
    """
    if scale is None:
        q = np.minimum(log_q.T, 0.0, order="C")
    else:
        q = np.multiply(log_q.T, scale, order="C")
        np.minimum(q, 0.0, out=q)
    np.exp(q, out=q)
    if zero is not None and zero.any():
        q *= ~zero.T
    n = q.shape[0].bit_length() - 1
    robots = q.shape[1]
    # The first passes touch only blocks of 2**k subsets: run them block by block while a
    # block (about 1 MB) stays in cache, then the remaining passes over the whole array.
    k = min(n, max(0, (_CACHE_BYTES // (8 * max(robots, 1))).bit_length() - 1))
    for lo in range(0, q.shape[0], 1 << k):
        block = q[lo : lo + (1 << k)]
        for i in range(k):
            view = block.reshape(-1, 2, 1 << i, robots)
            view[:, 0] -= view[:, 1]
    for i in range(k, n):
        view = q.reshape(-1, 2, 1 << i, robots)
        view[:, 0] -= view[:, 1]
    result: NDArray[np.float64] = q.T
    return result


def to_mass_function(frame: Frame, row: NDArray[np.float64]) -> MassFunction:
    """Return a valid mass function from an approximate dense mass row.

    Negative round-off is clipped and the masses are rescaled to sum to 1.
    """
    clipped = np.where(row > 0.0, row, 0.0)
    total = float(clipped.sum())
    if total <= 0.0:
        return MassFunction.categorical(frame, 0)
    nonzero = np.flatnonzero(clipped)
    return MassFunction._from_arrays(frame, nonzero.astype(np.uint64), clipped[nonzero] / total)


# Up to this many robots the weight matrix is also kept dense: one BLAS product a round
# beats any gather-and-reduce of numpy (2,000 robots: a 32 MB matrix).
_DENSE_ROBOTS = 2000


@dataclass(frozen=True, slots=True)
class SparseRows:
    """A square CSR matrix over robots: row i lists robot i's closed neighbourhood."""

    indptr: NDArray[np.int64]
    indices: NDArray[np.int64]
    data: NDArray[np.float64]
    matrix: NDArray[np.float64] | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        count = self.indptr.size - 1
        if count <= _DENSE_ROBOTS:
            matrix = np.zeros((count, count))
            rows = np.repeat(np.arange(count), np.diff(self.indptr))
            matrix[rows, self.indices] = self.data
            object.__setattr__(self, "matrix", matrix)

    def matmul(self, dense: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return self @ dense for a (N, C) array."""
        if self.matrix is not None:
            product: NDArray[np.float64] = self.matrix @ dense
            return product
        out = np.empty((self.indptr.size - 1, dense.shape[1]))
        for i in range(out.shape[0]):
            lo, hi = self.indptr[i], self.indptr[i + 1]
            out[i] = self.data[lo:hi] @ dense[self.indices[lo:hi]]
        return out

    def any(self, flags: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """Return, per row, the OR of ``flags`` over its entries, (N, C) bool.

        For a 0/1 matrix (as :func:`closed_adjacency`): counting is exact in floating point.
        """
        result: NDArray[np.bool_] = self.matmul(flags.astype(np.float64)) > 0.5
        return result

    def min(self, values: NDArray[np.int64]) -> NDArray[np.int64]:
        """Return, per row, the minimum of ``values`` over its neighbourhood."""
        result: NDArray[np.int64] = np.minimum.reduceat(values[self.indices], self.indptr[:-1])
        return result


def neighbourhoods(graph: nx.Graph) -> list[list[int]]:
    """Return each robot's sorted list of neighbours (itself excluded)."""
    return [sorted(graph.adj[i]) for i in range(graph.number_of_nodes())]


def metropolis_weights(graph: nx.Graph) -> SparseRows:
    """Return the Metropolis weight matrix: w_ij = 1 / (1 + max(d_i, d_j)) on links.

    w_ii = 1 - sum of w_ij; every row has its diagonal, so no row is empty. The matrix is
    symmetric and doubly stochastic: average consensus keeps the sum of the states.
    """
    adjacency = neighbourhoods(graph)
    degree = np.array([len(a) for a in adjacency], dtype=np.int64)
    indptr = [0]
    indices: list[int] = []
    data: list[float] = []
    for i, adj in enumerate(adjacency):
        row = sorted([*adj, i])
        weights = [0.0 if j == i else 1.0 / (1 + max(degree[i], degree[j])) for j in row]
        weights[row.index(i)] = 1.0 - sum(weights)
        indices.extend(row)
        data.extend(weights)
        indptr.append(len(indices))
    return SparseRows(
        np.array(indptr, dtype=np.int64),
        np.array(indices, dtype=np.int64),
        np.array(data, dtype=np.float64),
    )


def closed_adjacency(graph: nx.Graph) -> SparseRows:
    """Return the 0/1 matrix of closed neighbourhoods (self included)."""
    adjacency = neighbourhoods(graph)
    indptr = [0]
    indices: list[int] = []
    for i, adj in enumerate(adjacency):
        indices.extend(sorted([*adj, i]))
        indptr.append(len(indices))
    return SparseRows(
        np.array(indptr, dtype=np.int64),
        np.array(indices, dtype=np.int64),
        np.ones(len(indices)),
    )
