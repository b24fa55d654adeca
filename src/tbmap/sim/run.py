"""Run a scenario: the team drives its route, senses, and turns where the rule says.

One run is a sequence of high-level cycles (0.2 s). In each cycle every robot takes
``samples_per_cycle`` infrared samples (25 Hz), one :class:`~tbmap.scan.Scan` each. The
motion follows :func:`~tbmap.sim.motion.plan_motion`; the turn rule inserts 360-degree
scans:

- *obstacle ahead*: a non-occluded ray within 20 degrees of the direction of travel
  whose median reading over the cycle, plus the robot's place ahead of the formation's
  centroid, is below ``obstacle_ahead_m`` stops the team at
  the end of the cycle;
- *lateral discontinuity*: a non-occluded ray within 20 degrees of either side whose
  cycle median (no return counted as ``max_range_m``) jumps up by more than
  ``discontinuity_m`` from the previous driving cycle's median, and stays up at the next
  cycle (the side wall drops away: an opening begins; a cycle in which most of a ray's
  samples were outliers does not fire); the team stops after driving
  ``opening_advance_m`` from where the jump began (or at the end of the leg, if sooner);
- *debounce*: after a scan the rule sleeps until the team has driven ``rearm_m``; the
  lateral reference restarts after every scan and pivot; a jump down (the wall coming
  back at the far side of an opening, the same feature) never fires; medians over a
  cycle's samples ignore single outliers.

Then every robot turns 360 degrees in place, counter-clockwise, at ``turn_rate_deg_s``
(whole cycles), and the team goes on.

Randomness: ``np.random.SeedSequence(seed).spawn(N)`` gives one generator per robot; the
same seed gives the same run.
"""

from __future__ import annotations

import json
import math
import warnings
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tbmap.errors import ScanError
from tbmap.scan import Pose, Scan
from tbmap.sim.config import Scenario, parse_scenario
from tbmap.sim.motion import DRIVE, PIVOT, SCAN, MotionPlan, plan_motion
from tbmap.sim.raycast import cast_rays
from tbmap.sim.team import (
    formation_offsets,
    mounting_offsets,
    noisy_ranges,
    occluded_rays,
    wrap_angle,
)

__all__ = [
    "MODES",
    "TRIGGERS",
    "SimulationRun",
    "Step",
    "load_run",
    "run_simulation",
    "save_run",
    "simulate",
]

MODES = ("drive", "pivot", "scan")
"""Names of the team's mode codes (``Step.mode``)."""

TRIGGERS = ("", "obstacle", "discontinuity")
"""Names of the turn rule's trigger codes: none, obstacle ahead, lateral discontinuity."""

_CHUNK_CYCLES = 64
_RULE_TOLERANCE_RAD = math.radians(20.0)
_FORMAT = "tbmap-sim-run"
_FORMAT_VERSION = 1


@dataclass(frozen=True, slots=True, eq=False)
class Step:
    """One high-level cycle of a run.

    Attributes
    ----------
    index : int
        Cycle number, from 0.
    time_s : float
        Start of the cycle, seconds.
    poses : tuple of Pose
        Each robot's true pose at ``time_s`` (world frame).
    scans : tuple of tuple of Scan
        ``scans[i]`` are robot i's readings of the cycle, one :class:`~tbmap.scan.Scan`
        per infrared sample, in time order; their poses are the believed ones (odometry,
        compass).
    truth : str or None
        Ground-truth oriented pattern of the cell holding the centroid (``None``: none).
    centroid_m : tuple of float
        The formation's centroid at ``time_s``, world frame.
    travel_heading_rad : float
        The formation's direction of travel, in [-pi, pi).
    mode : str
        ``"drive"``, ``"pivot"`` (the formation turns between legs) or ``"scan"``.
    turning : bool
        True during a 360-degree scan of the turn rule.
    trigger : str
        ``"obstacle"`` or ``"discontinuity"`` when the turn rule fired in this cycle,
        else ``""``.
    """

    index: int
    time_s: float
    poses: tuple[Pose, ...]
    scans: tuple[tuple[Scan, ...], ...]
    truth: str | None
    centroid_m: tuple[float, float]
    travel_heading_rad: float
    mode: str
    turning: bool
    trigger: str

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Step):
            return NotImplemented
        same = (
            self.index == other.index
            and self.time_s == other.time_s
            and self.poses == other.poses
            and self.truth == other.truth
            and self.centroid_m == other.centroid_m
            and self.travel_heading_rad == other.travel_heading_rad
            and self.mode == other.mode
            and self.turning == other.turning
            and self.trigger == other.trigger
            and len(self.scans) == len(other.scans)
        )
        return same and all(
            len(a) == len(b) and all(_scans_equal(x, y) for x, y in zip(a, b, strict=True))
            for a, b in zip(self.scans, other.scans, strict=True)
        )

    __hash__ = None  # type: ignore[assignment]


def _scans_equal(a: Scan, b: Scan) -> bool:
    return (
        a.time_s == b.time_s
        and a.pose == b.pose
        and a.robot == b.robot
        and np.array_equal(a.angles_rad, b.angles_rad)
        and np.array_equal(a.ranges_m, b.ranges_m)
        and np.array_equal(a.valid, b.valid)
        and np.array_equal(a.occluded, b.occluded)
    )


_ARRAYS = (
    "time_s",
    "mode",
    "trigger",
    "centroid_m",
    "travel_heading_rad",
    "truth",
    "sample_time_s",
    "true_pose",
    "believed_pose",
    "ranges_m",
    "valid",
    "occluded",
)


@dataclass(frozen=True, slots=True, eq=False)
class SimulationRun:
    """A whole run as arrays (C cycles, S samples a cycle, N robots, K rays).

    Attributes
    ----------
    time_s : ndarray, shape (C,)
    mode : ndarray of int8, shape (C,)
        Index into :data:`MODES`.
    trigger : ndarray of int8, shape (C,)
        Index into :data:`TRIGGERS`.
    centroid_m : ndarray, shape (C, 2)
    travel_heading_rad : ndarray, shape (C,)
    truth : ndarray of str, shape (C,)
        Ground-truth pattern, ``""`` where none.
    sample_time_s : ndarray, shape (C, S)
    true_pose : ndarray, shape (C, S, N, 3)
        (x, y, heading) of each robot at each sample, world frame.
    believed_pose : ndarray, shape (C, S, N, 3)
        Odometry position and compass heading: the pose in the Scans.
    ranges_m : ndarray, shape (C, S, N, K)
        Readings, ``inf`` where no return.
    valid, occluded : ndarray of bool, shape (C, S, N, K)
    angles_rad : ndarray, shape (N, K)
        Each robot's ray angles in its body frame (mounting offset included).
    metadata : dict
        ``scenario_text``, ``source``, ``robots``, ``seed_entropy``, ``noise``.
    """

    time_s: NDArray[np.float64]
    mode: NDArray[np.int8]
    trigger: NDArray[np.int8]
    centroid_m: NDArray[np.float64]
    travel_heading_rad: NDArray[np.float64]
    truth: NDArray[np.str_]
    sample_time_s: NDArray[np.float64]
    true_pose: NDArray[np.float64]
    believed_pose: NDArray[np.float64]
    ranges_m: NDArray[np.float64]
    valid: NDArray[np.bool_]
    occluded: NDArray[np.bool_]
    angles_rad: NDArray[np.float64]
    metadata: dict[str, Any]

    def __post_init__(self) -> None:
        for name in (*_ARRAYS, "angles_rad"):
            array = np.array(getattr(self, name), copy=True)
            array.flags.writeable = False
            object.__setattr__(self, name, array)
        object.__setattr__(self, "metadata", dict(self.metadata))
        shape = self.ranges_m.shape
        if len(shape) != 4 or self.valid.shape != shape or self.occluded.shape != shape:
            msg = f"run arrays have inconsistent shapes: ranges_m {shape}"
            raise ScanError(msg)

    def __len__(self) -> int:
        return int(self.time_s.shape[0])

    @property
    def robots(self) -> int:
        """Team size N."""
        return int(self.ranges_m.shape[2])

    @property
    def cycle_s(self) -> float:
        """Length of one high-level cycle, seconds: the span of its samples plus one."""
        samples = int(self.sample_time_s.shape[1])
        if samples > 1:
            dt = float(self.sample_time_s[0, 1] - self.sample_time_s[0, 0])
            return samples * dt
        return float(self.time_s[1] - self.time_s[0]) if len(self) > 1 else 0.0

    @property
    def scenario(self) -> Scenario:
        """The scenario the run was made from (re-parsed from the run's TOML text)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scenario = parse_scenario(
                self.metadata["scenario_text"], source=self.metadata["source"]
            )
        return scenario

    def step(self, index: int) -> Step:
        """Return cycle ``index`` as a :class:`Step` record."""
        return self._make_step(int(index), int(index))

    def _make_step(self, c: int, index: int) -> Step:
        n_samples, n_robots = self.ranges_m.shape[1], self.ranges_m.shape[2]
        scans = tuple(
            tuple(
                Scan(
                    time_s=float(self.sample_time_s[c, j]),
                    pose=Pose(*self.believed_pose[c, j, i].tolist()),
                    angles_rad=self.angles_rad[i],
                    ranges_m=self.ranges_m[c, j, i],
                    valid=self.valid[c, j, i],
                    occluded=self.occluded[c, j, i],
                    robot=i,
                )
                for j in range(n_samples)
            )
            for i in range(n_robots)
        )
        truth = str(self.truth[c])
        return Step(
            index=index,
            time_s=float(self.time_s[c]),
            poses=tuple(Pose(*self.true_pose[c, 0, i].tolist()) for i in range(n_robots)),
            scans=scans,
            truth=truth or None,
            centroid_m=(float(self.centroid_m[c, 0]), float(self.centroid_m[c, 1])),
            travel_heading_rad=float(self.travel_heading_rad[c]),
            mode=MODES[int(self.mode[c])],
            turning=bool(self.mode[c] == SCAN),
            trigger=TRIGGERS[int(self.trigger[c])],
        )

    def steps(self) -> Iterator[Step]:
        """Yield every cycle's :class:`Step`, in order."""
        for index in range(len(self)):
            yield self.step(index)

    def scans_of(
        self, robot: int, *, start_s: float = -math.inf, stop_s: float = math.inf
    ) -> list[Scan]:
        """Return robot ``robot``'s scans with ``start_s <= time < stop_s``, in order."""
        if not 0 <= robot < self.robots:
            msg = f"robot must be in [0, {self.robots - 1}], got {robot}"
            raise ScanError(msg)
        times = self.sample_time_s
        out = []
        for c, j in zip(*np.nonzero((times >= start_s) & (times < stop_s)), strict=True):
            out.append(
                Scan(
                    time_s=float(times[c, j]),
                    pose=Pose(*self.believed_pose[c, j, robot].tolist()),
                    angles_rad=self.angles_rad[robot],
                    ranges_m=self.ranges_m[c, j, robot],
                    valid=self.valid[c, j, robot],
                    occluded=self.occluded[c, j, robot],
                    robot=robot,
                )
            )
        return out

    def cycle_at(self, time_s: float) -> int:
        """Return the index of the cycle that holds ``time_s`` (clamped to the run)."""
        index = int(np.searchsorted(self.time_s, time_s, side="right")) - 1
        return min(max(index, 0), len(self) - 1)

    def turns(self) -> list[tuple[float, float]]:
        """Return the (start_s, stop_s) of every 360-degree scan, in order.

        ``stop_s`` is the end of the scan's last cycle; the scans of robot i in a turn
        are ``scans_of(i, start_s=start_s, stop_s=stop_s)``.
        """
        scanning = np.concatenate([[False], np.asarray(self.mode) == SCAN, [False]])
        edges = np.flatnonzero(scanning[1:] != scanning[:-1])
        cycle = self.cycle_s
        return [
            (float(self.time_s[a]), float(self.time_s[b - 1]) + cycle)
            for a, b in zip(edges[::2], edges[1::2], strict=True)
        ]

    def save(self, path: str | Path) -> Path:
        """Write the run to ``path`` (``.npz``); see :func:`save_run`."""
        return save_run(self, path)


class _Engine:
    """State of one run: geometry, generators and the turn rule's memory."""

    def __init__(self, scenario: Scenario, seed: int | np.random.SeedSequence | None, noise: bool):
        self.scenario = scenario
        self.noise = noise
        robots, sensor = scenario.robots, scenario.sensor
        self.robots, self.sensor = robots, sensor
        self.n = robots.count
        self.samples = robots.samples_per_cycle
        self.dt = 1.0 / robots.sample_rate_hz
        self.cycle = robots.cycle_s
        self.plan: MotionPlan = plan_motion(scenario)
        self.n_nominal = math.floor(self.plan.total_s / self.cycle + 1e-9) + 1
        self.offsets = formation_offsets(robots, cell_m=scenario.grid.cell_m)
        mounts = mounting_offsets(robots, cell_m=scenario.grid.cell_m)
        rays = np.radians(np.array(sensor.ray_angles_deg))
        self.body = wrap_angle(mounts[:, None] + rays[None, :])  # (N, K)
        self.forward = np.abs(self.body) <= _RULE_TOLERANCE_RAD
        self.lateral = np.abs(np.abs(self.body) - math.pi / 2) <= _RULE_TOLERANCE_RAD
        self.segments = np.asarray(scenario.grid.wall_segments())
        self.seg_lo = np.minimum(self.segments[:, :2], self.segments[:, 2:])
        self.seg_hi = np.maximum(self.segments[:, :2], self.segments[:, 2:])
        self.pattern_grid = scenario.grid.pattern_grid()
        sequence = (
            seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        )
        self.seed_entropy = sequence.entropy
        self.gens = [np.random.default_rng(child) for child in sequence.spawn(self.n)]
        self.margin = math.radians(sensor.occlusion_margin_deg)
        self.rate = math.radians(robots.turn_rate_deg_s)
        self.scan_cycles = math.ceil(2 * math.pi / self.rate / self.cycle - 1e-9)
        # Odometry and the emitted cycle count carry across blocks.
        self.emitted = 0
        self.last_position: NDArray[np.float64] | None = None
        self.odometry_error = np.zeros((self.n, 2))

    # -- geometry ---------------------------------------------------------------------

    def nominal(self, first: int, stop: int) -> dict[str, NDArray[Any]]:
        """Sample nominal cycles [first, stop) of the motion plan."""
        tau = (np.arange(first * self.samples, stop * self.samples) * self.dt).astype(float)
        centroid, heading, mode, distance = self.plan.sample(tau)
        shape = (stop - first, self.samples)
        return {
            "centroid": centroid.reshape(*shape, 2),
            "heading": heading.reshape(shape),
            "mode": mode.reshape(shape),
            "distance": distance.reshape(shape),
        }

    def robot_poses(
        self, centroid: NDArray[np.float64], heading: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Robot positions (..., N, 2) and headings (..., N) of the rigid formation."""
        cos, sin = np.cos(heading)[..., None], np.sin(heading)[..., None]
        ox, oy = self.offsets[:, 0], self.offsets[:, 1]
        x = centroid[..., 0:1] + cos * ox - sin * oy
        y = centroid[..., 1:2] + sin * ox + cos * oy
        headings = np.broadcast_to(heading[..., None], (*heading.shape, self.n))
        return np.stack([x, y], axis=-1), np.array(headings)

    def sense(
        self, positions: NDArray[np.float64], headings: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        """Readings of robots at (..., N) poses: ranges, valid, occluded, each (..., N, K)."""
        lead = positions.shape[:-2]
        k = self.body.shape[1]
        world = headings[..., None] + self.body  # (..., N, K)
        origins = np.broadcast_to(positions[..., None, :], (*lead, self.n, k, 2))
        reach = self.sensor.max_range_m
        flat_pos = positions.reshape(-1, 2)
        lo, hi = flat_pos.min(axis=0) - reach, flat_pos.max(axis=0) + reach
        near = np.all(self.seg_hi >= lo, axis=1) & np.all(self.seg_lo <= hi, axis=1)
        walls = cast_rays(
            origins.reshape(-1, 2), world.reshape(-1), self.segments[near], max_range_m=reach
        ).reshape(*lead, self.n, k)
        true = np.minimum(walls, self._disk_hits(positions, world))
        true[true > reach] = np.inf
        occluded = occluded_rays(
            positions, headings, self.body, radius_m=self.robots.radius_m, margin_rad=self.margin
        )
        ranges = np.empty_like(true)
        valid = np.empty(true.shape, dtype=bool)
        for i, gen in enumerate(self.gens):
            ranges[..., i, :], valid[..., i, :] = noisy_ranges(
                true[..., i, :], self.sensor, gen, noise=self.noise
            )
        return ranges, valid, occluded

    def _disk_hits(
        self, positions: NDArray[np.float64], world: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Distance along each ray (..., i, K) to the first teammate disk, inf if none."""
        if self.n == 1:
            return np.full(world.shape, np.inf)
        dx, dy = np.cos(world)[..., None], np.sin(world)[..., None]  # (..., i, K, 1)
        rel = positions[..., :, None, :] - positions[..., None, :, :]  # (..., i, j, 2) i - j
        cx, cy = rel[..., :, None, :, 0], rel[..., :, None, :, 1]  # (..., i, 1, j)
        b = cx * dx + cy * dy
        c = cx * cx + cy * cy - self.robots.radius_m**2
        disc = b * b - c
        with np.errstate(invalid="ignore"):
            t = -b - np.sqrt(disc)
        hit = (disc >= 0.0) & (c > 0.0) & (t > 0.0)
        return np.asarray(np.where(hit, t, np.inf).min(axis=-1))

    # -- the turn rule ----------------------------------------------------------------

    def signals(
        self, ranges: NDArray[np.float64], valid: NDArray[np.bool_], occluded: NDArray[np.bool_]
    ) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.bool_]]:
        """Per cycle: obstacle ahead (m,), lateral medians (m, N, K) and their usability."""
        clear = ~occluded.any(axis=1)  # (m, N, K)
        ahead = np.median(np.where(valid, ranges, np.inf), axis=1)
        # measured from the formation's centroid, so a team in ranks stops where a line does
        ahead = ahead + self.offsets[None, :, 0, None]
        obstacle = (self.forward & clear & (ahead < self.robots.obstacle_ahead_m)).any(axis=(1, 2))
        side = np.median(np.where(valid, ranges, self.sensor.max_range_m), axis=1)
        return np.asarray(obstacle), np.asarray(side, dtype=float), self.lateral & clear

    # -- blocks -----------------------------------------------------------------------

    def blocks(self) -> Iterator[dict[str, NDArray[Any]]]:
        """Yield the run as consecutive blocks of cycles (dicts of arrays)."""
        rearm_at = -math.inf
        pending: float | None = None
        reference: tuple[NDArray[np.float64], NDArray[np.bool_]] | None = None
        # a lateral jump seen in one cycle, waiting for the next: (distance, base, rays)
        candidate: tuple[float, NDArray[np.float64], NDArray[np.bool_]] | None = None
        first = 0
        while first < self.n_nominal:
            stop = min(first + _CHUNK_CYCLES, self.n_nominal)
            nominal = self.nominal(first, stop + 1)  # one more cycle: where each one ends
            centroid = nominal["centroid"][:-1]
            heading = nominal["heading"][:-1]
            mode = nominal["mode"][:-1]
            end_distance = nominal["distance"][1:, 0]
            next_drive = nominal["mode"][1:, 0] == DRIVE
            if stop == self.n_nominal:
                next_drive[-1] = False
            positions, headings = self.robot_poses(centroid, heading)
            ranges, valid, occluded = self.sense(positions, headings)
            obstacle, side, side_ok = self.signals(ranges, valid, occluded)
            trigger = np.zeros(stop - first, dtype=np.int8)
            driving = np.all(mode == DRIVE, axis=1).tolist()
            threshold = self.robots.discontinuity_m
            # per ray: its cycle median grew by more than the threshold from the cycle before
            before = np.zeros_like(side)
            before_ok = np.zeros_like(side_ok)
            before[1:], before_ok[1:] = side[:-1], side_ok[:-1]
            if reference is not None:
                before[0], before_ok[0] = reference
            jump_rays = (side - before > threshold) & side_ok & before_ok
            obstacle_list = obstacle.tolist()
            ends = end_distance.tolist()
            have_reference = reference is not None
            fired = -1
            for k in range(stop - first):
                if not driving[k]:
                    have_reference = False
                    candidate = None
                    continue
                s_end = ends[k]
                armed = s_end >= rearm_at
                fire = bool(armed and obstacle_list[k])
                if fire:
                    trigger[k] = 1
                elif armed and pending is None:
                    if candidate is not None:
                        # the jump must hold for a second cycle: a real opening stays open,
                        # a cycle whose samples were mostly outliers does not
                        start_s, base, rays = candidate
                        if bool(np.any(rays & side_ok[k] & (side[k] - base > threshold))):
                            trigger[k] = 2
                            pending = start_s + self.robots.opening_advance_m
                        candidate = None
                    if pending is None and have_reference and bool(jump_rays[k].any()):
                        candidate = (s_end, before[k], jump_rays[k])
                have_reference = True
                if pending is not None and (s_end >= pending - 1e-9 or not next_drive[k]):
                    fire = True
                if fire:
                    fired = k
                    candidate = None
                    break
            k_last = (stop - first - 1) if fired < 0 else fired
            reference = (side[k_last], side_ok[k_last]) if have_reference else None
            last = stop - first if fired < 0 else fired + 1
            yield self.emit(
                positions[:last],
                headings[:last],
                centroid[:last],
                heading[:last],
                mode[:last],
                trigger[:last],
                ranges[:last],
                valid[:last],
                occluded[:last],
            )
            if fired >= 0:
                yield self.scan_block(
                    nominal["centroid"][fired + 1, 0], nominal["heading"][fired + 1, 0]
                )
                rearm_at = float(end_distance[fired]) + self.robots.rearm_m
                pending = None
                reference = None
            first += last

    def scan_block(self, centroid: NDArray[np.float64], heading: float) -> dict[str, NDArray[Any]]:
        """The 360-degree turn in place that starts at this centroid and travel heading."""
        m = self.scan_cycles
        swept = np.minimum(np.arange(m * self.samples) * self.dt * self.rate, 2 * math.pi)
        positions, _ = self.robot_poses(centroid[None, :], np.array([heading]))
        positions = np.broadcast_to(positions, (m * self.samples, self.n, 2)).reshape(
            m, self.samples, self.n, 2
        )
        headings = np.broadcast_to(
            (heading + swept).reshape(m, self.samples, 1), (m, self.samples, self.n)
        ).copy()
        ranges, valid, occluded = self.sense(np.array(positions), headings)
        return self.emit(
            np.array(positions),
            headings,
            np.broadcast_to(centroid, (m, self.samples, 2)),
            np.full((m, self.samples), heading),
            np.full((m, self.samples), SCAN),
            np.zeros(m, dtype=np.int8),
            ranges,
            valid,
            occluded,
        )

    def emit(
        self,
        positions: NDArray[np.float64],
        headings: NDArray[np.float64],
        centroid: NDArray[np.float64],
        travel: NDArray[np.float64],
        mode: NDArray[np.int64],
        trigger: NDArray[np.int8],
        ranges: NDArray[np.float64],
        valid: NDArray[np.bool_],
        occluded: NDArray[np.bool_],
    ) -> dict[str, NDArray[Any]]:
        """Turn a block of sampled cycles into the run's arrays (believed poses added)."""
        m = positions.shape[0]
        index = self.emitted + np.arange(m)
        self.emitted += m
        time = index * self.cycle
        sample_time = time[:, None] + np.arange(self.samples)[None, :] * self.dt
        true_pose = np.concatenate([positions, headings[..., None]], axis=-1)
        believed = true_pose.copy()
        flat_positions = positions.reshape(-1, self.n, 2)
        drift = self.robots.odometry_drift_m_per_sqrt_m
        for i, gen in enumerate(self.gens):
            if not self.noise:
                continue
            if drift > 0.0 and flat_positions.shape[0]:
                previous = (
                    flat_positions[:1, i]
                    if self.last_position is None
                    else (self.last_position[None, i])
                )
                moved = np.diff(np.concatenate([previous, flat_positions[:, i]]), axis=0)
                length = np.hypot(moved[:, 0], moved[:, 1])
                steps = gen.standard_normal((length.size, 2)) * drift * np.sqrt(length)[:, None]
                error = self.odometry_error[i] + np.cumsum(steps, axis=0)
                self.odometry_error[i] = error[-1]
                believed[..., i, :2] += error.reshape(m, self.samples, 2)
            compass = gen.standard_normal((m, self.samples))
            believed[..., i, 2] += math.radians(self.sensor.compass_sigma_deg) * compass
        if flat_positions.shape[0]:
            self.last_position = flat_positions[-1].copy()
        believed[..., 2] = wrap_angle(believed[..., 2])
        true_pose[..., 2] = wrap_angle(true_pose[..., 2])
        start = centroid[:, 0]
        cells = self.scenario.grid.cells_at(start)
        rows, cols = self.pattern_grid.shape
        inside = (cells[:, 0] >= 0) & (cells[:, 0] < rows) & (cells[:, 1] >= 0)
        inside &= cells[:, 1] < cols
        truth = np.full(m, "", dtype="<U6")
        truth[inside] = self.pattern_grid[cells[inside, 0], cells[inside, 1]]
        block_mode = np.where(np.all(mode == DRIVE, axis=1), DRIVE, mode.max(axis=1))
        block_mode = np.where(np.any(mode == PIVOT, axis=1), PIVOT, block_mode)
        return {
            "time_s": time.astype(float),
            "mode": block_mode.astype(np.int8),
            "trigger": trigger.astype(np.int8),
            "centroid_m": np.array(start, dtype=float),
            "travel_heading_rad": wrap_angle(travel[:, 0]),
            "truth": truth,
            "sample_time_s": sample_time,
            "true_pose": true_pose,
            "believed_pose": believed,
            "ranges_m": ranges,
            "valid": valid,
            "occluded": occluded,
        }

    def metadata(self) -> dict[str, Any]:
        entropy = self.seed_entropy
        return {
            "format": _FORMAT,
            "version": _FORMAT_VERSION,
            "scenario_text": self.scenario.to_toml(),
            "source": self.scenario.source,
            "name": self.scenario.name,
            "robots": self.n,
            "seed_entropy": str(entropy) if entropy is not None else None,
            "noise": self.noise,
        }


def _prepare(scenario: Scenario, robots: int | None) -> Scenario:
    if robots is not None and robots != scenario.robots.count:
        return scenario.with_robots(robots)
    return scenario


def simulate(
    scenario: Scenario,
    *,
    seed: int | np.random.SeedSequence | None = 0,
    robots: int | None = None,
    noise: bool = True,
) -> Iterator[Step]:
    """Run a scenario, yielding one :class:`Step` per high-level cycle as it is made.

    Parameters
    ----------
    scenario : Scenario
        From :func:`~tbmap.sim.load_scenario`.
    seed : int or SeedSequence or None
        Root of the per-robot generators (``SeedSequence(seed).spawn(N)``).
    robots : int, optional
        Team size instead of the scenario's (default mountings).
    noise : bool
        False: exact ranges, no outliers, exact compass and odometry.

    Yields
    ------
    Step

    Examples
    --------
    >>> from tbmap.sim.config import Scenario
    >>> from tbmap.sim.grid import GridMap
    >>> grid = GridMap.from_text("#####\\n#...#\\n#####")
    >>> steps = list(simulate(Scenario("d", grid, [(1, 1), (1, 2), (1, 3)]), noise=False))
    >>> steps[0].truth, steps[0].mode, len(steps[0].scans), len(steps[0].scans[0])
    ('D:E', 'drive', 2, 5)
    >>> sorted({step.truth for step in steps if step.turning})
    ['D:W']
    """
    engine = _Engine(_prepare(scenario, robots), seed, noise)
    offset = 0
    for block in engine.blocks():
        part = SimulationRun(**block, angles_rad=engine.body, metadata={})
        for c in range(len(part)):
            yield part._make_step(c, offset + c)
        offset += len(part)


def run_simulation(
    scenario: Scenario,
    *,
    seed: int | np.random.SeedSequence | None = 0,
    robots: int | None = None,
    noise: bool = True,
) -> SimulationRun:
    """Run a scenario and return the whole run as arrays (see :func:`simulate`).

    ``list(run_simulation(s, seed=k).steps()) == list(simulate(s, seed=k))``.
    """
    engine = _Engine(_prepare(scenario, robots), seed, noise)
    blocks = list(engine.blocks())
    arrays = {name: np.concatenate([b[name] for b in blocks]) for name in _ARRAYS}
    return SimulationRun(**arrays, angles_rad=engine.body, metadata=engine.metadata())


def save_run(run: SimulationRun, path: str | Path) -> Path:
    """Write a run to a compressed ``.npz`` file and return its path.

    The file holds every array of :class:`SimulationRun` under its name plus
    ``metadata``, a JSON string (format ``tbmap-sim-run``, version, the scenario's TOML
    text, its source, team size, seed entropy, noise switch). :func:`load_run` reads it.
    """
    path = Path(path)
    arrays = {name: getattr(run, name) for name in (*_ARRAYS, "angles_rad")}
    meta = dict(run.metadata)
    meta.setdefault("format", _FORMAT)
    meta.setdefault("version", _FORMAT_VERSION)
    with path.open("wb") as handle:
        np.savez_compressed(handle, metadata=np.array(json.dumps(meta)), **arrays)
    return path


def load_run(path: str | Path) -> SimulationRun:
    """Read a run written by :func:`save_run`.

    Raises
    ------
    ScanError
        When the file is not a readable run file.
    """
    path = Path(path)
    try:
        with path.open("rb") as handle:
            data = np.load(handle, allow_pickle=False)
            if not isinstance(data, np.lib.npyio.NpzFile):
                msg = "a single array, not an .npz archive"
                raise ValueError(msg)
            with data:
                meta = json.loads(str(data["metadata"][()]))
                arrays = {name: np.array(data[name]) for name in (*_ARRAYS, "angles_rad")}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        msg = f"{path}: not a tbmap simulation run: {exc}"
        raise ScanError(msg) from exc
    if not isinstance(meta, dict) or meta.get("format") != _FORMAT:
        found = meta.get("format") if isinstance(meta, dict) else None
        msg = f"{path}: not a tbmap simulation run (format {found!r})"
        raise ScanError(msg)
    return SimulationRun(**arrays, metadata=meta)
