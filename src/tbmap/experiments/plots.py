"""Pictures of runs: the estimation timeline (paper Figs. 6-7) and the topological map.

Figures are drawn on :class:`matplotlib.figure.Figure` objects (no pyplot state, no
screen needed) and saved as PNG.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle
from numpy.typing import NDArray

from tbmap.experiments.runner import RunResult
from tbmap.patterns import oriented_frame, type_frame
from tbmap.sim import GridMap, Scenario, SimulationRun
from tbmap.sim.team import formation_offsets, mounting_offsets
from tbmap.topomap import TopologicalMap, pattern_type

__all__ = [
    "draw_floor_plan",
    "draw_map",
    "draw_readings",
    "draw_scan_map",
    "draw_scenario",
    "draw_timeline",
    "draw_topomap",
]

ORIENTED = oriented_frame().elements
TYPES = type_frame().elements
_AMBIGUOUS = "?"
_TYPE_COLOURS = {"L": "#8e44ad", "O": "#7f8c8d", "D": "#c0392b", "T": "#2980b9", "X": "#27ae60"}
_SIDE_VECTORS = {"N": (0.0, 1.0), "E": (1.0, 0.0), "S": (0.0, -1.0), "W": (-1.0, 0.0)}


def _save(figure: Figure, path: str | Path) -> Path:
    path = Path(path)
    figure.savefig(path, dpi=110, bbox_inches="tight")
    return path


def _levels(values: Sequence[str | None], order: Sequence[str]) -> list[float]:
    index = {name: i for i, name in enumerate(order)}
    return [float(index[v]) if v is not None and v in index else math.nan for v in values]


def draw_timeline(result: RunResult, path: str | Path) -> Path:
    """Draw the estimates over time: ground truth, step 1, step 2, joint, conflict.

    The paper's Figs. 6 and 7: the top panel shows oriented patterns (ground truth, the
    two-step and the joint estimates), the middle one types (ground truth and step 1's
    estimate, ``?`` for an ambiguous one), the bottom one the conflict m(empty).
    Transition steps (SPEC section 11) are shaded.
    """
    records = result.records
    t = np.array([r.time_s for r in records])
    figure = Figure(figsize=(11, 7.5))
    top, middle, bottom = figure.subplots(
        3, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1.6, 1]}
    )
    truth = [r.truth for r in records]
    oriented_order = [*ORIENTED, _AMBIGUOUS]
    two = [r.estimate_two_step or (_AMBIGUOUS if r.two_step is not None else None) for r in records]
    joint = [r.estimate_joint or (_AMBIGUOUS if r.joint is not None else None) for r in records]
    top.step(
        t, _levels(truth, oriented_order), where="post", color="green", lw=2.5, label="ground truth"
    )
    top.plot(
        t, _levels(two, oriented_order), "b--", lw=1.2, marker=".", ms=4, label="two-step (step 2)"
    )
    top.plot(
        t,
        _levels(joint, oriented_order),
        linestyle="none",
        marker="x",
        ms=4,
        color="darkorange",
        label="joint (15 patterns)",
    )
    top.set_yticks(range(len(oriented_order)), oriented_order, fontsize=7)
    top.set_ylabel("oriented pattern")
    top.legend(loc="upper right", fontsize=8, ncol=3)
    type_order = [*TYPES, _AMBIGUOUS]
    true_types = [None if v is None else pattern_type(v) for v in truth]
    step1 = [r.estimate_type or _AMBIGUOUS for r in records]
    middle.step(
        t,
        _levels(true_types, type_order),
        where="post",
        color="green",
        lw=2.5,
        label="ground truth",
    )
    middle.plot(
        t, _levels(step1, type_order), "r--", marker="x", ms=4, lw=0.8, label="step 1 (types)"
    )
    middle.set_yticks(range(len(type_order)), type_order)
    middle.set_ylabel("type")
    middle.legend(loc="upper right", fontsize=8, ncol=2)
    bottom.plot(t, [r.conflict for r in records], color="black", lw=1, label="joint")
    bottom.plot(
        t, [r.conflict_type for r in records], color="red", lw=0.8, alpha=0.7, label="step 1"
    )
    bottom.set_ylim(-0.02, 1.02)
    bottom.set_ylabel("m(∅)")
    bottom.set_xlabel("time (s)")
    bottom.legend(loc="upper right", fontsize=8, ncol=2)
    for axes in (top, middle, bottom):
        for r in records:
            if r.kind == "transition":
                axes.axvspan(r.time_s - 0.5, r.time_s + 0.5, color="0.9", lw=0, zorder=0)
        axes.grid(axis="x", alpha=0.3)
    summary = result.summary()
    figure.suptitle(
        f"{result.scenario.name}: {result.robots} robot(s), seed {result.seed}, "
        f"{'noisy' if result.noise else 'noise-free'} — accuracy joint "
        f"{_pct(summary['accuracy_oriented'])}, two-step {_pct(summary['accuracy_two_step'])}"
    )
    return _save(figure, path)


def _pct(value: float | None) -> str:
    return "n/a" if value is None else f"{100 * value:.0f}%"


def draw_floor_plan(axes: Any, grid: GridMap) -> None:
    """Draw a grid map's solid cells and walls on ``axes`` (world frame, metres)."""
    n_rows, n_cols = grid.shape
    cell = grid.cell_m
    solid = ~np.asarray(grid.free)
    axes.imshow(
        np.where(solid, 0.82, 1.0),
        cmap="gray",
        vmin=0,
        vmax=1,
        extent=(0, n_cols * cell, 0, n_rows * cell),
        origin="upper",
        interpolation="nearest",
        zorder=0,
    )
    for x0, y0, x1, y1 in grid.wall_segments().tolist():
        axes.plot([x0, x1], [y0, y1], color="black", lw=1.5, zorder=1)
    axes.set_aspect("equal")
    axes.set_xlim(0, n_cols * cell)
    axes.set_ylim(0, n_rows * cell)
    axes.set_xlabel("x (m, east)")
    axes.set_ylabel("y (m, north)")


def draw_topomap(
    axes: Any,
    topomap: TopologicalMap,
    *,
    glyph_m: float = 0.5,
    correct: Sequence[bool] | None = None,
) -> None:
    """Draw a topological map: edges, and each node as its pattern's shape.

    A node's glyph has an arm towards each open side of its pattern (a plus for a
    crossing, a T for a T-junction, ...), coloured by type; ``correct`` (one flag per
    node) outlines wrong nodes in red.
    """
    graph = topomap.graph
    for a, b, data in graph.edges(data=True):
        xa, ya = graph.nodes[a]["x_m"], graph.nodes[a]["y_m"]
        xb, yb = graph.nodes[b]["x_m"], graph.nodes[b]["y_m"]
        axes.plot([xa, xb], [ya, yb], color="0.35", lw=1 + data["traversals"], zorder=2, alpha=0.7)
    for node in sorted(graph.nodes):
        attrs = graph.nodes[node]
        x, y = attrs["x_m"], attrs["y_m"]
        colour = _TYPE_COLOURS.get(attrs["type"], "black")
        for side in attrs["orientation"]:
            dx, dy = _SIDE_VECTORS[side]
            axes.plot(
                [x, x + glyph_m * dx],
                [y, y + glyph_m * dy],
                color=colour,
                lw=4,
                solid_capstyle="butt",
                zorder=3,
            )
        wrong = correct is not None and not correct[node]
        axes.add_patch(
            Rectangle(
                (x - 0.12, y - 0.12),
                0.24,
                0.24,
                facecolor=colour,
                edgecolor="red" if wrong else "black",
                lw=2.5 if wrong else 0.8,
                zorder=4,
            )
        )
        axes.annotate(
            f"{node}: {attrs['pattern']}",
            (x, y),
            xytext=(6, 6),
            textcoords="offset points",
            fontsize=7,
            zorder=5,
        )


def draw_map(result: RunResult, path: str | Path) -> Path:
    """Draw the floor plan, the route driven and the topological map found over it."""
    figure = Figure(figsize=(8, 8))
    axes = figure.subplots()
    grid = result.scenario.grid
    draw_floor_plan(axes, grid)
    centroids = result.simulation.centroid_m
    axes.plot(
        centroids[:, 0],
        centroids[:, 1],
        color="tab:orange",
        lw=1,
        alpha=0.8,
        label="formation centroid",
        zorder=1,
    )
    topo = result.topomap
    flags = []
    for node in sorted(topo.graph.nodes):
        attrs = topo.graph.nodes[node]
        row, col = grid.cell_at(attrs["x_m"], attrs["y_m"])
        truth = grid.pattern(row, col) if grid.is_free(row, col) else None
        flags.append(truth == attrs["pattern"])
    draw_topomap(axes, topo, correct=flags)
    c = result.comparison
    axes.set_title(
        f"{result.scenario.name}: {c.correct}/{c.true} true places found, "
        f"{len(c.wrong)} wrong ({result.robots} robot(s), seed {result.seed})",
        fontsize=10,
    )
    axes.legend(loc="lower right", fontsize=8)
    return _save(figure, path)


_ROBOT_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown")


def _axes_for(scenario: Scenario, *, title: str) -> tuple[Figure, Any]:
    width_m, height_m = scenario.grid.size_m
    scale = 7.5 / max(width_m, height_m)
    figure = Figure(figsize=(max(3.0, width_m * scale + 0.6), max(3.0, height_m * scale + 0.8)))
    axes = figure.add_subplot(1, 1, 1)
    draw_floor_plan(axes, scenario.grid)
    axes.set_title(title, fontsize=10)
    return figure, axes


def _route_xy(scenario: Scenario) -> tuple[list[float], list[float]]:
    points = [scenario.grid.cell_centre(r, c) for r, c in scenario.route]
    return [p[0] for p in points], [p[1] for p in points]


def draw_scenario(scenario: Scenario, path: str | Path) -> Path:
    """Draw the map, each free cell's ground-truth pattern, the route and the formation.

    The formation is drawn at the route's start: each robot's disk, its array axis
    (arrow) and its rays.

    Returns
    -------
    Path
        The PNG written.
    """
    figure, axes = _axes_for(scenario, title=f"{scenario.name}: patterns, route, formation")
    grid = scenario.grid
    for (row, col), name in grid.patterns().items():
        x, y = grid.cell_centre(row, col)
        colour = "0.25" if name.startswith("O") else "darkred"
        axes.text(x, y + 0.42 * grid.cell_m, name, ha="center", va="top", fontsize=6, color=colour)
    xs, ys = _route_xy(scenario)
    axes.plot(xs, ys, color="tab:blue", linewidth=1.0, alpha=0.7, label="route")
    axes.plot(
        xs[0], ys[0], marker="o", color="tab:blue", markersize=4, linestyle="none", label="start"
    )
    axes.plot(
        xs[-1], ys[-1], marker="s", color="tab:blue", markersize=4, linestyle="none", label="end"
    )
    heading = math.atan2(ys[1] - ys[0], xs[1] - xs[0])
    offsets = formation_offsets(scenario.robots, cell_m=grid.cell_m)
    mounts = mounting_offsets(scenario.robots, cell_m=grid.cell_m)
    rays = np.radians(np.array(scenario.sensor.ray_angles_deg))
    cos, sin = math.cos(heading), math.sin(heading)
    radius = scenario.robots.radius_m
    for index, ((ox, oy), mount) in enumerate(zip(offsets, mounts, strict=True)):
        colour = _ROBOT_COLOURS[index % len(_ROBOT_COLOURS)]
        px = xs[0] + cos * ox - sin * oy
        py = ys[0] + sin * ox + cos * oy
        axes.add_patch(
            Circle(
                (px, py),
                radius,
                facecolor=colour,
                edgecolor="black",
                lw=0.5,
                label=f"robot {index} (array axis: arrow)",
            )
        )
        for ray in rays:
            angle = heading + mount + ray
            reach = 0.35
            axes.plot(
                [px, px + reach * math.cos(angle)],
                [py, py + reach * math.sin(angle)],
                color=colour,
                linewidth=0.6,
            )
        axis = heading + mount
        axes.annotate(
            "",
            xy=(px + 0.5 * math.cos(axis), py + 0.5 * math.sin(axis)),
            xytext=(px, py),
            arrowprops={"arrowstyle": "->", "color": colour},
        )
    axes.legend(loc="upper right", fontsize=7)
    return _save(figure, path)


def draw_readings(run: SimulationRun, path: str | Path) -> Path:
    """Draw every usable reading of a run as a point over the map, one colour a robot.

    Points are placed with the robots' believed poses (odometry and compass), as a robot
    would map them; the centroid's true path is drawn too.

    Returns
    -------
    Path
        The PNG written.
    """
    scenario = run.scenario
    figure, axes = _axes_for(scenario, title=f"{scenario.name}: readings of {run.robots} robots")
    pose = np.asarray(run.believed_pose)  # (C, S, N, 3)
    bearing = pose[..., 2:3] + np.asarray(run.angles_rad)  # (C, S, N, K)
    keep = np.asarray(run.valid) & ~np.asarray(run.occluded)
    ranges = np.where(keep, run.ranges_m, 0.0)
    x = pose[..., 0:1] + ranges * np.cos(bearing)
    y = pose[..., 1:2] + ranges * np.sin(bearing)
    for robot in range(run.robots):
        mask = keep[:, :, robot, :]
        axes.scatter(
            x[:, :, robot, :][mask],
            y[:, :, robot, :][mask],
            s=0.6,
            color=_ROBOT_COLOURS[robot % len(_ROBOT_COLOURS)],
            label=f"robot {robot}",
            linewidths=0,
        )
    centroid = np.asarray(run.centroid_m)
    axes.plot(centroid[:, 0], centroid[:, 1], color="0.3", linewidth=0.8, label="centroid")
    turning = np.asarray(run.mode) == 2
    axes.plot(
        centroid[turning, 0],
        centroid[turning, 1],
        "o",
        color="black",
        markersize=3,
        label="360° scans",
    )
    axes.legend(loc="upper right", fontsize=7, markerscale=4)
    return _save(figure, path)


def draw_scan_map(
    points: NDArray[np.float64],
    route_m: NDArray[np.float64],
    topomap: TopologicalMap,
    path: str | Path,
    *,
    title: str,
    dpi: int = 110,
) -> Path:
    """Draw a map made of range readings, the path driven and the topological map over it.

    For real logs, where there is no floor plan: the end-points are the map.

    Parameters
    ----------
    points : ndarray, shape (N, 2), metres
        The scans' end-points, in the log's frame.
    route_m : ndarray, shape (T, 2), metres
        The robot's positions at the steps, same frame.
    topomap : TopologicalMap
        Drawn as in :func:`draw_topomap`.
    path : str or Path
        Image file to write (its suffix chooses the format).
    title : str
        The figure's title.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    route = np.asarray(route_m, dtype=np.float64).reshape(-1, 2)
    # the view: where nearly all end-points are (a few stray readings lie far out)
    cloud = np.concatenate([points, route, np.zeros((0 if len(points) else 1, 2))])
    low = np.percentile(cloud, 0.2, axis=0) - 1.0
    high = np.percentile(cloud, 99.8, axis=0) + 1.0
    span = high - low
    width = 9.0
    height = float(np.clip(width * span[1] / max(span[0], 1e-9), 3.0, 12.0)) + 0.8
    figure = Figure(figsize=(width, height))
    axes = figure.add_subplot()
    axes.scatter(points[:, 0], points[:, 1], s=0.15, color="0.55", linewidths=0, rasterized=True)
    axes.plot(route[:, 0], route[:, 1], color="0.2", linewidth=0.4, alpha=0.5, label="path")
    draw_topomap(axes, topomap, glyph_m=0.6)
    axes.set_title(title, fontsize=9)
    axes.set_xlabel("x (m, log frame)")
    axes.set_ylabel("y (m, log frame)")
    axes.set_xlim(low[0], high[0])
    axes.set_ylim(low[1], high[1])
    axes.set_aspect("equal")
    axes.legend(loc="upper left", fontsize=6, framealpha=0.8)
    axes.tick_params(labelsize=7)
    path = Path(path)
    figure.savefig(path, dpi=dpi, bbox_inches="tight")
    return path
