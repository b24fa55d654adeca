"""Ray casting, range noise, formation geometry and occlusion sectors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tbmap.sim import (
    GridMap,
    RobotsConfig,
    SensorConfig,
    cast_rays,
    cast_rays_loop,
    formation_offsets,
    mounting_offsets,
    noisy_ranges,
    occluded_rays,
)


def test_rays_against_hand_computed_distances() -> None:
    # A corridor 1.5 m wide along x: walls y = 0 and y = 1.5, end wall x = 6.
    walls = [[0, 0, 6, 0], [0, 1.5, 6, 1.5], [6, 0, 6, 1.5]]
    origin = [1.0, 0.55]
    angles = [math.pi / 2, -math.pi / 2, math.pi / 4, 0.0, -3 * math.pi / 4, math.pi]
    got = cast_rays([origin] * 6, angles, walls)
    expected = [0.95, 0.55, 0.95 * math.sqrt(2), 5.0, 0.55 * math.sqrt(2), math.inf]
    assert_allclose(got, expected, rtol=0, atol=1e-12)
    # Beyond the maximum range: no hit.
    assert cast_rays([origin], [0.0], walls, max_range_m=1.5).tolist() == [math.inf]


def test_rays_hit_the_grid_walls_from_a_cell_centre() -> None:
    grid = GridMap.from_text("#####\n#...#\n#####", cell_m=1.5)
    x, y = grid.cell_centre(1, 2)
    got = cast_rays([[x, y]] * 4, [0.0, math.pi / 2, math.pi, -math.pi / 2], grid.wall_segments())
    assert_allclose(got, [2.25, 0.75, 2.25, 0.75], atol=1e-12)


def test_rays_hit_disks_but_not_their_own() -> None:
    disks = [[0.0, 0.0, 0.08], [0.4, 0.0, 0.08]]
    got = cast_rays([[0.0, 0.0], [0.0, 0.0]], [0.0, math.pi], [], disks_m=disks, owners=[0, 0])
    assert_allclose(got[0], 0.32, atol=1e-12)
    assert got[1] == math.inf
    # A ray grazing the disk at a perpendicular offset d: t = sqrt(D^2 - ...) by hand.
    offset = 0.05
    ray = cast_rays([[0.0, offset]], [0.0], [], disks_m=[[0.4, 0.0, 0.08]])
    assert_allclose(ray, [0.4 - math.sqrt(0.08**2 - offset**2)], atol=1e-12)
    # The nearer of wall and disk wins.
    both = cast_rays([[0, 0]], [0.0], [[0.3, -1, 0.3, 1]], disks_m=[[0.4, 0, 0.08]])
    assert_allclose(both, [0.3])


def test_vectorised_casting_equals_the_plain_loop() -> None:
    rng = np.random.default_rng(7)
    grid = GridMap.from_text("#######\n#.....#\n#.###.#\n#.....#\n#######")
    origins = np.array([grid.cell_centre(1, c) for c in range(1, 6)] * 20)
    origins += rng.uniform(-0.4, 0.4, origins.shape)
    angles = rng.uniform(-math.pi, math.pi, origins.shape[0])
    disks = rng.uniform(1.0, 8.0, (4, 3)) * [1, 0.6, 0.02]
    fast = cast_rays(origins, angles, grid.wall_segments(), disks_m=disks, max_range_m=4.0)
    slow = cast_rays_loop(origins, angles, grid.wall_segments(), disks_m=disks, max_range_m=4.0)
    assert_allclose(fast, slow, atol=1e-12)
    assert np.isfinite(fast).mean() > 0.5


def test_cast_rays_checks_shapes() -> None:
    with pytest.raises(ValueError, match="origins_m has 2 rays but angles_rad has 1"):
        cast_rays([[0, 0], [1, 1]], [0.0], [])


def test_noise_statistics_over_seeded_draws() -> None:
    sensor = SensorConfig(outlier_probability=0.0)
    rng = np.random.default_rng(12345)
    spreads = []
    for distance in (0.3, 0.8, 1.3):
        ranges, valid = noisy_ranges(np.full(40_000, distance), sensor, rng)
        assert valid.all()
        sigma = 0.01 + 0.02 * distance**2
        assert abs(ranges.mean() - distance) < 4 * sigma / math.sqrt(ranges.size)
        assert_allclose(ranges.std(), sigma, rtol=0.03)
        spreads.append(ranges.std())
    assert spreads[0] < spreads[1] < spreads[2]


def test_outliers_are_uniform_in_the_valid_range() -> None:
    sensor = SensorConfig(outlier_probability=0.02)
    ranges, valid = noisy_ranges(np.full(100_000, np.inf), sensor, rng=3)
    # Nothing to hit: only outliers return, about 2 % of them, spread over [0.2, 1.5].
    share = valid.mean()
    assert abs(share - 0.02) < 4 * math.sqrt(0.02 * 0.98 / valid.size)
    returned = ranges[valid]
    assert returned.min() >= 0.2
    assert returned.max() <= 1.5
    assert abs(returned.mean() - 0.85) < 0.03
    assert np.isinf(ranges[~valid]).all()


def test_range_limits_without_noise() -> None:
    sensor = SensorConfig()
    ranges, valid = noisy_ranges(np.array([0.19, 0.2, 1.5, 1.51, np.inf]), sensor, noise=False)
    assert valid.tolist() == [False, True, True, False, False]
    assert ranges.tolist() == [math.inf, 0.2, 1.5, math.inf, math.inf]


def test_same_generator_seed_same_noise() -> None:
    sensor = SensorConfig()
    a = noisy_ranges(np.linspace(0.3, 1.4, 50), sensor, rng=5)
    b = noisy_ranges(np.linspace(0.3, 1.4, 50), sensor, rng=5)
    assert np.array_equal(a[0], b[0])


def test_formation_line_abreast_and_ranks() -> None:
    one = formation_offsets(RobotsConfig(count=1), cell_m=1.5)
    assert one.tolist() == [[0.0, 0.0]]
    three = formation_offsets(RobotsConfig(count=3), cell_m=1.5)
    assert_allclose(three, [[0, 0.4], [0, 0], [0, -0.4]], atol=1e-12)
    four = formation_offsets(RobotsConfig(count=4), cell_m=1.5)
    assert_allclose(four, [[0.2, 0.2], [0.2, -0.2], [-0.2, 0.2], [-0.2, -0.2]], atol=1e-12)
    # A wide cell takes all four abreast.
    wide = formation_offsets(RobotsConfig(count=4), cell_m=3.0)
    assert_allclose(wide[:, 0], 0.0, atol=1e-12)
    assert_allclose(wide[:, 1], [0.6, 0.2, -0.2, -0.6], atol=1e-12)
    for offsets in (three, four, wide):
        assert_allclose(offsets.mean(axis=0), 0.0, atol=1e-12)


def test_mountings_are_complementary() -> None:
    def degrees(n: int, **kwargs: object) -> list[float]:
        robots = RobotsConfig(count=n, **kwargs)  # type: ignore[arg-type]
        return np.degrees(mounting_offsets(robots, cell_m=1.5)).round(6).tolist()

    assert degrees(1) == [90.0]
    assert degrees(2) == [90.0, -90.0]
    assert sorted(degrees(3)) == [-150.0, -30.0, 90.0]
    assert sorted(degrees(4)) == [-180.0, -90.0, 0.0, 90.0]
    assert degrees(4)[0] == 90.0
    assert degrees(2, mounting_offsets_deg=(0, 180)) == [0.0, -180.0]


def test_occlusion_sector_of_a_teammate() -> None:
    # Robot 0 at the origin facing north, robot 1 0.4 m east of it (line abreast).
    positions = np.array([[0.0, 0.0], [0.4, 0.0]])
    headings = np.full(2, math.pi / 2)
    half = math.asin(0.08 / 0.4) + math.radians(10.0)  # 11.5 + 10 degrees
    body = np.array(
        [[-math.pi / 2 + half - 1e-6, -math.pi / 2 + half + 1e-3, 0.0, -math.pi / 2]] * 2
    )
    mask = occluded_rays(positions, headings, body, radius_m=0.08, margin_rad=math.radians(10))
    # Robot 0 sees robot 1 at body angle -90 degrees (to its right).
    assert mask[0].tolist() == [True, False, False, True]
    # Robot 1 sees robot 0 at +90: none of these angles is near it.
    assert mask[1].tolist() == [False, False, False, False]
    # Batched over leading axes.
    batch = occluded_rays(
        np.broadcast_to(positions, (3, 2, 2)),
        np.broadcast_to(headings, (3, 2)),
        body,
        radius_m=0.08,
        margin_rad=math.radians(10),
    )
    assert batch.shape == (3, 2, 4)
    assert np.array_equal(batch[2], mask)
