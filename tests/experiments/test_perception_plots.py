"""The perception picture: drawn from Scan objects, with segments, corners and labels."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from tbmap.errors import PerceptionError
from tbmap.experiments.perception_plots import draw_local_map, plot_extraction
from tbmap.perception import extract
from tbmap.perception.synthetic import SensorModel, cell_walls, ray_cast, synthetic_local_map
from tbmap.scan import Pose, Scan

RAYS = np.radians([-90.0, -45.0, 0.0, 45.0, 90.0])


def _turn_scans(pattern: str, *, robot: int = 0) -> list[Scan]:
    scans = []
    for k in range(205):  # 8.2 s at 25 Hz, 45 deg/s
        heading = math.radians(1.8) * k
        ranges = ray_cast((0.0, 0.0), heading + RAYS, cell_walls(pattern))
        valid = (ranges >= 0.2) & (ranges <= 1.5)
        scans.append(
            Scan(
                k / 25,
                Pose(2.0, 5.0, heading),
                RAYS,
                np.where(valid, ranges, 0.0),
                valid,
                robot=robot,
            )
        )
    return scans


def _gids(figure: Figure) -> list[str]:
    ax = figure.axes[0]
    return [artist.get_gid() for artist in [*ax.lines, *ax.collections] if artist.get_gid()]


def test_draw_local_map_saves_a_picture_with_segments_corners_and_labels(tmp_path: Path) -> None:
    out = tmp_path / "pics" / "robot0.png"
    local, extraction, figure = draw_local_map(_turn_scans("T:ESW"), path=out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert extraction.labels == {"W_N", "C_SE", "C_SW"}
    assert local.n_scans > 200
    gids = _gids(figure)
    assert gids.count("segment") == len(extraction.segments) == 5
    assert gids.count("concave") == 2
    assert gids.count("convex") == 0
    assert gids.count("robot") == 1
    texts = {text.get_text() for text in figure.axes[0].texts}
    assert {"W_N", "C_SE", "C_SW"} <= texts


def test_draw_local_map_marks_convex_corners(tmp_path: Path) -> None:
    _, extraction, figure = draw_local_map(_turn_scans("D:S"), path=tmp_path / "d.svg")
    assert (tmp_path / "d.svg").exists()
    assert _gids(figure).count("convex") == 2
    assert extraction.labels == {"V_NE", "V_NW"}


def test_draw_local_map_picks_robot_and_time() -> None:
    scans = _turn_scans("O:NS") + _turn_scans("O:NS", robot=1)
    local, _, _ = draw_local_map(scans, robot=1, at_s=4.0)
    assert local.robot == 1
    assert local.time_s == pytest.approx(4.0)
    with pytest.raises(PerceptionError, match="several robots"):
        draw_local_map(scans)


def test_plot_extraction_draws_empty_and_off_axis_results() -> None:
    figure = Figure()
    ax = figure.add_subplot()
    plot_extraction(np.zeros((0, 2)), extract([]), ax=ax)
    assert ax.get_title().startswith("no labels")
    diagonal = np.column_stack([np.linspace(-1, 1, 50), np.linspace(-0.4, 0.4, 50) + 0.5])
    ax2 = figure.add_subplot(2, 1, 2)
    plot_extraction(diagonal, extract(diagonal), ax=ax2)
    assert [line.get_gid() for line in ax2.lines].count("off-axis") == 1


def test_plot_extraction_of_a_noisy_map_runs() -> None:
    points = synthetic_local_map("X:NESW", sensor=SensorModel(), rng=4)
    ax = Figure().add_subplot()
    plot_extraction(points, extract(points), ax=ax, title="crossing")
    assert ax.get_title() == "crossing"
