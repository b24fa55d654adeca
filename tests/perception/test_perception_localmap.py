"""The local map: window of SPEC section 4, compass frame, usable readings only."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tbmap.errors import PerceptionError
from tbmap.perception import LocalMapParams, build_local_map, extract
from tbmap.perception.synthetic import cell_walls, ray_cast
from tbmap.scan import Pose, Scan

RATE_HZ = 25.0
TURN_RAD_S = math.radians(45.0)
RAYS = np.radians([-90.0, -45.0, 0.0, 45.0, 90.0])


def _scan(t: float, x: float, y: float, heading: float, *, pattern: str = "O:NS") -> Scan:
    bearings = heading + RAYS
    ranges = ray_cast((x, y), bearings, cell_walls(pattern))
    valid = (ranges >= 0.2) & (ranges <= 1.5)
    return Scan(t, Pose(x, y, heading), RAYS, np.where(valid, ranges, 0.0), valid)


def _turn(t0: float, seconds: float, pattern: str = "O:NS") -> list[Scan]:
    # from heading north, counter-clockwise
    steps = round(seconds * RATE_HZ)
    return [
        _scan(t0 + k / RATE_HZ, 0.0, 0.0, math.pi / 2 + TURN_RAD_S * k / RATE_HZ, pattern=pattern)
        for k in range(steps)
    ]


def _drive(t0: float, seconds: float, y0: float, speed: float = 0.15) -> list[Scan]:
    steps = round(seconds * RATE_HZ)
    return [
        _scan(t0 + k / RATE_HZ, 0.0, y0 + speed * k / RATE_HZ, math.pi / 2) for k in range(steps)
    ]


def test_turning_in_place_keeps_the_last_full_turn() -> None:
    scans = _turn(0.0, 12.0)
    local = build_local_map(scans)
    assert local.time_s == pytest.approx(scans[-1].time_s)
    assert local.time_s - local.start_s == pytest.approx(8.0, abs=0.05)  # 360 deg at 45 deg/s
    assert local.n_scans == 201


def test_driving_straight_keeps_the_last_near_m_of_the_path() -> None:
    scans = _drive(0.0, 10.0, y0=-0.5)
    local = build_local_map(scans)
    # near_m 1.05 m at 0.15 m/s
    assert LocalMapParams().near_m == pytest.approx(1.05)
    assert local.time_s - local.start_s == pytest.approx(7.0, abs=0.05)


def test_driving_straight_keeps_at_least_two_seconds_of_motion() -> None:
    scans = _drive(0.0, 6.0, y0=-0.5)
    local = build_local_map(scans, params=LocalMapParams(near_m=0.1))
    assert local.time_s - local.start_s == pytest.approx(2.0, abs=0.05)


def test_a_turn_is_kept_while_the_robot_is_near_where_it_turned() -> None:
    turn = _turn(0.0, 8.04)
    after = _drive(8.04, 6.0, y0=0.0)  # 0.9 m from the turn
    local = build_local_map(turn + after)
    assert local.start_s == pytest.approx(0.0, abs=0.05)
    later = _drive(8.04, 9.0, y0=0.0)  # 1.35 m: only the last 1.05 m is kept
    assert build_local_map(turn + later).start_s == pytest.approx(later[-1].time_s - 7.0, abs=0.05)
    short = LocalMapParams(near_m=0.1)
    early = build_local_map(turn + _drive(8.04, 3.0, y0=0.0), params=short)
    assert early.start_s == pytest.approx(8.04 + 3.0 - 0.04 - 2.0, abs=0.05)


def test_points_are_in_the_current_compass_frame() -> None:
    # after driving 0.3 m north the corridor walls are still at x = +-0.75, robot at 0
    scans = _drive(0.0, 2.0, y0=-0.3)
    local = build_local_map(scans)
    assert_allclose(np.abs(local.points_m[:, 0]), 0.75, atol=1e-9)
    last = scans[-1].pose
    assert local.pose == last
    ahead = local.points_m[:, 1]
    assert ahead.min() >= -1.5 - 0.3 - 1e-9


def test_local_map_of_a_turn_extracts_the_pattern() -> None:
    local = build_local_map(_turn(0.0, 8.2, pattern="T:ESW"))
    assert extract(local.points_m).labels == {"W_N", "C_SE", "C_SW"}


def test_occluded_and_invalid_readings_are_left_out() -> None:
    scan = Scan(
        0.0,
        Pose(1.0, 1.0, 0.0),
        [0.0, 0.5, 1.0],
        [1.0, 1.0, 1.0],
        valid=[True, False, True],
        occluded=[False, False, True],
    )
    local = build_local_map([scan])
    assert_allclose(local.points_m, [[1.0, 0.0]])


def test_at_s_and_robot_select_the_scans() -> None:
    mine = _drive(0.0, 4.0, y0=0.0)
    theirs = [Scan(s.time_s, s.pose, s.angles_rad, s.ranges_m, s.valid, robot=1) for s in mine[:10]]
    local = build_local_map(mine + theirs, robot=0, at_s=1.0)
    assert local.time_s == pytest.approx(1.0)
    assert local.robot == 0
    with pytest.raises(PerceptionError, match="several robots"):
        build_local_map(mine + theirs)
    with pytest.raises(PerceptionError, match="no scans"):
        build_local_map(mine, at_s=-1.0)
    with pytest.raises(PerceptionError, match="no scans"):
        build_local_map([])


def test_axis_offset_rotates_the_points() -> None:
    scans = _drive(0.0, 1.0, y0=0.0)
    plain = build_local_map(scans).points_m
    rotated = build_local_map(scans, axis_offset_rad=math.pi / 2).points_m
    assert_allclose(rotated, np.column_stack([plain[:, 1], -plain[:, 0]]), atol=1e-12)


def test_stationary_robot_window_is_capped() -> None:
    scans = [_scan(k / RATE_HZ, 0.0, 0.0, 0.0) for k in range(round(30 * RATE_HZ))]
    local = build_local_map(scans, params=LocalMapParams(max_window_s=5.0))
    assert local.time_s - local.start_s == pytest.approx(5.0, abs=0.05)


def test_local_map_is_read_only() -> None:
    local = build_local_map(_drive(0.0, 1.0, y0=0.0))
    with pytest.raises(ValueError, match="read-only"):
        local.points_m[0, 0] = 1.0


def test_bad_window_parameters_are_rejected() -> None:
    with pytest.raises(PerceptionError, match="motion_window_s"):
        LocalMapParams(motion_window_s=0.0)
