"""Replaying the shared logs through the pipeline with a virtual team."""

from __future__ import annotations

import csv
import json
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from tbmap.cli import main
from tbmap.errors import ScanError
from tbmap.io import IrParams, read_carmen, read_rosbag, write_rosbag
from tbmap.io.replay import ReplayConfig, ReplayResult, estimate_building_axis, replay
from tbmap.scan import Scan

# The first 200 scans of the Intel log: one lap of its ring corridor (about 11 minutes).
INTEL_LAP = 200


@pytest.fixture(scope="module")
def intel_scans(intel_log: Path) -> tuple[Scan, ...]:
    return read_carmen(intel_log).scans


@pytest.fixture(scope="module")
def intel_lap(intel_scans: tuple[Scan, ...]) -> ReplayResult:
    return replay(intel_scans[:INTEL_LAP], config=ReplayConfig(sensor="laser", n_robots=2))


def wall_direction_offset(scans: tuple[Scan, ...]) -> float:
    """An estimate independent of perception: directions between neighbouring end-points.

    Consecutive beams hitting one wall within 4 m give short chords along it; their
    direction modulo 90 degrees, averaged on the 90-degree circle, is the building's axis.
    """
    angles = []
    for scan in scans[::3]:
        ranges = scan.ranges_m[scan.valid]
        chords = np.diff(scan.endpoints(), axis=0)
        keep = (np.hypot(*chords.T) < 0.1) & (ranges[1:] < 4.0)
        angles.append(np.arctan2(chords[keep, 1], chords[keep, 0]))
    a = np.concatenate(angles)
    return math.atan2(float(np.sin(4 * a).sum()), float(np.cos(4 * a).sum())) / 4


def test_building_axis_agrees_with_an_independent_estimate(
    intel_scans: tuple[Scan, ...], freiburg_log: Path
) -> None:
    freiburg = read_carmen(freiburg_log, max_scans=1500).scans
    for scans in (intel_scans, freiburg):
        offset = estimate_building_axis(scans)
        assert -math.pi / 4 <= offset < math.pi / 4
        assert abs(math.degrees(offset - wall_direction_offset(scans))) < 1.5
    # the two buildings lean opposite ways in their logs' frames (about +3 and -4 degrees)
    assert estimate_building_axis(intel_scans) > 0.0 > estimate_building_axis(freiburg)


# Corridors checked by eye on data/carmen/intel-corrected.png: the lab is a ring corridor
# around a central block (curved inner walls on the left and right). Drawing the log's own
# end-points with metre axes gives the same picture, in the same orientation (the
# diagonal outer wall at the top right, the ring's straight runs at the places below),
# which locates the four runs in the log frame. With the building's axes, the top and
# bottom runs are east-west corridors, the left and right ones north-south corridors.
INTEL_CORRIDORS = {
    "top run, y = 0": ((-4.0, 4.0), (-1.0, 1.5), "O:EW"),
    "right run, x = 13": ((11.5, 14.5), (-15.0, -6.0), "O:NS"),
    "bottom run, y = -19": ((-2.0, 8.0), (-20.5, -17.5), "O:EW"),
    "left run, x = -6.5": ((-8.0, -5.0), (-14.0, -4.0), "O:NS"),
}
PERPENDICULAR = {"O:EW": "O:NS", "O:NS": "O:EW"}


@pytest.mark.parametrize("run", sorted(INTEL_CORRIDORS))
def test_intel_corridors_are_labelled_as_seen_on_its_map(intel_lap: ReplayResult, run: str) -> None:
    (x0, x1), (y0, y1), expected = INTEL_CORRIDORS[run]
    inside = [s for s in intel_lap.steps if x0 <= s.pose.x_m <= x1 and y0 <= s.pose.y_m <= y1]
    assert len(inside) >= 10, f"the lap passes through the {run}"
    counts = Counter(s.two_step for s in inside)
    decided = Counter({k: v for k, v in counts.items() if k is not None})
    # the corridor is the estimate most often made there, on at least half of the steps
    assert decided.most_common(1)[0][0] == expected, counts
    assert counts[expected] >= 0.5 * len(inside), counts
    # and the corridor across it (a wrong building axis or side) almost never
    assert counts[PERPENDICULAR[expected]] <= 0.1 * len(inside), counts
    # a wall on each side: each robot's own half sees one of the two walls
    sides = {"O:EW": {"W_N", "W_S"}, "O:NS": {"W_E", "W_W"}}[expected]
    both = [s for s in inside if s.two_step == expected]
    assert all(sides <= set(s.labels[0]) | set(s.labels[1]) for s in both)


def test_lap_makes_a_topological_map_of_corridor_places(intel_lap: ReplayResult) -> None:
    topo = intel_lap.topomap
    assert topo.graph.number_of_nodes() >= 4
    patterns = {topo.graph.nodes[n]["pattern"] for n in topo.graph.nodes}
    assert {"O:EW", "O:NS"} <= patterns
    shares = intel_lap.shares()
    assert math.isclose(sum(shares.values()), 1.0)
    assert shares["O:EW"] + shares["O:NS"] > 0.25
    summary = intel_lap.summary()
    assert summary["scans"] == INTEL_LAP
    assert summary["steps"] == len(intel_lap.steps)
    assert math.isclose(summary["axis_offset_deg"], math.degrees(intel_lap.axis_offset_rad))


def test_steps_follow_log_time(intel_scans: tuple[Scan, ...]) -> None:
    scans = intel_scans[:40]
    dense = replay(scans, config=ReplayConfig(step_s=1.0, axis_offset_rad=0.0))
    sparse = replay(scans, config=ReplayConfig(step_s=10.0, axis_offset_rad=0.0))
    times = np.array([s.time_s for s in sparse.steps])
    assert np.all(np.diff(times) >= 10.0)
    assert len(sparse.steps) < len(dense.steps) <= len(scans)
    assert dense.steps[0].scan_index == 0


def test_a_bag_replays_like_the_log_it_came_from(
    tmp_path: Path, intel_scans: tuple[Scan, ...]
) -> None:
    scans = intel_scans[:60]
    write_rosbag(tmp_path / "bag", scans, storage="mcap")
    bag = read_rosbag(tmp_path / "bag").scans
    config = ReplayConfig(axis_offset_rad=0.04)
    a, b = replay(scans, config=config), replay(bag, config=config)
    assert [s.two_step for s in a.steps] == [s.two_step for s in b.steps]
    assert [s.labels for s in a.steps] == [s.labels for s in b.steps]


def test_ir_team_replays_with_seeded_noise(intel_scans: tuple[Scan, ...]) -> None:
    scans = intel_scans[:50]
    config = ReplayConfig(sensor="ir5", ir=IrParams(noise=True), seed=3, axis_offset_rad=0.0)
    first, again = replay(scans, config=config), replay(scans, config=config)
    assert [s.labels for s in first.steps] == [s.labels for s in again.steps]
    assert [s.quality for s in first.steps] == [s.quality for s in again.steps]
    three = replay(scans, config=ReplayConfig(sensor="ir5", n_robots=3, axis_offset_rad=0.0))
    assert {len(s.labels) for s in three.steps} == {3}


def test_config_is_checked() -> None:
    with pytest.raises(ScanError, match="n_robots"):
        ReplayConfig(n_robots=0)
    with pytest.raises(ScanError, match="step_s"):
        ReplayConfig(step_s=0.0)
    with pytest.raises(ScanError, match="sensor"):
        ReplayConfig(sensor="sonar")  # type: ignore[arg-type]
    with pytest.raises(ScanError, match="no scans"):
        replay([])


def test_out_of_order_stamps_are_replayed_in_time_order(intel_scans: tuple[Scan, ...]) -> None:
    scans = list(intel_scans[:12])
    scans[3], scans[4] = scans[4], scans[3]
    result = replay(scans, config=ReplayConfig(axis_offset_rad=0.0))
    assert result.out_of_order == 1
    times = [s.time_s for s in result.steps]
    assert times == sorted(times)


def test_replay_command_writes_steps_summary_and_map(
    tmp_path: Path, intel_log: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    args = ["replay", str(intel_log), "--sensor", "laser", "--robots", "2", "--out", str(out)]
    assert main([*args, "--max-scans", "60"]) == 0
    printed = capsys.readouterr()
    assert "60 scans" in printed.out
    assert "scan" in printed.err  # the progress bar
    with (out / "steps.csv").open(encoding="utf-8") as stream:
        rows = list(csv.DictReader(stream))
    assert rows
    assert {"time_s", "x_m", "y_m", "heading_rad", "labels_r0", "labels_r1"} <= set(rows[0])
    assert {"joint", "two_step", "types", "two_step_conflict"} <= set(rows[0])
    first = read_carmen(intel_log, max_scans=1).scans[0]
    assert float(rows[0]["x_m"]) == pytest.approx(first.pose.x_m, abs=1e-4)  # the log's frame
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["scans"] == 60
    assert summary["steps"] == len(rows)
    assert summary["format"] == "carmen"
    assert "axis_offset_rad" in summary
    assert math.isclose(sum(summary["share_two_step"].values()), 1.0)
    assert (out / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "map.graphml").exists()
    assert json.loads((out / "map.json").read_text(encoding="utf-8"))["nodes"] is not None


def test_replay_command_reads_bags_and_reports_mistakes(
    tmp_path: Path, intel_log: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_rosbag(tmp_path / "bag", read_carmen(intel_log, max_scans=20).scans)
    out = tmp_path / "out"
    assert main(["-q", "replay", str(tmp_path / "bag"), "--out", str(out)]) == 0
    assert json.loads((out / "summary.json").read_text(encoding="utf-8"))["format"] == "rosbag"
    capsys.readouterr()
    assert main(["replay", str(intel_log), "--out", str(out), "--start-s", "1e9"]) == 2
    assert "no scan in the chosen slice" in capsys.readouterr().err
    assert main(["replay", str(tmp_path / "missing.log"), "--out", str(out)]) == 2
    assert main(["replay", str(intel_log), "--out", str(out), "--robots", "0"]) == 2
    assert main(["replay", str(intel_log), "--out", str(out), "--window-s", "0"]) == 2
    ir = ["-q", "replay", str(intel_log), "--out", str(out), "--sensor", "ir5"]
    assert main([*ir, "--window-s", "12", "--ir-noise", "--max-scans", "30"]) == 0
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert (summary["config"]["sensor"], summary["scans"]) == ("ir5", 30)


def test_broadcast_over_the_radio_gives_the_conjunctive_result(
    intel_scans: tuple[Scan, ...],
) -> None:
    scans = intel_scans[:25]
    direct = replay(scans, config=ReplayConfig(axis_offset_rad=0.05, fusion="conjunctive"))
    radio = replay(scans, config=ReplayConfig(axis_offset_rad=0.05, fusion="broadcast"))
    assert [s.joint for s in radio.steps] == [s.joint for s in direct.steps]
    assert [s.two_step for s in radio.steps] == [s.two_step for s in direct.steps]
    assert np.allclose(
        [s.two_step_conflict for s in radio.steps], [s.two_step_conflict for s in direct.steps]
    )
    assert all(s.bytes_sent > 0 for s in radio.steps)
    assert all(s.bytes_sent == 0 for s in direct.steps)
    assert radio.summary()["bytes_per_step"] > 0
    with pytest.raises(ScanError, match="fusion"):
        ReplayConfig(fusion="zigbee")  # type: ignore[arg-type]
