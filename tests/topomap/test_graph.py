"""The topological map's graph: nodes, return visits, exports."""

from __future__ import annotations

import json
from pathlib import Path

import networkx as nx
import pytest

from tbmap.errors import TbmapError
from tbmap.topomap import Place, build_map


def _place(pattern: str, x: float, y: float, t: float) -> Place:
    return Place(pattern, x, y, t, t + 1.0, int(t), int(t) + 1, 2)


def test_consecutive_places_are_linked() -> None:
    topo = build_map([_place("O:NS", 0, 0, 0), _place("T:ESW", 0, 3, 2), _place("O:EW", 3, 3, 4)])
    assert sorted(topo.graph.edges) == [(0, 1), (1, 2)]
    assert topo.graph.nodes[1]["pattern"] == "T:ESW"
    assert topo.graph.nodes[1]["type"] == "T"


def test_a_return_visit_within_one_cell_is_the_same_node() -> None:
    places = [
        _place("O:NS", 0.0, 0.0, 0),
        _place("D:S", 0.0, 3.0, 2),
        _place("O:NS", 0.0, 1.2, 4),  # back along the same corridor
        _place("O:NS", 0.0, 9.0, 6),  # same pattern, far away: a new place
    ]
    topo = build_map(places, merge_radius_m=1.5)
    assert topo.visits == (0, 1, 0, 2)
    assert topo.graph.nodes[0]["visits"] == 2
    assert topo.graph.edges[0, 1]["traversals"] == 2


def test_exports_round_trip(tmp_path: Path) -> None:
    topo = build_map([_place("O:NS", 0, 0, 0), _place("L:ES", 0, 3, 2)])
    topo.write_graphml(tmp_path / "map.graphml")
    topo.write_json(tmp_path / "map.json")
    back = nx.read_graphml(tmp_path / "map.graphml", node_type=int)
    assert back.nodes[1]["pattern"] == "L:ES"
    assert back.number_of_edges() == 1
    data = json.loads((tmp_path / "map.json").read_text())
    assert [node["pattern"] for node in data["nodes"]] == ["O:NS", "L:ES"]
    assert data["visits"] == [0, 1]


def test_negative_merge_radius_raises() -> None:
    with pytest.raises(TbmapError, match="merge_radius_m"):
        build_map([], merge_radius_m=-1.0)
