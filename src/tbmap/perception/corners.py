"""Corners and walls from segments, and their oriented atomic labels (SPEC section 4).

A corner is two near-perpendicular segments whose end-points lie near their lines'
intersection, the vertex v. Each leg is oriented from its far end-point *towards* v
(unit directions v1, v2). The corner is **convex** when the robot r lies in the third
quadrant of the frame (v1, v2) at v, i.e. ``(r - v)·v1 < 0`` and ``(r - v)·v2 < 0``, and
**concave** otherwise (paper, section IV-A, Fig. 2). A convex corner is labelled by the
quadrant of v1 + v2, a concave one by the quadrant of -(v1 + v2); a wall (a segment that
is no corner's leg) by the side its normal points to from the robot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from tbmap.perception.params import PerceptionParams
from tbmap.perception.segments import Segment

__all__ = [
    "Corner",
    "Wall",
    "classify_corner",
    "find_corners",
    "find_walls",
    "quadrant_of",
    "side_of",
]

Vector = tuple[float, float]


@dataclass(frozen=True, slots=True)
class Corner:
    """A detected corner: its vertex, its two legs, convex or concave, and its label.

    Parameters
    ----------
    vertex_m : tuple of float
        The intersection of the legs' lines, metres, frame of the segments.
    legs : tuple of int
        Indices of the two leg segments in the extraction's ``segments``.
    leg_directions : tuple of two unit vectors
        v1, v2: each leg's direction from its far end-point towards the vertex.
    convex : bool
        True for a convex corner (the robot in the third quadrant of (v1, v2) at v).
    label : str
        ``V_q`` (convex) or ``C_q`` (concave), q one of ``NE SE SW NW``.
    leg_lengths_m : tuple of float
        The legs' segment lengths, metres.
    """

    vertex_m: Vector
    legs: tuple[int, int]
    leg_directions: tuple[Vector, Vector]
    convex: bool
    label: str
    leg_lengths_m: tuple[float, float]


@dataclass(frozen=True, slots=True)
class Wall:
    """A detected wall: a segment that is no corner's leg, with its side label.

    Parameters
    ----------
    segment : int
        Index of its segment in the extraction's ``segments``.
    foot_m : tuple of float
        Foot of the perpendicular from the robot to the wall's line, metres, frame of
        the segments.
    distance_m : float
        Distance from the robot to the wall's line, metres.
    label : str
        ``W_N``, ``W_E``, ``W_S`` or ``W_W``.
    length_m : float
        The segment's length, metres.
    """

    segment: int
    foot_m: Vector
    distance_m: float
    label: str
    length_m: float


def quadrant_of(vector: Vector) -> str:
    """Return the quadrant (``NE SE SW NW``) a vector points into; zero counts as positive.

    Examples
    --------
    >>> quadrant_of((1.0, -2.0)), quadrant_of((-0.5, 0.5))
    ('SE', 'NW')
    """
    north = "N" if vector[1] >= 0.0 else "S"
    east = "E" if vector[0] >= 0.0 else "W"
    return north + east


def side_of(vector: Vector) -> str:
    """Return the side (``N E S W``) nearest to a vector's direction.

    Examples
    --------
    >>> side_of((0.1, 0.9)), side_of((-1.0, 0.2))
    ('N', 'W')
    """
    if abs(vector[1]) >= abs(vector[0]):
        return "N" if vector[1] >= 0.0 else "S"
    return "E" if vector[0] >= 0.0 else "W"


def classify_corner(robot: Vector, vertex: Vector, v1: Vector, v2: Vector) -> tuple[bool, str]:
    """Apply SPEC's quadrant rule: return (convex, label) of a corner.

    Parameters
    ----------
    robot, vertex : tuple of float
        The robot's position r and the corner's vertex v, metres.
    v1, v2 : tuple of float
        The legs' directions, each from the leg's far end-point towards v.

    Examples
    --------
    The inside corner of a dead-end north-east of the robot is convex; the protruding
    corner of a crossing south-east of it is concave:

    >>> classify_corner((0.0, 0.0), (0.75, 0.75), (1.0, 0.0), (0.0, 1.0))
    (True, 'V_NE')
    >>> classify_corner((0.0, 0.0), (0.75, -0.75), (-1.0, 0.0), (0.0, 1.0))
    (False, 'C_SE')
    """
    rx, ry = robot[0] - vertex[0], robot[1] - vertex[1]
    convex = rx * v1[0] + ry * v1[1] < 0.0 and rx * v2[0] + ry * v2[1] < 0.0
    sx, sy = v1[0] + v2[0], v1[1] + v2[1]
    if convex:
        return True, "V_" + quadrant_of((sx, sy))
    return False, "C_" + quadrant_of((-sx, -sy))


def _unit(dx: float, dy: float) -> Vector:
    norm = math.hypot(dx, dy)
    return (dx / norm, dy / norm) if norm > 0.0 else (0.0, 0.0)


def _intersection(a: Segment, b: Segment) -> Vector | None:
    ax, ay = a.start_m
    dax, day = a.end_m[0] - ax, a.end_m[1] - ay
    bx, by = b.start_m
    dbx, dby = b.end_m[0] - bx, b.end_m[1] - by
    det = dax * (-dby) - day * (-dbx)
    if abs(det) < 1e-12:
        return None
    s = ((bx - ax) * (-dby) - (by - ay) * (-dbx)) / det
    return (ax + s * dax, ay + s * day)


def _near_and_far(segment: Segment, point: Vector) -> tuple[float, Vector]:
    d_start = math.dist(segment.start_m, point)
    d_end = math.dist(segment.end_m, point)
    if d_start <= d_end:
        return d_start, segment.end_m
    return d_end, segment.start_m


def find_corners(
    segments: Sequence[Segment],
    *,
    robot_xy: Vector = (0.0, 0.0),
    params: PerceptionParams | None = None,
) -> tuple[Corner, ...]:
    """Return the corners formed by pairs of segments.

    Two segments form a corner when their directions are within
    ``corner_angle_tol_rad`` of perpendicular and each has an end-point within
    ``corner_dist_m`` of their lines' intersection v.

    Parameters
    ----------
    segments : sequence of Segment
        Metres, one frame.
    robot_xy : tuple of float
        The robot's position in that frame, metres.
    params : PerceptionParams, optional

    Examples
    --------
    >>> north = Segment((-0.75, 0.75), (0.75, 0.75), 30)
    >>> east = Segment((0.75, -1.3), (0.75, 0.7), 30)
    >>> [(c.label, c.convex, c.vertex_m) for c in find_corners([north, east])]
    [('V_NE', True, (0.75, 0.75))]
    """
    params = params or PerceptionParams()
    cos_tol = math.sin(params.corner_angle_tol_rad)
    corners: list[Corner] = []
    for i in range(len(segments)):
        a = segments[i]
        da = _unit(a.end_m[0] - a.start_m[0], a.end_m[1] - a.start_m[1])
        for j in range(i + 1, len(segments)):
            b = segments[j]
            db = _unit(b.end_m[0] - b.start_m[0], b.end_m[1] - b.start_m[1])
            if abs(da[0] * db[0] + da[1] * db[1]) > cos_tol:
                continue
            vertex = _intersection(a, b)
            if vertex is None:
                continue
            near_a, far_a = _near_and_far(a, vertex)
            near_b, far_b = _near_and_far(b, vertex)
            if near_a > params.corner_dist_m or near_b > params.corner_dist_m:
                continue
            v1 = _unit(vertex[0] - far_a[0], vertex[1] - far_a[1])
            v2 = _unit(vertex[0] - far_b[0], vertex[1] - far_b[1])
            convex, label = classify_corner(robot_xy, vertex, v1, v2)
            corners.append(
                Corner(
                    vertex_m=vertex,
                    legs=(i, j),
                    leg_directions=(v1, v2),
                    convex=convex,
                    label=label,
                    leg_lengths_m=(a.length_m, b.length_m),
                )
            )
    return tuple(corners)


def _extends(leg: Segment, piece: Segment, params: PerceptionParams) -> bool:
    angle = abs(math.remainder(leg.direction_rad - piece.direction_rad, math.pi))
    if angle > params.corner_angle_tol_rad or leg.length_m <= 0.0:
        return False
    dx = (leg.end_m[0] - leg.start_m[0]) / leg.length_m
    dy = (leg.end_m[1] - leg.start_m[1]) / leg.length_m
    best = math.inf
    for px, py in (piece.start_m, piece.end_m):
        rx, ry = px - leg.start_m[0], py - leg.start_m[1]
        along = rx * dx + ry * dy
        across = abs(ry * dx - rx * dy)
        if across > params.duplicate_dist_m:
            continue
        gap = max(0.0, -along, along - leg.length_m)
        best = min(best, gap)
    return best <= params.leg_gap_m


def find_walls(
    segments: Sequence[Segment],
    corners: Sequence[Corner],
    *,
    robot_xy: Vector = (0.0, 0.0),
    params: PerceptionParams | None = None,
) -> tuple[Wall, ...]:
    """Return the segments that are no corner's leg as walls, labelled by side.

    A segment that continues a corner's leg (nearly parallel, an end-point within
    ``duplicate_dist_m`` of the leg's line and at most ``leg_gap_m`` beyond its end) is the
    same wall seen through a gap, such as the sector a teammate occludes, and is no wall
    of its own.

    Examples
    --------
    >>> [w.label for w in find_walls([Segment((0.75, -1.0), (0.75, 1.0), 40)], [])]
    ['W_E']
    """
    params = params or PerceptionParams()
    legs = {leg for corner in corners for leg in corner.legs}
    walls: list[Wall] = []
    for index, segment in enumerate(segments):
        if index in legs or any(_extends(segments[leg], segment, params) for leg in legs):
            continue
        d = _unit(segment.end_m[0] - segment.start_m[0], segment.end_m[1] - segment.start_m[1])
        normal = (-d[1], d[0])
        mx, my = segment.midpoint_m
        signed = (mx - robot_xy[0]) * normal[0] + (my - robot_xy[1]) * normal[1]
        foot = (robot_xy[0] + signed * normal[0], robot_xy[1] + signed * normal[1])
        sign = 1.0 if signed >= 0.0 else -1.0
        towards = (sign * normal[0], sign * normal[1])
        walls.append(
            Wall(
                segment=index,
                foot_m=foot,
                distance_m=abs(signed),
                label="W_" + side_of(towards),
                length_m=segment.length_m,
            )
        )
    return tuple(walls)
