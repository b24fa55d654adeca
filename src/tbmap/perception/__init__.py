"""Perception: from range readings to oriented, labelled walls and corners (SPEC section 4).

:func:`build_local_map` turns one robot's :class:`~tbmap.scan.Scan` objects into points in
its current compass frame; :func:`extract` finds Hough lines, segments, corners and walls
in them and labels them (``W_N``, ``V_NE``, ``C_SE``, ...) as
:class:`~tbmap.patterns.AtomicElement` values with geometry, plus a quality in [0, 1].
This stage reads the shared scan types only, never the simulator, so it runs on real logs.
"""

from __future__ import annotations

from tbmap.perception.corners import (
    Corner,
    Wall,
    classify_corner,
    find_corners,
    find_walls,
    quadrant_of,
    side_of,
)
from tbmap.perception.extraction import Extraction, estimate_axis_offset, extract, rotate_points
from tbmap.perception.hough import HoughLine, hough_accumulator, hough_lines
from tbmap.perception.localmap import LocalMap, LocalMapParams, build_local_map
from tbmap.perception.params import PerceptionParams
from tbmap.perception.segments import Segment, axis_deviation, extract_segments, fit_line

__all__ = [
    "Corner",
    "Extraction",
    "HoughLine",
    "LocalMap",
    "LocalMapParams",
    "PerceptionParams",
    "Segment",
    "Wall",
    "axis_deviation",
    "build_local_map",
    "classify_corner",
    "estimate_axis_offset",
    "extract",
    "extract_segments",
    "find_corners",
    "find_walls",
    "fit_line",
    "hough_accumulator",
    "hough_lines",
    "quadrant_of",
    "rotate_points",
    "side_of",
]
