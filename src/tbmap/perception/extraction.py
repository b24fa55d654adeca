"""From a local map's points to labelled atomic elements: :func:`extract`."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tbmap.errors import PerceptionError
from tbmap.patterns.elements import AtomicElement
from tbmap.perception.corners import Corner, Wall, find_corners, find_walls
from tbmap.perception.hough import HoughLine, as_points, hough_lines
from tbmap.perception.params import PerceptionParams
from tbmap.perception.segments import Segment, axis_deviation, extract_segments

__all__ = ["Extraction", "estimate_axis_offset", "extract", "rotate_points"]


@dataclass(frozen=True, slots=True)
class Extraction:
    """What perception made of one local map.

    All geometry is in the frame of the points given to :func:`extract`, rotated by its
    ``axis_offset_rad`` (so the building's axes are the frame's axes).

    Attributes
    ----------
    lines : tuple of HoughLine
        The Hough peaks, strongest first.
    segments : tuple of Segment
        Kept segments: long enough, supported, within ``max_axis_deviation_rad`` of an
        axis. Corner legs and walls index into this tuple.
    off_axis : tuple of Segment
        Segments dropped for being too far off the axes (shown when debugging).
    corners : tuple of Corner
    walls : tuple of Wall
    elements : tuple of AtomicElement
        One per wall and corner, with geometry relative to the robot: a wall's foot of
        the perpendicular and length, a corner's vertex and shorter leg's length.
    labels : frozenset of str
        The elements' labels, e.g. ``frozenset({"W_E", "W_W"})``.
    quality : float
        In [0, 1]: the share of the local map's points that support a kept segment.
        0 when there are fewer than two points or no segment.
    n_points : int
        Finite points used (after thinning to at most ``max_points``).
    robot_xy : tuple of float
        The robot's position, same frame.
    axis_offset_rad : float
        The building-axis offset that was applied.
    """

    lines: tuple[HoughLine, ...]
    segments: tuple[Segment, ...]
    off_axis: tuple[Segment, ...]
    corners: tuple[Corner, ...]
    walls: tuple[Wall, ...]
    elements: tuple[AtomicElement, ...]
    labels: frozenset[str]
    quality: float
    n_points: int
    robot_xy: tuple[float, float] = (0.0, 0.0)
    axis_offset_rad: float = 0.0

    @classmethod
    def empty(cls, *, n_points: int = 0, robot_xy: tuple[float, float] = (0.0, 0.0)) -> Extraction:
        """Return the extraction of a local map with nothing in it: no labels, quality 0."""
        return cls((), (), (), (), (), (), frozenset(), 0.0, n_points, robot_xy)


def rotate_points(points: NDArray[np.float64], angle_rad: float) -> NDArray[np.float64]:
    """Return ``points`` (N, 2) rotated counter-clockwise by ``angle_rad`` about the origin.

    Examples
    --------
    >>> rotate_points(np.array([[1.0, 0.0]]), math.pi / 2).round(6).tolist()
    [[0.0, 1.0]]
    """
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    rotated: NDArray[np.float64] = points @ np.array([[c, s], [-s, c]])
    return rotated


def _robot_xy(robot_xy: Sequence[float]) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in robot_xy)
    except (TypeError, ValueError) as exc:
        msg = f"robot_xy must be two numbers, got {robot_xy!r}"
        raise PerceptionError(msg) from exc
    if not (math.isfinite(x) and math.isfinite(y)):
        msg = f"robot_xy must be finite, got {robot_xy!r}"
        raise PerceptionError(msg)
    return (x, y)


def extract(
    points: object,
    *,
    robot_xy: Sequence[float] = (0.0, 0.0),
    axis_offset_rad: float = 0.0,
    params: PerceptionParams | None = None,
    lines: Sequence[HoughLine] | None = None,
) -> Extraction:
    """Extract walls and corners with their oriented labels from a local map.

    The steps of SPEC section 4: Hough lines (:func:`~tbmap.perception.hough_lines`),
    their inliers split at gaps into least-squares segments
    (:func:`~tbmap.perception.extract_segments`), segments off the axes dropped, corners
    from near-perpendicular pairs meeting near their intersection
    (:func:`~tbmap.perception.find_corners`), the remaining segments as walls, and the
    labels of both.

    Parameters
    ----------
    points : array_like, shape (N, 2), metres, compass frame
        The local map. Rows with a NaN or an infinity are dropped; an empty array, or
        fewer than two finite points, gives :meth:`Extraction.empty`. More than
        ``params.max_points`` points are thinned to that many, evenly spaced.
    robot_xy : tuple of float
        The robot's position in the points' frame (the local map puts it at the origin).
    axis_offset_rad : float
        The building's axes are this far counter-clockwise from the compass axes; the
        points (and ``robot_xy``) are rotated by minus this first, so labels are sides of
        the building. See :func:`estimate_axis_offset`.
    params : PerceptionParams, optional
        Every threshold; defaults from SPEC section 4.
    lines : sequence of HoughLine, optional
        Lines from another detector, in the rotated frame, to use instead of
        :func:`~tbmap.perception.hough_lines` (the benchmark compares detectors this way).

    Returns
    -------
    Extraction

    Raises
    ------
    PerceptionError
        If ``points`` is neither empty nor of shape (N, 2), or ``robot_xy`` or
        ``axis_offset_rad`` is not finite.

    Examples
    --------
    A corridor running north-south, 1.5 m wide, seen from its middle:

    >>> ys = np.linspace(-1.2, 1.2, 49)
    >>> corridor = np.concatenate([np.column_stack([np.full(49, 0.75), ys]),
    ...                            np.column_stack([np.full(49, -0.75), ys])])
    >>> found = extract(corridor)
    >>> sorted(found.labels), found.quality
    (['W_E', 'W_W'], 1.0)
    >>> [(e.label, [round(v, 3) + 0.0 for v in e.position_m]) for e in found.elements]
    [('W_W', [-0.75, 0.0]), ('W_E', [0.75, 0.0])]
    """
    params = params or PerceptionParams()
    robot = _robot_xy(robot_xy)
    if not math.isfinite(axis_offset_rad):
        msg = f"axis_offset_rad must be finite, got {axis_offset_rad!r}"
        raise PerceptionError(msg)
    array = as_points(points)
    if axis_offset_rad != 0.0:
        array = rotate_points(array, -axis_offset_rad)
        robot_rot = rotate_points(np.array([robot]), -axis_offset_rad)[0]
        robot = (float(robot_rot[0]), float(robot_rot[1]))
    if array.shape[0] > params.max_points:
        # evenly spaced indices keep max_points points (a stride of 2 would halve 816 to 408)
        keep = np.linspace(0, array.shape[0] - 1, params.max_points).round().astype(np.intp)
        array = np.ascontiguousarray(array[keep])
    n_points = int(array.shape[0])
    if n_points < 2:
        return Extraction.empty(n_points=n_points, robot_xy=robot)
    found_lines = tuple(lines) if lines is not None else hough_lines(array, params=params)
    all_segments, owner = extract_segments(array, found_lines, params=params)
    kept: list[Segment] = []
    kept_index: list[int] = []
    off_axis: list[Segment] = []
    for index, segment in enumerate(all_segments):
        if axis_deviation(segment.direction_rad) <= params.max_axis_deviation_rad:
            kept.append(segment)
            kept_index.append(index)
        else:
            off_axis.append(segment)
    corners = find_corners(kept, robot_xy=robot, params=params)
    walls = find_walls(kept, corners, robot_xy=robot, params=params)
    elements = _elements(corners, walls, robot)
    supported = int(np.isin(owner, kept_index).sum()) if kept_index else 0
    quality = supported / n_points
    return Extraction(
        lines=found_lines,
        segments=tuple(kept),
        off_axis=tuple(off_axis),
        corners=corners,
        walls=walls,
        elements=elements,
        labels=frozenset(element.label for element in elements),
        quality=float(quality),
        n_points=n_points,
        robot_xy=robot,
        axis_offset_rad=float(axis_offset_rad),
    )


def _elements(
    corners: Sequence[Corner], walls: Sequence[Wall], robot: tuple[float, float]
) -> tuple[AtomicElement, ...]:
    elements = [
        AtomicElement(
            wall.label,
            position_m=(wall.foot_m[0] - robot[0], wall.foot_m[1] - robot[1]),
            length_m=wall.length_m,
        )
        for wall in walls
    ]
    elements.extend(
        AtomicElement(
            corner.label,
            position_m=(corner.vertex_m[0] - robot[0], corner.vertex_m[1] - robot[1]),
            length_m=min(corner.leg_lengths_m),
        )
        for corner in corners
    )
    return tuple(elements)


def estimate_axis_offset(points: object, *, params: PerceptionParams | None = None) -> float:
    """Estimate the building-axis offset from the dominant wall direction.

    For logs where north is unknown or the building is not aligned with the compass:
    every segment found (whatever its direction) votes for its direction modulo 90
    degrees, weighted by its number of points; the offset is the circular mean of those
    directions on the 90-degree circle.

    Parameters
    ----------
    points : array_like, shape (N, 2), metres, compass frame
    params : PerceptionParams, optional

    Returns
    -------
    float
        The offset in radians, in [-pi/4, pi/4): pass it as ``axis_offset_rad`` to
        :func:`extract`. 0.0 when no segment is found.

    Examples
    --------
    >>> ys = np.linspace(-1.2, 1.2, 49)
    >>> corridor = np.concatenate([np.column_stack([np.full(49, 0.75), ys]),
    ...                            np.column_stack([np.full(49, -0.75), ys])])
    >>> turned = rotate_points(corridor, math.radians(30.0))
    >>> round(math.degrees(estimate_axis_offset(turned)), 1)
    30.0
    """
    params = params or PerceptionParams()
    array = as_points(points)
    if array.shape[0] < 2:
        return 0.0
    segments, _ = extract_segments(array, hough_lines(array, params=params), params=params)
    if not segments:
        return 0.0
    weights = np.array([segment.n_points for segment in segments], dtype=np.float64)
    angles = 4.0 * np.array([segment.direction_rad for segment in segments])
    mean = math.atan2(float(weights @ np.sin(angles)), float(weights @ np.cos(angles))) / 4.0
    return mean if mean < math.pi / 4 else mean - math.pi / 2
