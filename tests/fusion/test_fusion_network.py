"""Communication graphs: complete, disk, random geometric, and the checks on user graphs."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from tbmap.errors import NetworkError
from tbmap.fusion import (
    check_graph,
    communication_graph,
    complete_graph,
    disk_graph,
    random_geometric_graph,
)


def test_complete_graph_links_every_pair() -> None:
    graph = complete_graph(5)
    assert sorted(graph.nodes) == [0, 1, 2, 3, 4]
    assert graph.number_of_edges() == 10


@pytest.mark.parametrize("count", [0, -1, 2.0, True])
def test_complete_graph_rejects_a_bad_count(count: object) -> None:
    with pytest.raises(ValueError, match="count"):
        complete_graph(count)  # type: ignore[arg-type]


def test_disk_graph_links_robots_within_range_inclusive() -> None:
    positions = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [5.0, 5.0]])
    graph = disk_graph(positions, range_m=1.0)
    assert sorted(tuple(sorted(e)) for e in graph.edges()) == [(0, 1), (1, 2)]
    assert graph.degree[3] == 0


@pytest.mark.parametrize(
    ("positions", "range_m", "match"),
    [
        ([[0.0, 0.0, 0.0]], 1.0, "positions_m"),
        ([[0.0, np.nan]], 1.0, "finite"),
        ([[0, 0]], -1.0, "range_m"),
    ],
)
def test_disk_graph_rejects_bad_input(positions: object, range_m: float, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        disk_graph(positions, range_m=range_m)  # type: ignore[arg-type]


def test_random_geometric_graph_is_seeded_and_connected() -> None:
    g1, xy1 = random_geometric_graph(30, range_m=0.4, rng=7)
    g2, xy2 = random_geometric_graph(30, range_m=0.4, rng=7)
    np.testing.assert_array_equal(xy1, xy2)
    assert nx.utils.graphs_equal(g1, g2)
    assert nx.is_connected(g1)
    _, xy3 = random_geometric_graph(30, range_m=0.4, rng=8)
    assert not np.array_equal(xy1, xy3)


def test_random_geometric_graph_raises_when_it_cannot_connect() -> None:
    with pytest.raises(NetworkError, match="no connected graph"):
        random_geometric_graph(50, range_m=0.01, max_tries=3, rng=0)


def test_check_graph_drops_self_loops_and_checks_nodes() -> None:
    graph = nx.path_graph(3)
    graph.add_edge(1, 1)
    assert nx.number_of_selfloops(check_graph(graph, 3)) == 0
    with pytest.raises(NetworkError, match=r"0\.\.3"):
        check_graph(nx.path_graph(3), 4)
    with pytest.raises(NetworkError, match="undirected"):
        check_graph(nx.DiGraph([(0, 1)]), 2)
    with pytest.raises(TypeError, match="networkx"):
        check_graph([(0, 1)], 2)  # type: ignore[arg-type]


def test_communication_graph_builds_what_a_scenario_names() -> None:
    assert communication_graph("complete", count=4).number_of_edges() == 6
    line = communication_graph("disk", count=3, positions_m=[[0, 0], [1, 0], [2, 0]], range_m=1.0)
    assert sorted(line.edges()) == [(0, 1), (1, 2)]
    with pytest.raises(NetworkError, match="positions_m and range_m"):
        communication_graph("disk", count=3)
    with pytest.raises(NetworkError, match="count is 2"):
        communication_graph("disk", count=2, positions_m=[[0, 0]] * 3, range_m=1.0)
    with pytest.raises(NetworkError, match="kind"):
        communication_graph("star", count=3)
