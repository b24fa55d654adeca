"""The CARMEN reader: field counts, max-range readings, malformed lines, gzip or plain."""

from __future__ import annotations

import dataclasses
import gzip
import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tbmap.errors import ScanError
from tbmap.io import carmen_beam_angles, parse_carmen, read_carmen
from tbmap.io.carmen import MAX_REPORTED_LINES, open_text


def flaser(ranges: list[float], pose: tuple[float, float, float], time_s: float) -> str:
    x, y, theta = pose
    values = " ".join(str(r) for r in ranges)
    return f"FLASER {len(ranges)} {values} {x} {y} {theta} {x} {y} {theta} {time_s} host {time_s}"


FIXTURE = "\n".join(
    [
        "# message formats defined: PARAM SYNC ODOM FLASER",
        "PARAM robot_frontlaser_offset 0.0 nohost 0",
        "ODOM 0.5 0.25 0.1 0.3 0.0 0.0 9.5 host 9.5",
        flaser([1.0, 2.0, 81.83, 3.0], (0.5, 0.25, 0.1), 10.0),
        "",
        "NEFF 15",
        flaser([1.5, 0.0, 2.5, 100.0], (0.75, 0.25, 0.2), 10.5),
        "ODOM 0.75 0.25 0.2 0.3 0.0 0.0 10.4 host 10.4",
    ]
)


def test_fixture_scans_fields_and_counts() -> None:
    log = parse_carmen(FIXTURE)
    report = log.report
    assert report.lines == 8
    assert (report.scans, report.odometry) == (2, 2)
    assert report.skipped == {"#": 1, "PARAM": 1, "": 1, "NEFF": 1}
    assert report.readings == 8
    assert report.max_range_readings == 2  # 81.83 and 100.0
    assert report.invalid_readings == 1  # the zero range
    assert report.ok
    first, second = log.scans
    assert first.time_s == 10.0
    assert (first.pose.x_m, first.pose.y_m, first.pose.heading_rad) == (0.5, 0.25, 0.1)
    assert first.valid.tolist() == [True, True, False, True]
    assert first.ranges_m.tolist() == [1.0, 2.0, math.inf, 3.0]
    assert second.valid.tolist() == [True, False, True, False]
    assert_allclose(np.degrees(first.angles_rad), [-90.0, -45.0, 0.0, 45.0])
    assert log.odometry[0].pose.x_m == 0.5
    assert log.odometry[1].time_s == 10.4


def test_beam_formula_matches_readme_for_both_logs() -> None:
    # intel: 180 beams, 1 degree, -90 to +89; freiburg: 360 beams, 0.5 degree, -90 to +89.5
    assert_allclose(np.degrees(carmen_beam_angles(180))[[0, 1, -1]], [-90.0, -89.0, 89.0])
    assert_allclose(np.degrees(carmen_beam_angles(360))[[0, 1, -1]], [-90.0, -89.5, 89.5])
    with pytest.raises(ScanError, match="positive"):
        carmen_beam_angles(0)


def test_max_range_threshold_is_a_parameter() -> None:
    log = parse_carmen(FIXTURE, max_range_m=2.5)
    assert log.scans[0].valid.tolist() == [True, True, False, False]
    # 2.5 itself is at the maximum: no return
    assert log.scans[1].valid.tolist() == [True, False, False, False]
    with pytest.raises(ScanError, match="max_range_m"):
        parse_carmen(FIXTURE, max_range_m=-1.0)
    with pytest.raises(ScanError, match="min_range_m"):
        parse_carmen(FIXTURE, min_range_m=5.0, max_range_m=2.0)


def test_odometry_pose_triple_can_be_chosen() -> None:
    line = "FLASER 2 1.0 1.0 1.0 2.0 0.5 7.0 8.0 0.25 3.0 host 3.0"
    assert parse_carmen(line).scans[0].pose.x_m == 1.0
    pose = parse_carmen(line, pose="odometry").scans[0].pose
    assert (pose.x_m, pose.y_m, pose.heading_rad) == (7.0, 8.0, 0.25)


MALFORMED = [
    ("FLASER 4 1.0 2.0 3.0 0 0 0 0 0 0 1.0 host 1.0", "fields for 4 beams"),
    ("FLASER four 1 2 3 4 0 0 0 0 0 0 1.0 host 1.0", "beam count 'four'"),
    ("FLASER -2 1 2 0 0 0 0 0 0 1.0 host 1.0", "not positive"),
    ("FLASER 2 1.0 x 0 0 0 0 0 0 1.0 host 1.0", "range"),
    ("FLASER 2 1.0 1.0 0 nan 0 0 0 0 1.0 host 1.0", "not finite"),
    ("FLASER 2 1.0 1.0 0 0 0 0 0 0 nan host 1.0", "timestamp"),
    ("FLASER", "no beam count"),
    ("ODOM 1 2 3", "fields"),
    ("ODOM 1 2 x 0 0 0 1.0 host 1.0", "odometry"),
    ("FLASER 2 1.0 1.0 0 0 0 0 0 0 1.0 host 1.0 extra words", "fields for 2 beams"),
]


@pytest.mark.parametrize(("line", "reason"), MALFORMED)
def test_malformed_lines_are_skipped_and_reported_with_line_number(line: str, reason: str) -> None:
    good = flaser([1.0, 2.0], (0.0, 0.0, 0.0), 1.0)
    log = parse_carmen([good, "# comment", line, good])
    assert log.report.scans == 2
    assert log.report.n_malformed == 1
    bad = log.report.malformed[0]
    assert bad.line_number == 3
    assert reason in bad.reason
    assert str(bad).startswith("line 3: ")
    assert "line 3" in log.report.summary()


@pytest.mark.parametrize(("line", "reason"), MALFORMED)
def test_strict_mode_raises_scan_error_naming_the_line(line: str, reason: str) -> None:
    good = flaser([1.0, 2.0], (0.0, 0.0, 0.0), 1.0)
    with pytest.raises(ScanError, match=rf"<lines>: line 2: .*{reason}"):
        parse_carmen([good, line], strict=True)


def test_report_keeps_the_first_malformed_lines_and_counts_all() -> None:
    lines = ["ODOM broken"] * (MAX_REPORTED_LINES + 5)
    report = parse_carmen(lines).report
    assert report.n_malformed == MAX_REPORTED_LINES + 5
    assert len(report.malformed) == MAX_REPORTED_LINES
    assert report.malformed[-1].line_number == MAX_REPORTED_LINES
    assert not report.ok


def test_reader_is_warning_free_on_malformed_input(recwarn: pytest.WarningsRecorder) -> None:
    parse_carmen(["FLASER 2 a b", "ODOM x"])
    assert len(recwarn) == 0


def test_gzip_and_plain_files_give_the_same_scans(tmp_path: Path) -> None:
    plain = tmp_path / "log.txt"
    plain.write_text(FIXTURE, encoding="utf-8")
    # compression is recognised by magic bytes, not by the name
    packed = tmp_path / "log.txt.noext"
    packed.write_bytes(gzip.compress(FIXTURE.encode()))
    a = read_carmen(plain)
    b = read_carmen(packed)
    assert a.report.source == str(plain)
    assert dataclasses.replace(a.report, source="") == dataclasses.replace(b.report, source="")
    for left, right in zip(a.scans, b.scans, strict=True):
        assert left.time_s == right.time_s
        assert left.pose == right.pose
        assert left.ranges_m.tolist() == right.ranges_m.tolist()
    with open_text(packed) as stream:
        assert stream.readline().startswith("# message formats")


def test_unreadable_files_raise_scan_error(tmp_path: Path) -> None:
    empty = tmp_path / "empty.log"
    empty.write_text("# nothing\nPARAM a b\n", encoding="utf-8")
    with pytest.raises(ScanError, match="no FLASER line in 2 lines"):
        read_carmen(empty)
    truncated = tmp_path / "cut.log.gz"
    truncated.write_bytes(gzip.compress(FIXTURE.encode())[:40])
    with pytest.raises(ScanError, match="gzip"):
        read_carmen(truncated)
    binary = tmp_path / "binary.log"
    binary.write_bytes(b"\xff\xfe\x00garbage\nFLASER 1 \xff 0 0 0 0 0 0 1 h 1\n")
    with pytest.raises(ScanError, match="no FLASER line"):
        read_carmen(binary)
    with pytest.raises(FileNotFoundError):
        read_carmen(tmp_path / "missing.log")


def test_max_scans_stops_early() -> None:
    log = parse_carmen(FIXTURE, max_scans=1)
    assert log.report.scans == 1
    with pytest.raises(ScanError, match="max_scans"):
        parse_carmen(FIXTURE, max_scans=-1)


def test_scans_are_immutable() -> None:
    scan = parse_carmen(FIXTURE).scans[0]
    with pytest.raises(ValueError, match="read-only"):
        scan.ranges_m[0] = 5.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        scan.time_s = 3.0  # type: ignore[misc]


def test_first_lines_of_the_intel_log(intel_log: Path) -> None:
    with open_text(intel_log) as stream:
        head = list(itertools.islice(stream, 400))
    # count the raw FLASER fields by hand: "FLASER n" + n ranges + 6 pose + 3 stamps
    raw = [line.split() for line in head if line.startswith("FLASER")]
    assert raw
    assert all(len(words) == 2 + int(words[1]) + 9 for words in raw)
    log = parse_carmen(head, strict=True)
    assert log.report.scans == len(raw)
    assert log.report.odometry == sum(line.startswith("ODOM") for line in head)
    assert log.report.skipped["#"] == 2
    first = log.scans[0]
    assert first.angles_rad.size == 180
    assert first.ranges_m[0] == 1.09  # the first range of the first FLASER line
    assert_allclose(
        [first.pose.x_m, first.pose.y_m, first.pose.heading_rad],
        [0.600266, -0.0320327, -0.354665],
    )
    assert first.time_s == 32.9068
    # every reading at the sensor's maximum (81.83 m here) is no return, none other
    no_return = sum(int(float(w) >= 80.0) for words in raw for w in words[2 : 2 + int(words[1])])
    assert log.report.max_range_readings == no_return
    assert sum(int((~s.valid).sum()) for s in log.scans) == no_return


def test_first_lines_of_the_freiburg_log(freiburg_log: Path) -> None:
    with open_text(freiburg_log) as stream:
        head = list(itertools.islice(stream, 600))
    log = parse_carmen(head, strict=True)
    assert log.report.scans > 0
    assert log.report.skipped["PARAM"] > 100  # the log starts with the robot's parameters
    first = log.scans[0]
    assert first.angles_rad.size == 360
    assert_allclose(np.degrees(first.angles_rad[1] - first.angles_rad[0]), 0.5)
    assert first.time_s == 0.227623
    assert log.report.max_range_readings == sum(int((~s.valid).sum()) for s in log.scans)


def test_whole_intel_log_counts_match_its_readme(intel_log: Path) -> None:
    log = read_carmen(intel_log, strict=True)
    assert log.report.scans == 910  # data/README.md
    assert {s.angles_rad.size for s in log.scans} == {180}
    assert log.report.ok
    assert log.report.max_range_readings > 0


def test_older_logs_without_hostname_are_read() -> None:
    log = parse_carmen(["FLASER 2 1.0 2.0 0 0 0 0 0 0 4.5", "ODOM 1 2 0 0 0 0 4.4"], strict=True)
    assert log.scans[0].time_s == 4.5
    assert log.odometry[0].time_s == 4.4
