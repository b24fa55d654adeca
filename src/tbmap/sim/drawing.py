"""Pictures of scenarios and runs (matplotlib, no screen: figures are written to files)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from tbmap.sim.config import Scenario
from tbmap.sim.run import SimulationRun
from tbmap.sim.team import formation_offsets, mounting_offsets

__all__ = ["draw_readings", "draw_scenario", "format_pattern_grid"]

_ROBOT_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown")


def format_pattern_grid(scenario: Scenario) -> str:
    """Return the map as text with each free cell's pattern type letter (route cells marked).

    Examples
    --------
    >>> from tbmap.sim.grid import GridMap
    >>> print(format_pattern_grid(Scenario("s", GridMap.from_text("####\\n#..#\\n####"),
    ...                                    [(1, 1), (1, 2)])))
    ####
    #dd#
    ####
    """
    grid = scenario.grid
    on_route = set(scenario.route)
    lines = []
    for row in range(grid.shape[0]):
        chars = []
        for col in range(grid.shape[1]):
            if not grid.is_free(row, col):
                chars.append("#")
                continue
            name = grid.pattern(row, col)
            letter = name[0] if name else "?"
            chars.append(letter.lower() if (row, col) in on_route else letter)
        lines.append("".join(chars))
    return "\n".join(lines)


def _axes_for(scenario: Scenario, *, title: str) -> tuple[Figure, Any]:
    width_m, height_m = scenario.grid.size_m
    scale = 7.5 / max(width_m, height_m)
    figure = Figure(figsize=(max(3.0, width_m * scale + 0.6), max(3.0, height_m * scale + 0.8)))
    axes = figure.add_subplot(1, 1, 1)
    grid = scenario.grid
    cell = grid.cell_m
    n_rows = grid.shape[0]
    for row in range(n_rows):
        for col in range(grid.shape[1]):
            if not grid.is_free(row, col):
                axes.add_patch(
                    Rectangle(
                        (col * cell, (n_rows - row - 1) * cell),
                        cell,
                        cell,
                        facecolor="0.82",
                        edgecolor="none",
                    )
                )
    for x0, y0, x1, y1 in np.asarray(grid.wall_segments()):
        axes.plot([x0, x1], [y0, y1], color="black", linewidth=1.4)
    axes.set_xlim(0.0, width_m)
    axes.set_ylim(0.0, height_m)
    axes.set_aspect("equal")
    axes.set_xlabel("x east (m)")
    axes.set_ylabel("y north (m)")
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


def _save(figure: Figure, path: str | Path) -> Path:
    path = Path(path)
    figure.tight_layout()
    figure.savefig(path, dpi=130)
    return path
