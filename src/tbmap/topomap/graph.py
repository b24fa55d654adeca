"""The topological map: places as nodes, consecutive places linked (SPEC section 9)."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import networkx as nx

from tbmap.errors import TbmapError
from tbmap.topomap.places import Place, distance_m

__all__ = ["TopologicalMap", "build_map"]


@dataclass(frozen=True, slots=True)
class TopologicalMap:
    """A topological map: an undirected graph of places, and the route through it.

    Attributes
    ----------
    graph : networkx.Graph
        Nodes ``0..K-1`` with attributes ``pattern``, ``type``, ``orientation``, ``x_m``,
        ``y_m`` (mean position over its visits), ``visits``, ``first_s``, ``last_s``,
        ``steps``; edges with ``traversals``. Treat it as read-only.
    places : tuple of Place
        The places in time order, as found.
    visits : tuple of int
        The node each place became, in the order of :attr:`places`.
    """

    graph: nx.Graph
    places: tuple[Place, ...]
    visits: tuple[int, ...]

    @property
    def node_sequence(self) -> tuple[int, ...]:
        """The nodes in visiting order (the same as :attr:`visits`)."""
        return self.visits

    def to_json_dict(self) -> dict[str, Any]:
        """Return nodes, edges and the visiting order as a JSON-ready dict."""
        nodes = [{"id": int(n), **self.graph.nodes[n]} for n in sorted(self.graph.nodes)]
        edges = [
            {"source": int(a), "target": int(b), **data}
            for a, b, data in sorted(self.graph.edges(data=True))
        ]
        return {"nodes": nodes, "edges": edges, "visits": list(self.visits)}

    def write_json(self, path: str | Path) -> None:
        """Write :meth:`to_json_dict` to ``path``."""
        Path(path).write_text(json.dumps(self.to_json_dict(), indent=2) + "\n", encoding="utf-8")

    def write_graphml(self, path: str | Path) -> None:
        """Write the graph as GraphML (readable by networkx, yEd, Gephi)."""
        nx.write_graphml(self.graph, str(path))


def build_map(places: Sequence[Place], *, merge_radius_m: float = 1.5) -> TopologicalMap:
    """Return the topological map of places found along a run.

    A place is the same node as a known one when it has the same pattern and lies within
    ``merge_radius_m`` of it (default one cell, 1.5 m) — a return visit. Consecutive
    places are linked by an edge; its ``traversals`` count how often the team went along it.

    Examples
    --------
    >>> from tbmap.topomap.places import Place
    >>> o = Place("O:NS", 0.0, 0.0, 0.0, 5.0, 0, 4, 5)
    >>> t = Place("T:ESW", 0.0, 3.0, 6.0, 9.0, 5, 8, 4)
    >>> back = Place("O:NS", 0.2, 0.5, 10.0, 14.0, 9, 13, 5)
    >>> topo = build_map([o, t, back])
    >>> topo.visits, topo.graph.number_of_nodes(), topo.graph.edges[0, 1]["traversals"]
    ((0, 1, 0), 2, 2)
    """
    if not math.isfinite(merge_radius_m) or merge_radius_m < 0.0:
        msg = f"merge_radius_m must be finite and >= 0, got {merge_radius_m!r}"
        raise TbmapError(msg)
    graph = nx.Graph()
    members: dict[int, list[Place]] = {}
    visits: list[int] = []
    for place in places:
        node = _known_node(members, place, merge_radius_m)
        if node is None:
            node = len(members)
            members[node] = []
        members[node].append(place)
        visited = members[node]
        graph.add_node(
            node,
            pattern=place.pattern,
            type=place.type,
            orientation=place.orientation,
            x_m=sum(p.x_m for p in visited) / len(visited),
            y_m=sum(p.y_m for p in visited) / len(visited),
            visits=len(visited),
            first_s=visited[0].start_s,
            last_s=visited[-1].end_s,
            steps=sum(p.steps for p in visited),
        )
        if visits and visits[-1] != node:
            previous = visits[-1]
            if graph.has_edge(previous, node):
                graph.edges[previous, node]["traversals"] += 1
            else:
                graph.add_edge(previous, node, traversals=1)
        visits.append(node)
    return TopologicalMap(graph=graph, places=tuple(places), visits=tuple(visits))


def _known_node(members: dict[int, list[Place]], place: Place, radius_m: float) -> int | None:
    best: tuple[float, int] | None = None
    for node, visited in members.items():
        if visited[0].pattern != place.pattern:
            continue
        d = min(distance_m(p, place) for p in visited)
        if d <= radius_m and (best is None or d < best[0]):
            best = (d, node)
    return None if best is None else best[1]
