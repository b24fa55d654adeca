"""Sensor emulation on laser scans, and the virtual team's complementary sectors."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tbmap.errors import ScanError
from tbmap.io import (
    IR_ANGLES_RAD,
    IrParams,
    emulate_ir5,
    emulate_laser,
    read_carmen,
    sector_bounds,
    virtual_team,
)
from tbmap.scan import Pose, Scan


def laser(n: int = 180, ranges: float | np.ndarray = 1.0, valid: np.ndarray | None = None) -> Scan:
    """A CARMEN-like scan: beam i at -90 + i * 180 / n degrees."""
    angles = np.radians(-90.0 + np.arange(n) * 180.0 / n)
    r = np.broadcast_to(np.asarray(ranges, dtype=float), (n,)).copy()
    v = np.ones(n, dtype=bool) if valid is None else valid
    return Scan(3.0, Pose(1.0, 2.0, 0.5), angles, np.where(v, r, np.inf), v)


def test_ir5_takes_the_beams_nearest_the_array_angles() -> None:
    # range = beam index / 100 + 0.3 so the reading tells which beam was taken
    scan = laser(360, 0.3 + np.arange(360) / 1000)
    ir = emulate_ir5(scan)
    assert_allclose(ir.angles_rad, IR_ANGLES_RAD)
    # -90 -> beam 0, -45 -> 90, 0 -> 180, 45 -> 270, +90 -> beam 359 (89.5 deg, the nearest)
    assert_allclose(ir.ranges_m, 0.3 + np.array([0, 90, 180, 270, 359]) / 1000)
    assert ir.time_s == scan.time_s
    assert ir.pose == scan.pose


def test_ir5_clips_to_the_infrared_range() -> None:
    ranges = np.full(180, 1.0)
    ranges[0] = 0.1  # -90 deg: too near
    ranges[45] = 1.6  # -45 deg: too far
    ranges[135] = 1.5  # +45 deg: the limit itself is valid
    valid = np.ones(180, dtype=bool)
    valid[90] = False  # 0 deg: the laser saw nothing
    ir = emulate_ir5(laser(180, ranges, valid))
    assert ir.valid.tolist() == [False, False, False, True, True]
    assert ir.ranges_m.tolist()[:3] == [math.inf] * 3
    wide = emulate_ir5(laser(180, ranges, valid), params=IrParams(min_range_m=0.05, max_range_m=2))
    assert wide.valid.tolist() == [True, True, False, True, True]


def test_ir5_noise_follows_the_model_and_is_seeded() -> None:
    scan = laser(180, 1.0)
    params = IrParams(noise=True, outlier_prob=0.0)
    readings = np.array(
        [emulate_ir5(scan, params=params, rng=seed).ranges_m for seed in range(400)]
    )
    # sigma = 0.01 + 0.02 * 1^2 = 0.03 m at one metre
    assert_allclose(readings.mean(), 1.0, atol=0.005)
    assert_allclose(readings.std(), 0.03, rtol=0.1)
    a = emulate_ir5(scan, params=params, rng=5).ranges_m
    b = emulate_ir5(scan, params=params, rng=np.random.default_rng(5)).ranges_m
    assert a.tolist() == b.tolist()
    # the noise-free emulation is the laser's reading itself
    assert emulate_ir5(scan).ranges_m.tolist() == [1.0] * 5


def test_ir5_outliers_are_uniform_in_the_valid_range() -> None:
    blind = laser(180, 1.0, np.zeros(180, dtype=bool))
    params = IrParams(noise=True, outlier_prob=1.0)
    ir = emulate_ir5(blind, params=params, rng=3)
    assert ir.valid.all()  # every outlier reports a range, even where the laser saw nothing
    assert ((ir.ranges_m >= 0.2) & (ir.ranges_m <= 1.5)).all()
    assert not emulate_ir5(blind, params=IrParams(noise=True, outlier_prob=0.0), rng=3).valid.any()


def test_ir5_rays_outside_the_laser_field_are_left_out() -> None:
    ir = emulate_ir5(laser(180), axis_rad=math.radians(90.0))  # rays at 0 .. 180 deg
    assert_allclose(np.degrees(ir.angles_rad), [0.0, 45.0, 90.0])


def test_sectors_are_complementary_and_cover_the_field() -> None:
    for n in (1, 2, 3, 5):
        sectors = sector_bounds(n)
        assert len(sectors) == n
        assert_allclose(sectors[0][1], math.pi / 2)  # robot 0 is the leftmost
        assert_allclose(sectors[-1][0], -math.pi / 2)
        for (low, _), (_, high) in itertools.pairwise(sectors):
            assert low == high  # no gap, no overlap
        assert_allclose([h - lo for lo, h in sectors], math.pi / n)
    with pytest.raises(ScanError, match="n_robots"):
        sector_bounds(0)
    with pytest.raises(ScanError, match="fov_rad"):
        sector_bounds(2, fov_rad=(1.0, -1.0))


@pytest.mark.parametrize(("n_beams", "n_robots"), [(180, 2), (360, 2), (180, 3), (360, 4)])
def test_laser_team_splits_every_beam_to_exactly_one_robot(n_beams: int, n_robots: int) -> None:
    scan = laser(n_beams, np.linspace(0.5, 5.0, n_beams))
    team = virtual_team(scan, n_robots=n_robots, sensor="laser")
    assert [s.robot for s in team] == list(range(n_robots))
    angles = np.concatenate([s.angles_rad for s in team[::-1]])
    assert angles.tolist() == scan.angles_rad.tolist()  # right to left, in order, no repeat
    assert np.concatenate([s.ranges_m for s in team[::-1]]).tolist() == scan.ranges_m.tolist()
    assert {s.angles_rad.size for s in team} == {n_beams // n_robots}
    left, right = team[0], team[-1]
    assert left.angles_rad.min() >= 0.0 or n_robots > 2
    assert right.angles_rad.max() < 0.0


def test_two_robot_team_watches_the_left_and_right_halves() -> None:
    scan = laser(180)
    left, right = virtual_team(scan, sensor="laser")
    assert math.degrees(left.angles_rad.min()) == pytest.approx(0.0)
    assert math.degrees(left.angles_rad.max()) == pytest.approx(89.0)
    assert math.degrees(right.angles_rad.min()) == pytest.approx(-90.0)
    assert math.degrees(right.angles_rad.max()) == pytest.approx(-1.0)
    # end-points of the two halves are the scan's, split by side of the heading
    points = scan.endpoints() - [1.0, 2.0]
    side = points @ [-math.sin(0.5), math.cos(0.5)]  # > 0: left of the heading
    left_points = left.endpoints() - [1.0, 2.0]
    assert len(left_points) + len(right.endpoints()) == len(points)
    assert (left_points @ [-math.sin(0.5), math.cos(0.5)] >= -1e-9).all()
    assert (side >= -1e-9).sum() == len(left_points)


def test_ir_team_has_complementary_arrays() -> None:
    one = virtual_team(laser(360), n_robots=1, sensor="ir5")
    assert_allclose(np.degrees(one[0].angles_rad), [-90, -45, 0, 45, 90])
    left, right = virtual_team(laser(360), n_robots=2, sensor="ir5")
    assert_allclose(np.degrees(left.angles_rad), [0, 45, 90])
    assert_allclose(np.degrees(right.angles_rad), [-90, -45, 0])
    noisy = IrParams(noise=True)
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(1).spawn(2)]
    assert len(virtual_team(laser(), sensor="ir5", ir_params=noisy, rngs=rngs)) == 2
    with pytest.raises(ScanError, match="one generator per robot"):
        virtual_team(laser(), sensor="ir5", ir_params=noisy)
    with pytest.raises(ScanError, match="sensor"):
        virtual_team(laser(), sensor="sonar")  # type: ignore[arg-type]


def test_laser_range_limit_turns_far_readings_into_no_return() -> None:
    scan = laser(4, np.array([1.0, 4.0, 2.0, 10.0]))
    near = emulate_laser(scan, max_range_m=3.0)
    assert near.valid.tolist() == [True, False, True, False]
    assert near.ranges_m.tolist() == [1.0, math.inf, 2.0, math.inf]
    assert emulate_laser(scan).ranges_m.tolist() == scan.ranges_m.tolist()
    with pytest.raises(ScanError, match="max_range_m"):
        emulate_laser(scan, max_range_m=0.0)


def test_emulation_never_changes_its_input() -> None:
    scan = laser(180, np.linspace(0.3, 3.0, 180))
    before = scan.ranges_m.copy()
    virtual_team(
        scan, sensor="ir5", ir_params=IrParams(noise=True), rngs=[np.random.default_rng(0)] * 2
    )
    virtual_team(scan, sensor="laser", laser_range_m=1.0)
    assert scan.ranges_m.tolist() == before.tolist()


def test_team_on_a_real_scan(intel_log: Path) -> None:
    scan = read_carmen(intel_log, max_scans=1).scans[0]
    left, right = virtual_team(scan, sensor="laser")
    assert left.angles_rad.size == right.angles_rad.size == 90
    assert int(left.valid.sum() + right.valid.sum()) == int(scan.valid.sum())
    ir_left, ir_right = virtual_team(scan, sensor="ir5")
    assert ir_left.angles_rad.size == ir_right.angles_rad.size == 3
    # the first intel scan: a wall about 1 m to the right (-90 deg reads 1.09 m)
    assert ir_right.valid[0]
    assert ir_right.ranges_m[0] == 1.09
