"""Runs: motion, the turn rule, occlusion, determinism and the run file."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tbmap.errors import ScanError
from tbmap.scan import Scan
from tbmap.sim import (
    GridMap,
    Scenario,
    SimulationRun,
    cast_rays,
    load_run,
    load_scenario,
    run_simulation,
    save_run,
    simulate,
)
from tbmap.sim.config import RobotsConfig

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.fixture(scope="module")
def paper1() -> Scenario:
    return load_scenario(SCENARIOS / "paper-1-corridor-t-deadend.toml")


@pytest.fixture(scope="module")
def paper1_run(paper1: Scenario) -> SimulationRun:
    return run_simulation(paper1, seed=11)


def _scan_starts(run: SimulationRun) -> list[int]:
    scanning = np.asarray(run.mode) == 2
    return [c for c in range(len(run)) if scanning[c] and (c == 0 or not scanning[c - 1])]


def test_noise_free_readings_match_hand_computed_distances() -> None:
    scenario = load_scenario(SCENARIOS / "paper-3-l-turn.toml")
    step = next(iter(simulate(scenario, noise=False)))
    # Start in cell (4, 1), centre (2.25, 3.75), driving north; robot 0 on the left (west)
    # at x = 2.05 with its array axis to the west: rays north, north-west, west,
    # south-west, south. The west wall is x = 1.5; north and south walls are far.
    scan = step.scans[0][0]
    assert step.poses[0].x_m == pytest.approx(2.05)
    assert step.poses[0].heading_rad == pytest.approx(math.pi / 2)
    assert_allclose(np.degrees(scan.angles_rad), [0, 45, 90, 135, -180], atol=1e-9)
    expected = [math.inf, 0.55 * math.sqrt(2), 0.55, 0.55 * math.sqrt(2), math.inf]
    assert_allclose(scan.ranges_m, expected, atol=1e-9)
    assert scan.valid.tolist() == [False, True, True, True, False]
    # Robot 1, on the right (east) at x = 2.45, looks east; the east wall is x = 3.
    right = step.scans[1][0]
    assert_allclose(right.ranges_m[2], 0.55, atol=1e-9)
    # The believed pose is the true one without noise.
    assert scan.pose == step.poses[0]
    assert step.truth == "O:NS"
    assert step.centroid_m == pytest.approx((2.25, 3.75))


def test_each_cycle_has_five_samples_per_robot(paper1_run: SimulationRun) -> None:
    step = paper1_run.step(3)
    assert len(step.scans) == 2
    for robot, scans in enumerate(step.scans):
        assert len(scans) == 5
        assert all(isinstance(scan, Scan) and scan.robot == robot for scan in scans)
        times = [scan.time_s for scan in scans]
        assert_allclose(times, step.time_s + np.arange(5) * 0.04)
    assert step.time_s == pytest.approx(0.6)
    assert step.index == 3


def test_turn_rule_fires_at_the_dead_end(paper1_run: SimulationRun) -> None:
    scenario = paper1_run.scenario
    starts = _scan_starts(paper1_run)
    last = starts[-1]
    # The last scan is in the dead-end cell (5, 8), triggered by the wall ahead.
    assert paper1_run.truth[last] == "D:W"
    triggers = [c for c in range(len(paper1_run)) if paper1_run.trigger[c] == 1]
    assert paper1_run.truth[triggers[-1]] == "D:W"
    assert triggers[-1] == last - 1
    centre = scenario.grid.cell_centre(5, 8)
    # Inside the cell (x >= 12), short of its centre: the wall is sensed from 1.25 m.
    assert scenario.robots.obstacle_ahead_m == pytest.approx(1.25)
    assert centre[0] - 0.75 <= paper1_run.centroid_m[last, 0] < centre[0] - 0.4
    # Stopped when the wall ahead (x = 13.5) came within about 1.25 m of the robots (the
    # median of noisy readings; the team stops at the end of that cycle).
    assert 1.15 <= 13.5 - paper1_run.centroid_m[last, 0] <= 1.3
    # The scan lasts 8 s (360 degrees at 45 deg/s): 40 cycles, every robot turning.
    assert np.all(paper1_run.mode[last : last + 40] == 2)
    headings = paper1_run.true_pose[last : last + 40, :, 0, 2].reshape(-1)
    swept = np.unwrap(headings)
    assert swept[-1] - swept[0] == pytest.approx(2 * math.pi - 0.04 * math.radians(45), abs=1e-9)
    # The robots stay in place while they turn.
    positions = paper1_run.true_pose[last : last + 40, :, :, :2]
    assert np.ptp(positions, axis=(0, 1)).max() == 0.0


def test_turn_rule_fires_at_a_side_opening() -> None:
    # A corridor east with one opening to the north at column 4: the team passes it.
    grid = GridMap.from_text("#########\n####.####\n####.####\n#.......#\n#########")
    scenario = Scenario("opening", grid, [(3, c) for c in range(2, 8)])
    run = run_simulation(scenario, noise=False)
    fired = [c for c in range(len(run)) if run.trigger[c] == 2]
    assert len(fired) == 1
    # Robot 0 (left, looking north) sees the opening when it passes the corner x = 6.
    # The jump holds a second cycle before the rule fires: one cycle (0.03 m) later.
    x_fired = run.true_pose[fired[0], -1, 0, 0]
    assert 6.0 + 0.15 * 0.2 <= x_fired < 6.0 + 2 * 0.15 * 0.2 + 1e-9
    starts = _scan_starts(run)
    assert len(starts) == 2  # the opening, then the dead-end ahead at the end
    assert run.truth[starts[0]] == "T:NEW"
    # It stops in the opening: opening_advance_m (0.45 m) past the corner.
    advance = scenario.robots.opening_advance_m
    assert advance == pytest.approx(0.45)
    assert run.centroid_m[starts[0], 0] == pytest.approx(6.0 + advance, abs=0.031)
    # Debounce: leaving the opening (the wall comes back) does not fire again.
    assert run.truth[starts[1]] == "D:W"


def test_turn_rule_fires_with_noise_at_each_place(paper1_run: SimulationRun) -> None:
    starts = _scan_starts(paper1_run)
    assert [str(paper1_run.truth[c]) for c in starts] == ["T:NEW", "D:W"]


def test_route_through_every_shipped_scenario_ends_at_its_last_cell() -> None:
    for path in sorted(SCENARIOS.glob("paper-*.toml")):
        scenario = load_scenario(path)
        run = run_simulation(scenario, seed=0, noise=False)
        end = scenario.grid.cell_centre(*scenario.route[-1])
        assert_allclose(run.centroid_m[-1], end, atol=0.04)
        visited = [str(t) for t in run.truth]
        places = [p for i, p in enumerate(visited) if i == 0 or visited[i - 1] != p]
        route = [
            p
            for i, p in enumerate(scenario.route_patterns)
            if i == 0 or scenario.route_patterns[i - 1] != p
        ]
        assert places == route


def test_same_seed_same_run_other_seed_other_run(paper1: Scenario) -> None:
    a = list(simulate(paper1, seed=5))
    b = list(simulate(paper1, seed=5))
    c = list(simulate(paper1, seed=6))
    assert a == b
    assert a != c
    assert len(a) > 100


def test_generator_and_array_run_agree(paper1: Scenario, paper1_run: SimulationRun) -> None:
    streamed = list(simulate(paper1, seed=11))
    assert streamed == list(paper1_run.steps())
    assert [s.index for s in streamed] == list(range(len(paper1_run)))


def test_save_and_load_give_back_equal_records(tmp_path: Path, paper1_run: SimulationRun) -> None:
    path = save_run(paper1_run, tmp_path / "run.npz")
    loaded = load_run(path)
    assert list(loaded.steps()) == list(paper1_run.steps())
    assert loaded.metadata["seed_entropy"] == "11"
    assert loaded.metadata["noise"] is True
    assert loaded.scenario.name == "paper-1-corridor-t-deadend"
    assert loaded.scenario.route == paper1_run.scenario.route
    scans = loaded.scans_of(1, start_s=10.0, stop_s=10.2)
    assert [s.time_s for s in scans] == pytest.approx([10.0, 10.04, 10.08, 10.12, 10.16])
    assert all(s.robot == 1 for s in scans)


def test_load_refuses_other_files(tmp_path: Path) -> None:
    junk = tmp_path / "junk.npz"
    np.savez(junk, x=np.zeros(3))
    with pytest.raises(ScanError, match="not a tbmap simulation run"):
        load_run(junk)
    single = tmp_path / "single.npy"
    np.save(single, np.zeros(3))
    with pytest.raises(ScanError, match="a single array"):
        load_run(single)
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"PK\x03\x04" + b"\x00" * 40)
    with pytest.raises(ScanError, match="not a tbmap simulation run"):
        load_run(broken)
    text = tmp_path / "text.npz"
    text.write_text("hello", encoding="utf-8")
    with pytest.raises(ScanError, match="not a tbmap simulation run"):
        load_run(text)


def test_run_arrays_are_read_only(paper1_run: SimulationRun) -> None:
    with pytest.raises(ValueError, match="read-only"):
        paper1_run.ranges_m[0, 0, 0, 0] = 1.0


def test_compass_noise_and_exact_odometry(paper1_run: SimulationRun) -> None:
    error = np.asarray(paper1_run.believed_pose) - np.asarray(paper1_run.true_pose)
    heading_error = (error[..., 2] + math.pi) % (2 * math.pi) - math.pi
    assert_allclose(heading_error.std(), math.radians(2.0), rtol=0.05)
    assert abs(heading_error.mean()) < 0.005
    assert np.abs(error[..., :2]).max() == 0.0


def test_odometry_drift_grows_with_the_square_root_of_distance(paper1: Scenario) -> None:
    drift = 0.05
    robots = dataclasses.replace(paper1.robots, odometry_drift_m_per_sqrt_m=drift)
    scenario = dataclasses.replace(paper1, robots=robots)
    finals, early = [], []
    for seed in range(40):
        run = run_simulation(scenario, seed=seed)
        error = run.believed_pose[..., :2] - run.true_pose[..., :2]  # (C, S, N, 2)
        finals.append(error[-1, -1])
        early.append(error[len(run) // 10, 0])
        assert np.abs(error[0, 0]).max() < 0.01
    path = run.true_pose[..., :2].reshape(-1, run.robots, 2)
    travelled = np.hypot(*np.moveaxis(np.diff(path, axis=0), -1, 0)).sum(axis=0)  # (N,)
    final_rms = np.sqrt((np.array(finals) ** 2).mean(axis=(0, 2)))  # per robot
    assert_allclose(final_rms, drift * np.sqrt(travelled), rtol=0.25)
    assert np.sqrt((np.array(early) ** 2).mean()) < 0.5 * final_rms.mean()


def test_four_robots_go_in_ranks_and_mark_teammates(paper1: Scenario) -> None:
    run = run_simulation(paper1, seed=0, robots=4, noise=False)
    assert run.robots == 4
    poses = run.true_pose[0, 0]
    # Two ranks of two, 0.4 m apart, driving south: front rank further south.
    assert_allclose(sorted(poses[:, 1]), [6.55, 6.55, 6.95, 6.95], atol=1e-9)
    # Rays that end on a teammate lie in occluded sectors; exact readings elsewhere hit walls.
    segments = run.scenario.grid.wall_segments()
    c, j = 0, 0
    world = run.true_pose[c, j, :, 2:3] + run.angles_rad
    origins = np.repeat(run.true_pose[c, j, :, :2], run.angles_rad.shape[1], axis=0)
    walls = cast_rays(origins, world.reshape(-1), segments, max_range_m=1.5).reshape(4, -1)
    ranges = run.ranges_m[c, j]
    hits_teammate = np.isfinite(ranges) & ~np.isclose(ranges, walls, rtol=0, atol=1e-9)
    assert hits_teammate.any()
    assert np.all(run.occluded[c, j][hits_teammate])
    assert np.all(run.occluded.any(axis=(0, 1, 3)))


def test_two_robots_abreast_occlude_little(paper1_run: SimulationRun) -> None:
    # Line abreast, arrays pointing away from each other: occlusion only while turning.
    driving = np.asarray(paper1_run.mode) == 0
    assert not paper1_run.occluded[driving].any()
    assert paper1_run.occluded[~driving].any()


def test_team_of_one_keeps_the_left_mounting(paper1: Scenario) -> None:
    run = run_simulation(paper1, robots=1, noise=False)
    assert_allclose(np.degrees(run.angles_rad[0]), [0, 45, 90, 135, -180], atol=1e-9)
    assert not run.occluded.any()


def test_steps_stream_from_a_generator(paper1: Scenario) -> None:
    steps = simulate(paper1, seed=0)
    first = next(steps)
    assert first.index == 0
    assert first.mode == "drive"
    assert not first.turning
    assert first.travel_heading_rad == pytest.approx(-math.pi / 2)


def test_slow_robots_have_more_cycles() -> None:
    scenario = load_scenario(SCENARIOS / "paper-3-l-turn.toml")
    slow = dataclasses.replace(scenario, robots=RobotsConfig(speed_m_s=0.3))
    assert len(run_simulation(slow, noise=False)) < len(run_simulation(scenario, noise=False))


def test_turn_windows_and_cycle_lookup(paper1_run: SimulationRun) -> None:
    turns = paper1_run.turns()
    starts = _scan_starts(paper1_run)
    assert [start for start, _ in turns] == pytest.approx([paper1_run.time_s[c] for c in starts])
    assert all(stop - start == pytest.approx(8.0) for start, stop in turns)
    start, stop = turns[0]
    scans = paper1_run.scans_of(0, start_s=start, stop_s=stop)
    assert len(scans) == 200
    assert paper1_run.cycle_at(start + 0.05) == starts[0]
    assert paper1_run.cycle_at(-5.0) == 0
    assert paper1_run.cycle_at(1e9) == len(paper1_run) - 1
    with pytest.raises(ScanError, match="robot must be in"):
        paper1_run.scans_of(2)


@pytest.mark.parametrize("robots", [1, 2, 4])
def test_office_loop_scans_once_at_every_place(robots: int) -> None:
    scenario = load_scenario(SCENARIOS / "office-loop.toml")
    names = scenario.route_patterns
    places = [p for i, p in enumerate(names) if p and (i == 0 or names[i - 1] != p)]
    expected = [p for p in places if not p.startswith("O")]
    clean = run_simulation(scenario, seed=0, robots=robots, noise=False)
    assert [str(clean.truth[c]) for c in _scan_starts(clean)] == expected
    # With noise, every place is scanned once and in order; a burst of outliers (three of
    # a cycle's five samples of the forward ray under obstacle_ahead_m) may stop the team
    # once more (measured: seed 0, one robot, 0.6 m past the L-turn it had just scanned).
    # A burst on a lateral ray no longer does: the jump must hold for a second cycle.
    run = run_simulation(scenario, seed=0, robots=robots)
    starts = _scan_starts(run)
    scanned = [str(run.truth[c]) for c in starts]
    remaining = iter(scanned)
    assert all(any(found == place for found in remaining) for place in expected)
    assert len(scanned) - len(expected) <= 1
    # a second scan of a place is the obstacle rule's (trigger 1), never the lateral one's
    repeats = [c for i, c in enumerate(starts) if i and scanned[i] == scanned[i - 1]]
    assert all(int(run.trigger[c - 1]) == 1 for c in repeats)
    assert len(repeats) == len(scanned) - len(expected)


def test_route_turning_back_pivots_about_the_centroid() -> None:
    grid = GridMap.from_text("######\n#....#\n######")
    scenario = Scenario("back", grid, [(1, 2), (1, 3), (1, 2), (1, 1)])
    run = run_simulation(scenario, noise=False)
    pivoting = np.flatnonzero(np.asarray(run.mode) == 1)
    assert pivoting.size == 20  # 180 degrees at 45 deg/s: 4 s
    centre = np.asarray(grid.cell_centre(1, 3))
    assert_allclose(run.centroid_m[pivoting], np.broadcast_to(centre, (20, 2)), atol=1e-9)
    # Robots keep their distance from the centroid while the formation turns.
    offsets = run.true_pose[pivoting, :, :, :2] - centre
    assert_allclose(np.hypot(offsets[..., 0], offsets[..., 1]), 0.2, atol=1e-9)
    # Counter-clockwise from east to west.
    assert run.travel_heading_rad[pivoting[0] - 1] == pytest.approx(0.0)
    assert abs(run.travel_heading_rad[pivoting[-1] + 1]) == pytest.approx(math.pi)
    assert run.travel_heading_rad[pivoting[10]] == pytest.approx(math.pi / 2, abs=0.1)
    # Driving west, robot 0 is now on the south side (the left of travel).
    assert run.true_pose[-1, 0, 0, 1] < run.true_pose[-1, 0, 1, 1]


def test_steps_are_immutable(paper1_run: SimulationRun) -> None:
    step = paper1_run.step(0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        step.truth = "X:NESW"  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        step.scans[0][0].ranges_m[0] = 0.0


def test_a_run_remembers_a_changed_scenario(tmp_path: Path, paper1: Scenario) -> None:
    robots = dataclasses.replace(paper1.robots, speed_m_s=0.3, count=3)
    changed = dataclasses.replace(paper1, robots=robots)
    loaded = load_run(save_run(run_simulation(changed, noise=False), tmp_path / "r.npz"))
    assert loaded.scenario == changed


def _distance_to_walls(points: np.ndarray, walls: np.ndarray) -> np.ndarray:
    a, b = walls[:, :2], walls[:, 2:]
    ab = b - a
    t = np.clip(((points[:, None, :] - a) * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
    nearest = a + t[..., None] * ab
    return np.asarray(np.hypot(*np.moveaxis(points[:, None, :] - nearest, -1, 0)).min(axis=1))


@pytest.mark.parametrize("robots", [2, 4])
def test_noise_free_usable_readings_lie_on_the_walls(paper1: Scenario, robots: int) -> None:
    run = run_simulation(paper1, robots=robots, noise=False)
    walls = np.asarray(paper1.grid.wall_segments())
    points = np.concatenate(
        [scan.endpoints() for step in run.steps() for scans in step.scans for scan in scans]
    )
    assert len(points) > 5_000
    assert _distance_to_walls(points, walls).max() < 1e-9
