"""Draw a replayed log: the map its scans make, the path, and the topological map over it.

Kept apart from :mod:`tbmap.io.replay` so that replaying never needs a plotting backend;
it draws on a bare :class:`matplotlib.figure.Figure` (no pyplot, no screen).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from tbmap.io.replay import ReplayResult

__all__ = ["TYPE_COLOURS", "draw_replay"]

#: One colour per pattern type.
TYPE_COLOURS = {
    "L": "tab:orange",
    "O": "tab:blue",
    "D": "tab:red",
    "T": "tab:green",
    "X": "tab:purple",
}


def draw_replay(
    result: ReplayResult,
    points: NDArray[np.float64],
    path: str | Path,
    *,
    title: str | None = None,
    dpi: int = 110,
) -> None:
    """Draw the scan map, the path and the topological map of a replay into ``path``.

    Parameters
    ----------
    result : ReplayResult
        The replay.
    points : ndarray, shape (N, 2), metres, log frame
        The scan map's end-points (see :func:`tbmap.io.replay.scan_map_points`).
    path : str or Path
        Image file to write (its suffix chooses the format, e.g. ``.png``).
    title : str, optional
        The figure's title (default: the log's name and the axis offset).
    dpi : int
        Resolution.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    route = np.array([(s.pose.x_m, s.pose.y_m) for s in result.steps]).reshape(-1, 2)
    # the view: where nearly all end-points are (a few stray readings lie far out)
    cloud = np.concatenate([points, route]) if len(points) else np.concatenate([route, [[0, 0]]])
    low = np.percentile(cloud, 0.2, axis=0) - 1.0
    high = np.percentile(cloud, 99.8, axis=0) + 1.0
    span = high - low
    width = 9.0
    height = float(np.clip(width * span[1] / max(span[0], 1e-9), 3.0, 12.0)) + 0.8
    figure = Figure(figsize=(width, height))
    axes = figure.add_subplot()
    axes.scatter(points[:, 0], points[:, 1], s=0.15, color="0.55", linewidths=0, rasterized=True)
    axes.plot(route[:, 0], route[:, 1], color="0.2", linewidth=0.4, alpha=0.5, label="path")
    graph = result.topomap.graph
    for a, b, data in graph.edges(data=True):
        xa, ya = graph.nodes[a]["x_m"], graph.nodes[a]["y_m"]
        xb, yb = graph.nodes[b]["x_m"], graph.nodes[b]["y_m"]
        width_pt = 0.6 + 0.4 * min(int(data.get("traversals", 1)), 5)
        axes.plot([xa, xb], [ya, yb], color="black", linewidth=width_pt, alpha=0.6, zorder=3)
    for kind, colour in TYPE_COLOURS.items():
        nodes = [n for n in graph.nodes if graph.nodes[n]["type"] == kind]
        if not nodes:
            continue
        xs = [graph.nodes[n]["x_m"] for n in nodes]
        ys = [graph.nodes[n]["y_m"] for n in nodes]
        sizes = [18.0 + 6.0 * min(int(graph.nodes[n]["visits"]), 8) for n in nodes]
        axes.scatter(
            xs,
            ys,
            s=sizes,
            color=colour,
            edgecolors="black",
            linewidths=0.5,
            zorder=4,
            label=f"{kind} places",
        )
        for n, x, y in zip(nodes, xs, ys, strict=True):
            axes.annotate(
                graph.nodes[n]["pattern"],
                (x, y),
                xytext=(3, 3),
                textcoords="offset points",
                fontsize=5,
                zorder=5,
            )
    offset_deg = np.degrees(result.axis_offset_rad)
    axes.set_title(
        title
        or f"{Path(result.source).name or 'replay'}: {graph.number_of_nodes()} places, "
        f"building axis {offset_deg:+.1f} deg",
        fontsize=9,
    )
    axes.set_xlabel("x (m, log frame)")
    axes.set_ylabel("y (m, log frame)")
    axes.set_xlim(low[0], high[0])
    axes.set_ylim(low[1], high[1])
    axes.set_aspect("equal")
    axes.legend(loc="upper left", fontsize=6, markerscale=0.8, framealpha=0.8)
    axes.tick_params(labelsize=7)
    figure.savefig(str(path), dpi=dpi, bbox_inches="tight")
