"""Communication graphs over a team of robots: who can hear whom in one hop.

Robots are the graph's nodes ``0 .. N-1`` (robot ``i`` owns the ``i``-th assignment given
to :func:`~tbmap.fusion.fuse`); an edge is a bidirectional radio link. Per-message loss is
a property of a run (the ``loss`` argument of :func:`~tbmap.fusion.fuse`), not of the graph.
"""

from __future__ import annotations

import networkx as nx
import numpy as np
from numpy.typing import ArrayLike, NDArray

from tbmap.errors import NetworkError

__all__ = [
    "check_graph",
    "communication_graph",
    "complete_graph",
    "disk_graph",
    "random_geometric_graph",
]


def complete_graph(count: int) -> nx.Graph:
    """Return the complete graph on robots ``0 .. count-1``: everyone hears everyone.

    Examples
    --------
    >>> complete_graph(4).number_of_edges()
    6
    """
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        msg = f"count must be a positive int, got {count!r}"
        raise ValueError(msg)
    return nx.complete_graph(count)


def disk_graph(positions_m: ArrayLike, *, range_m: float) -> nx.Graph:
    """Return the disk graph of robots at ``positions_m``: a link where they are in range.

    Parameters
    ----------
    positions_m : array_like, shape (N, 2), metres, world frame
        Robot ``i`` stands at ``positions_m[i]``.
    range_m : float, metres
        Two robots are linked when their distance is at most ``range_m``.

    Examples
    --------
    >>> g = disk_graph([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]], range_m=1.5)
    >>> sorted(g.edges())
    [(0, 1)]
    """
    points = np.asarray(positions_m, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] < 1:
        msg = f"positions_m must have shape (N, 2) with N >= 1, got {points.shape}"
        raise ValueError(msg)
    if not np.all(np.isfinite(points)):
        msg = "positions_m must be finite"
        raise ValueError(msg)
    if not np.isfinite(range_m) or range_m < 0.0:
        msg = f"range_m must be finite and >= 0, got {range_m!r}"
        raise ValueError(msg)
    graph = nx.empty_graph(points.shape[0])
    graph.add_edges_from(_pairs_in_range(points, range_m))
    return graph


def _pairs_in_range(points: NDArray[np.float64], range_m: float) -> list[tuple[int, int]]:
    diff = points[:, None, :] - points[None, :, :]
    close = np.einsum("ijk,ijk->ij", diff, diff) <= range_m * range_m
    rows, cols = np.nonzero(np.triu(close, k=1))
    return list(zip(rows.tolist(), cols.tolist(), strict=True))


def random_geometric_graph(
    count: int,
    *,
    range_m: float,
    side_m: float = 1.0,
    connected: bool = True,
    max_tries: int = 100,
    rng: np.random.Generator | int | None = None,
) -> tuple[nx.Graph, NDArray[np.float64]]:
    """Return a disk graph of ``count`` robots dropped uniformly on a square, and positions.

    Parameters
    ----------
    count : int
        Number of robots.
    range_m : float, metres
        Radio range.
    side_m : float, metres
        Side of the square arena.
    connected : bool
        Draw again (up to ``max_tries`` times) until the graph is connected.
    rng : numpy Generator, int or None
        Source of the positions.

    Returns
    -------
    graph : networkx.Graph
    positions_m : ndarray, shape (count, 2), metres

    Raises
    ------
    NetworkError
        When no connected draw was found in ``max_tries`` (range too short).

    Examples
    --------
    >>> g, xy = random_geometric_graph(20, range_m=0.5, rng=1)
    >>> nx.is_connected(g), xy.shape
    (True, (20, 2))
    """
    rng = np.random.default_rng(rng)
    for _ in range(max(1, max_tries)):
        points = rng.uniform(0.0, side_m, size=(count, 2))
        graph = disk_graph(points, range_m=range_m)
        if not connected or nx.is_connected(graph):
            return graph, points
    msg = f"no connected graph of {count} robots with range_m={range_m} in {max_tries} draws"
    raise NetworkError(msg)


def communication_graph(
    kind: str,
    *,
    count: int,
    positions_m: ArrayLike | None = None,
    range_m: float | None = None,
) -> nx.Graph:
    """Return the graph a scenario's ``[fusion]`` table names: complete or disk.

    Parameters
    ----------
    kind : {"complete", "disk"}
    count : int
        Number of robots.
    positions_m : array_like, shape (count, 2), metres, world frame
        Needed by ``"disk"``.
    range_m : float, metres
        Needed by ``"disk"``.

    Examples
    --------
    >>> communication_graph("complete", count=3).number_of_edges()
    3
    >>> g = communication_graph("disk", count=2, positions_m=[[0, 0], [0.4, 0]], range_m=0.3)
    >>> g.number_of_edges()
    0
    """
    if kind == "complete":
        return complete_graph(count)
    if kind == "disk":
        if positions_m is None or range_m is None:
            msg = "a disk graph needs positions_m and range_m"
            raise NetworkError(msg)
        graph = disk_graph(positions_m, range_m=range_m)
        if graph.number_of_nodes() != count:
            msg = f"positions_m holds {graph.number_of_nodes()} robots, count is {count}"
            raise NetworkError(msg)
        return graph
    msg = f"graph kind must be 'complete' or 'disk', got {kind!r}"
    raise NetworkError(msg)


def check_graph(graph: nx.Graph, count: int) -> nx.Graph:
    """Return ``graph`` as a simple undirected graph on ``0 .. count-1``; raise otherwise.

    Self-loops are dropped (a robot always has its own assignment).

    Raises
    ------
    NetworkError
        When the nodes are not exactly the robots ``0 .. count-1``, or the graph is directed.

    Examples
    --------
    >>> check_graph(complete_graph(3), 3).number_of_nodes()
    3
    """
    if not isinstance(graph, nx.Graph):
        msg = f"graph must be a networkx Graph, got {type(graph).__name__}"
        raise TypeError(msg)
    if graph.is_directed():
        msg = "graph must be undirected: radio links work both ways"
        raise NetworkError(msg)
    if set(graph.nodes) != set(range(count)):
        msg = f"graph nodes must be the robots 0..{count - 1} (one per assignment)"
        raise NetworkError(msg)
    simple = nx.Graph()
    simple.add_nodes_from(range(count))
    simple.add_edges_from((u, v) for u, v in graph.edges() if u != v)
    return simple
