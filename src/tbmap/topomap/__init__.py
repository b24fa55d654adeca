"""The topological map: places from consecutive equal estimates, and their graph."""

from __future__ import annotations

from tbmap.topomap.comparison import PlaceComparison, compare_places
from tbmap.topomap.graph import TopologicalMap, build_map
from tbmap.topomap.places import Place, find_places, pattern_type

__all__ = [
    "Place",
    "PlaceComparison",
    "TopologicalMap",
    "build_map",
    "compare_places",
    "find_places",
    "pattern_type",
]
