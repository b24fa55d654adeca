"""Pictures of a local map and what perception made of it: the view to debug a wrong label.

:func:`plot_extraction` draws points, Hough lines, segments, corners (convex filled,
concave hollow) and labels on a matplotlib ``Axes``; :func:`draw_local_map` does the
whole step for a list of :class:`~tbmap.scan.Scan` objects (local map, extraction,
picture). Only the CLI reads saved simulation runs; this module takes scans, so it works
on real logs too. ``python -m tbmap.experiments.perception_plots OUT.png`` draws the README's
example picture from seeded synthetic local maps.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from tbmap.perception.extraction import Extraction, extract
from tbmap.perception.hough import as_points
from tbmap.perception.localmap import LocalMap, LocalMapParams, build_local_map
from tbmap.perception.params import PerceptionParams
from tbmap.scan import Scan

__all__ = ["draw_local_map", "plot_extraction"]

_SEGMENT = "tab:blue"
_OFF_AXIS = "tab:red"
_LINE = "0.6"
_CONVEX = "tab:green"
_CONCAVE = "tab:orange"


def _clip_line(
    rho: float, theta: float, box: tuple[float, float, float, float]
) -> tuple[tuple[float, float], tuple[float, float]] | None:
    x0, x1, y0, y1 = box
    c, s = math.cos(theta), math.sin(theta)
    points: list[tuple[float, float]] = []
    if abs(s) > 1e-9:
        points += [(x, (rho - x * c) / s) for x in (x0, x1)]
    if abs(c) > 1e-9:
        points += [((rho - y * s) / c, y) for y in (y0, y1)]
    inside = [
        (x, y) for x, y in points if x0 - 1e-9 <= x <= x1 + 1e-9 and y0 - 1e-9 <= y <= y1 + 1e-9
    ]
    if len(inside) < 2:
        return None
    inside.sort()
    return inside[0], inside[-1]


def plot_extraction(
    points: object,
    extraction: Extraction,
    *,
    ax: Axes,
    title: str | None = None,
    show_lines: bool = True,
) -> Axes:
    """Draw a local map and its extraction on ``ax``.

    Parameters
    ----------
    points : array_like, shape (N, 2), metres
        The local map, in the frame the extraction was made in (after any axis offset).
    extraction : Extraction
        The result of :func:`~tbmap.perception.extract` on those points.
    ax : matplotlib.axes.Axes
        Where to draw.
    title : str, optional
        Axes title; default the labels and the quality.
    show_lines : bool
        Draw the Hough lines (thin grey) under the segments.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``. Artists carry labels (``gid``) ``points``, ``line``, ``segment``,
        ``off-axis``, ``convex``, ``concave`` and ``robot`` for tests and legends.
    """
    array = as_points(points)
    rx, ry = extraction.robot_xy
    if array.size:
        ax.scatter(array[:, 0], array[:, 1], s=3, c="0.35", lw=0, gid="points")
        low = np.minimum(array.min(axis=0), (rx, ry)) - 0.2
        high = np.maximum(array.max(axis=0), (rx, ry)) + 0.2
    else:
        low, high = np.array([rx - 1.6, ry - 1.6]), np.array([rx + 1.6, ry + 1.6])
    box = (float(low[0]), float(high[0]), float(low[1]), float(high[1]))
    if show_lines:
        for line in extraction.lines:
            ends = _clip_line(line.rho_m, line.theta_rad, box)
            if ends is not None:
                (ax0, ay0), (ax1, ay1) = ends
                ax.plot([ax0, ax1], [ay0, ay1], color=_LINE, lw=0.6, ls="--", gid="line")
    for segment in extraction.off_axis:
        xs, ys = zip(segment.start_m, segment.end_m, strict=True)
        ax.plot(xs, ys, color=_OFF_AXIS, lw=1.5, ls=":", gid="off-axis")
    for segment in extraction.segments:
        xs, ys = zip(segment.start_m, segment.end_m, strict=True)
        ax.plot(xs, ys, color=_SEGMENT, lw=2.5, solid_capstyle="round", gid="segment")
    for wall in extraction.walls:
        mx, my = extraction.segments[wall.segment].midpoint_m
        ax.annotate(
            wall.label,
            (mx, my),
            xytext=(rx + 0.8 * (mx - rx), ry + 0.8 * (my - ry)),
            ha="center",
            va="center",
            fontsize=8,
            color=_SEGMENT,
        )
    for corner in extraction.corners:
        vx, vy = corner.vertex_m
        colour = _CONVEX if corner.convex else _CONCAVE
        ax.plot(
            [vx],
            [vy],
            marker="o" if corner.convex else "s",
            ms=9,
            mfc=colour if corner.convex else "none",
            mec=colour,
            mew=2,
            ls="none",
            gid="convex" if corner.convex else "concave",
        )
        for (dx, dy), length in zip(corner.leg_directions, corner.leg_lengths_m, strict=True):
            reach = min(0.3, length)
            ax.annotate(
                "",
                (vx, vy),
                xytext=(vx - reach * dx, vy - reach * dy),
                arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.2},
            )
        ax.annotate(
            corner.label,
            (vx, vy),
            xytext=(rx + 0.75 * (vx - rx), ry + 0.75 * (vy - ry)),
            ha="center",
            va="center",
            fontsize=8,
            color=colour,
            fontweight="bold",
        )
    ax.plot([rx], [ry], marker="^", ms=8, color="black", ls="none", gid="robot")
    ax.set_xlim(box[0], box[1])
    ax.set_ylim(box[2], box[3])
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    if title is None:
        labels = ", ".join(sorted(extraction.labels)) or "no labels"
        title = f"{labels}  (quality {extraction.quality:.2f})"
    ax.set_title(title, fontsize=9)
    return ax


def draw_local_map(
    scans: Sequence[Scan],
    *,
    at_s: float | None = None,
    robot: int | None = None,
    path: str | Path | None = None,
    axis_offset_rad: float = 0.0,
    params: PerceptionParams | None = None,
    window: LocalMapParams | None = None,
) -> tuple[LocalMap, Extraction, Figure]:
    """Build one robot's local map at ``at_s``, extract it, and draw both.

    Parameters
    ----------
    scans : sequence of Scan
        Scans of one robot, or of several with ``robot`` given.
    at_s : float, optional
        Time, seconds; default the latest scan.
    robot : int, optional
        Which robot (required when ``scans`` mixes robots).
    path : str or Path, optional
        Where to save the picture (format from the suffix, e.g. ``.png``).
    axis_offset_rad : float
        Building-axis offset, as in :func:`~tbmap.perception.build_local_map`.
    params : PerceptionParams, optional
    window : LocalMapParams, optional

    Returns
    -------
    local_map : LocalMap
    extraction : Extraction
    figure : matplotlib.figure.Figure
    """
    local = build_local_map(
        scans, at_s=at_s, robot=robot, axis_offset_rad=axis_offset_rad, params=window
    )
    extraction = extract(local.points_m, params=params)
    figure = Figure(figsize=(5.5, 5.5), layout="constrained")
    ax = figure.add_subplot()
    labels = ", ".join(sorted(extraction.labels)) or "no labels"
    plot_extraction(
        local.points_m,
        extraction,
        ax=ax,
        title=(
            f"robot {local.robot}, t = {local.time_s:.2f} s "
            f"(window from {local.start_s:.2f} s, {local.points_m.shape[0]} points)\n"
            f"{labels}  (quality {extraction.quality:.2f})"
        ),
    )
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        figure.savefig(path, dpi=120)
    return local, extraction, figure


def _example_figure(path: str) -> None:
    from tbmap.perception.synthetic import synthetic_local_map

    cases = [("T:ESW", 3), ("L:ES", 7), ("D:S", 1), ("X:NESW", 2)]
    figure = Figure(figsize=(10, 10), layout="constrained")
    for index, (pattern, seed) in enumerate(cases):
        points: NDArray[np.float64] = synthetic_local_map(pattern, rng=seed)
        extraction = extract(points)
        ax = figure.add_subplot(2, 2, index + 1)
        labels = ", ".join(sorted(extraction.labels)) or "no labels"
        plot_extraction(
            points,
            extraction,
            ax=ax,
            title=f"{pattern}, seed {seed}: {labels}  (quality {extraction.quality:.2f})",
        )
    figure.savefig(path, dpi=110)


if __name__ == "__main__":
    _example_figure(sys.argv[1] if len(sys.argv) > 1 else "perception_extraction.png")
