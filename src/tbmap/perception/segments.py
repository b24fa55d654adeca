"""Segments: a line's inlier points, split at gaps, refit by least squares."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tbmap.errors import PerceptionError
from tbmap.perception.hough import HoughLine
from tbmap.perception.params import PerceptionParams

__all__ = ["Segment", "axis_deviation", "extract_segments", "fit_line"]

REFITS = 3
"""Rounds of (fit the inliers, gather the inliers of the fit) per Hough line."""

REASSIGNS = 1
"""Rounds of (give every inlier to its nearest segment, refit every segment)."""

END_WINDOW = 2
"""Steps from a segment's end inwards whose mean spacing decides if the end is a sparse
tail (outliers near the line) and is trimmed: see ``PerceptionParams.end_gap_m``."""


@dataclass(frozen=True, slots=True)
class Segment:
    """A wall segment fitted to points: its two end-points, support and fit residual.

    Parameters
    ----------
    start_m, end_m : tuple of float
        End-points, metres, in the frame of the points it was fitted to.
    n_points : int
        Number of inlier points.
    rms_m : float
        Root-mean-square distance of the inliers to the fitted line, metres.
    line : int
        Index of the Hough line it came from (-1 when unknown).

    Examples
    --------
    >>> seg = Segment((0.75, -1.0), (0.75, 1.0), n_points=40)
    >>> seg.length_m, round(seg.direction_rad, 4), seg.midpoint_m
    (2.0, 1.5708, (0.75, 0.0))
    """

    start_m: tuple[float, float]
    end_m: tuple[float, float]
    n_points: int = 0
    rms_m: float = 0.0
    line: int = -1

    def __post_init__(self) -> None:
        start = (float(self.start_m[0]), float(self.start_m[1]))
        end = (float(self.end_m[0]), float(self.end_m[1]))
        if not all(math.isfinite(v) for v in (*start, *end)):
            msg = f"Segment end-points must be finite, got {self.start_m!r}, {self.end_m!r}"
            raise PerceptionError(msg)
        object.__setattr__(self, "start_m", start)
        object.__setattr__(self, "end_m", end)
        object.__setattr__(self, "n_points", int(self.n_points))
        object.__setattr__(self, "rms_m", float(self.rms_m))
        object.__setattr__(self, "line", int(self.line))

    @property
    def length_m(self) -> float:
        """Distance between the end-points, metres."""
        return math.hypot(self.end_m[0] - self.start_m[0], self.end_m[1] - self.start_m[1])

    @property
    def direction_rad(self) -> float:
        """Direction from start to end, radians counter-clockwise from the x axis."""
        return math.atan2(self.end_m[1] - self.start_m[1], self.end_m[0] - self.start_m[0])

    @property
    def midpoint_m(self) -> tuple[float, float]:
        """The middle of the segment, metres."""
        return (
            0.5 * (self.start_m[0] + self.end_m[0]),
            0.5 * (self.start_m[1] + self.end_m[1]),
        )


def axis_deviation(direction_rad: float) -> float:
    """Return how far a direction is from the nearest axis, radians, in [0, pi/4].

    Examples
    --------
    >>> round(math.degrees(axis_deviation(math.radians(100.0))), 6)
    10.0
    """
    rest = math.remainder(direction_rad, math.pi / 2)
    return abs(rest)


def fit_line(points: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Fit a line to points by total least squares.

    Parameters
    ----------
    points : ndarray, shape (N, 2), N >= 2, metres

    Returns
    -------
    centroid : ndarray, shape (2,)
    direction : ndarray, shape (2,)
        Unit vector along the line (the principal axis of the points).

    Examples
    --------
    >>> c, d = fit_line(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]))
    >>> c.tolist(), np.abs(d).round(4).tolist()
    ([1.0, 1.0], [0.7071, 0.7071])
    """
    centroid = points.mean(axis=0)
    delta = points - centroid
    sxx = float(delta[:, 0] @ delta[:, 0])
    syy = float(delta[:, 1] @ delta[:, 1])
    sxy = float(delta[:, 0] @ delta[:, 1])
    angle = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    return centroid, np.array([math.cos(angle), math.sin(angle)])


def _tail_sparse(steps: NDArray[np.float64], end_gap_m: float) -> bool:
    """Whether the steps from an end point inwards average more than ``end_gap_m``."""
    return bool(steps.size) and float(steps.mean()) > end_gap_m


def _split_runs(
    along: NDArray[np.float64], gap_m: float, end_gap_m: float
) -> list[NDArray[np.intp]]:
    order = np.argsort(along, kind="stable")
    steps = np.diff(along[order])
    breaks = np.flatnonzero(steps > gap_m) + 1
    bounds = [0, *breaks.tolist(), order.size]
    runs: list[NDArray[np.intp]] = []
    for first, stop in itertools.pairwise(bounds):
        # drop a sparse tail at either end: outliers near the line stretch a segment
        lo, hi = first, stop
        while hi - lo > 1 and _tail_sparse(steps[lo : min(lo + END_WINDOW, hi - 1)], end_gap_m):
            lo += 1
        while hi - lo > 1 and _tail_sparse(
            steps[max(hi - 1 - END_WINDOW, lo) : hi - 1][::-1], end_gap_m
        ):
            hi -= 1
        runs.append(order[lo:hi])
    return runs


def extract_segments(
    points: NDArray[np.float64],
    lines: Sequence[HoughLine],
    *,
    params: PerceptionParams | None = None,
) -> tuple[tuple[Segment, ...], NDArray[np.int64]]:
    """Turn Hough lines into segments: inliers, split at gaps, refit, filtered.

    Lines are taken in the order given (strongest first). A line's inliers are the points
    not yet claimed within ``inlier_dist_m`` of it and no nearer to another line not yet
    taken (so a leg does not take the first points of the wall it meets); they are refit
    by total least squares and gathered again around the fitted line (three rounds), then
    split where consecutive points along it are more than ``gap_m`` apart, and the points
    at either end of a piece are trimmed while the next :data:`END_WINDOW` spacings
    inwards average more than ``end_gap_m`` (a sparse tail of outliers).
    Each piece is refit and kept if it has at least ``min_points`` points and is at least
    ``min_length_m`` long; its points are then claimed, so no point supports two
    segments. Then every claimed point goes to its nearest segment and each segment is
    refit (the first line to claim a corner's points takes some of the other leg's; this
    gives them back). Last, a segment nearly parallel (within ``corner_angle_tol_rad``) to
    a longer one, whose midpoint is within ``duplicate_dist_m`` of it and beside it, is
    absorbed by it.

    Parameters
    ----------
    points : ndarray, shape (N, 2), metres
        Finite points (see :func:`~tbmap.perception.hough.as_points`).
    lines : sequence of HoughLine
        Candidate lines in the same frame.
    params : PerceptionParams, optional

    Returns
    -------
    segments : tuple of Segment
        Kept segments, whatever their direction.
    owner : ndarray of int, shape (N,)
        For each point, the index of the segment it supports, or -1.

    Examples
    --------
    >>> ys = np.linspace(-1.0, 1.0, 41)
    >>> pts = np.column_stack([np.full(41, 0.75), ys])
    >>> pts = np.delete(pts, np.s_[18:27], axis=0)   # a 0.45 m gap in the wall
    >>> segs, owner = extract_segments(pts, [HoughLine(0.75, 0.0, 41)])
    >>> [(round(s.length_m, 2), s.n_points) for s in segs]
    [(0.85, 18), (0.65, 14)]
    """
    params = params or PerceptionParams()
    owner = np.full(points.shape[0], -1, dtype=np.int64)
    segments: list[Segment] = []
    if points.shape[0] < 2:
        return (), owner
    band = params.inlier_dist_m
    if not lines:
        return (), owner
    normals = np.array([line.normal for line in lines]).T  # (2, L)
    offsets = np.array([line.rho_m for line in lines])
    # distance of every point to every line; a point is an inlier only of its nearest
    # line, so the end of a leg does not take the first points of the wall it meets
    distance = np.abs(points @ normals - offsets)
    for index in range(len(lines)):
        # the refits move a line by less than a band: look only at points within two
        pool = np.flatnonzero((owner < 0) & (distance[:, index] <= 2.0 * band))
        own = distance[pool, index]
        distance[:, index] = np.inf  # this line is done; its left-overs may join later ones
        if pool.size < params.min_points:
            continue
        others = distance[pool].min(axis=1)
        near = (own <= others) & (own <= band)
        for _ in range(REFITS):
            if int(near.sum()) < params.min_points:
                break
            centroid, direction = fit_line(points[pool[near]])
            own = np.abs((points[pool] - centroid) @ np.array([-direction[1], direction[0]]))
            near = (own <= others) & (own <= band)
        if int(near.sum()) < params.min_points:
            continue
        candidates = pool[near]
        along = (points[candidates] - centroid) @ direction
        for run in _split_runs(along, params.gap_m, params.end_gap_m):
            if run.size < params.min_points:
                continue
            members = candidates[run]
            run_points = points[members]
            c, d = fit_line(run_points)
            t = (run_points - c) @ d
            t_min, t_max = float(t.min()), float(t.max())
            if t_max - t_min < params.min_length_m:
                continue
            residual = (run_points - c) @ np.array([-d[1], d[0]])
            start = c + t_min * d
            end = c + t_max * d
            owner[members] = len(segments)
            segments.append(
                Segment(
                    (float(start[0]), float(start[1])),
                    (float(end[0]), float(end[1])),
                    n_points=members.size,
                    rms_m=float(np.sqrt(np.mean(residual**2))),
                    line=index,
                )
            )
    segments, owner = _reassign(points, segments, owner, params)
    return _absorb_duplicates(segments, owner, params)


def _segment_distance(points: NDArray[np.float64], segment: Segment) -> NDArray[np.float64]:
    a = np.asarray(segment.start_m)
    b = np.asarray(segment.end_m)
    ab = b - a
    t = np.clip(((points - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    distance: NDArray[np.float64] = np.hypot(*(points - a - t[:, None] * ab).T)
    return distance


def _reassign(
    points: NDArray[np.float64],
    segments: list[Segment],
    owner: NDArray[np.int64],
    params: PerceptionParams,
) -> tuple[list[Segment], NDArray[np.int64]]:
    for _ in range(REASSIGNS):
        if len(segments) < 2:
            break
        members = np.flatnonzero(owner >= 0)
        pts = points[members]
        distance = np.column_stack([_segment_distance(pts, s) for s in segments])
        nearest = distance.argmin(axis=1)
        new_owner = np.full_like(owner, -1)
        refit: list[Segment] = []
        for k, old in enumerate(segments):
            mine = members[nearest == k]
            if mine.size < params.min_points:
                continue
            run_points = points[mine]
            c, d = fit_line(run_points)
            t = (run_points - c) @ d
            start, end = c + float(t.min()) * d, c + float(t.max()) * d
            if float(t.max() - t.min()) < params.min_length_m:
                continue
            residual = (run_points - c) @ np.array([-d[1], d[0]])
            new_owner[mine] = len(refit)
            refit.append(
                Segment(
                    (float(start[0]), float(start[1])),
                    (float(end[0]), float(end[1])),
                    n_points=mine.size,
                    rms_m=float(np.sqrt(np.mean(residual**2))),
                    line=old.line,
                )
            )
        segments, owner = refit, new_owner
    return segments, owner


def _absorbs(big: Segment, small: Segment, params: PerceptionParams) -> bool:
    angle = abs(math.remainder(big.direction_rad - small.direction_rad, math.pi))
    if angle > params.corner_angle_tol_rad:
        return False
    length = big.length_m
    if length <= 0.0:
        return False
    dx, dy = (big.end_m[0] - big.start_m[0]) / length, (big.end_m[1] - big.start_m[1]) / length
    mx, my = small.midpoint_m[0] - big.start_m[0], small.midpoint_m[1] - big.start_m[1]
    along = mx * dx + my * dy
    across = abs(-mx * dy + my * dx)
    return across <= params.duplicate_dist_m and -params.gap_m <= along <= length + params.gap_m


def _absorb_duplicates(
    segments: list[Segment], owner: NDArray[np.int64], params: PerceptionParams
) -> tuple[tuple[Segment, ...], NDArray[np.int64]]:
    # a wall's stray inliers can make a short segment a few centimetres beside it; no
    # office has two walls that close, so the longer segment takes the shorter one's points
    if not segments:
        return (), owner
    order = sorted(range(len(segments)), key=lambda k: -segments[k].length_m)
    kept: list[int] = []
    target = np.arange(len(segments))
    for k in order:
        host = next((h for h in kept if _absorbs(segments[h], segments[k], params)), None)
        if host is None:
            kept.append(k)
        else:
            target[k] = host
    kept.sort()
    renumber = np.full(len(segments) + 1, -1, dtype=np.int64)
    renumber[kept] = np.arange(len(kept))
    mapped = np.where(owner >= 0, renumber[target[np.maximum(owner, 0)]], -1)
    return tuple(segments[k] for k in kept), mapped
