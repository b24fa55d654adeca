"""Replay a real log through the whole pipeline: a virtual team, perception, evidence, places.

One laser log becomes a team of ``n_robots`` virtual robots that share the log's pose and
split the laser's field of view into complementary sectors (:func:`~tbmap.io.virtual_team`).
At each *step* — the first scan at least ``step_s`` seconds of log time after the previous
step (default 1 s; the corrected Intel log has a scan every few seconds, so there nearly
every scan is a step) — each virtual robot builds its local map from its own sector's scans
(:func:`tbmap.perception.build_local_map`, in the building's frame), extracts labelled
walls and corners (:func:`tbmap.perception.extract`) and assigns its belief
(:func:`tbmap.evidence.assign`, eq. 2-3, zeta from the extraction's quality); the team
broadcasts the assignments over a complete, lossless radio graph
(:func:`tbmap.fusion.fuse`, :func:`tbmap.fusion.fuse_two_step`; ``fusion="conjunctive"``
applies the TBM conjunctive rule, eq. 4, directly: the same combination), and
decides by the joint and the two-step procedures (:func:`tbmap.evidence.joint_decision`,
:func:`tbmap.evidence.two_step_decision`; robot 0's decisions are reported). The two-step
oriented estimates make the places and the topological map
(:func:`tbmap.topomap.find_places`, :func:`tbmap.topomap.build_map`).

The building's axes are estimated once from the log's own walls
(:func:`estimate_building_axis`, which calls :func:`tbmap.perception.estimate_axis_offset`):
labels and patterns are sides of the building, ``N`` being the log frame's +y after a
rotation by the offset. Poses and places stay in the log's frame.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import time
from collections import Counter, deque
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

import networkx as nx
import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from tbmap.belief import MassFunction
from tbmap.errors import ScanError
from tbmap.evidence import (
    TeamDecision,
    assign,
    assign_step_two,
    candidate_types,
    decide_joint,
    decide_two_step,
    joint_decision,
    two_step_decision,
)
from tbmap.fusion import complete_graph, fuse, fuse_two_step
from tbmap.io.sensors import IrParams, SensorName, virtual_team
from tbmap.perception import (
    Extraction,
    LocalMapParams,
    PerceptionParams,
    build_local_map,
    estimate_axis_offset,
    extract,
)
from tbmap.scan import Pose, Scan
from tbmap.topomap import TopologicalMap, build_map, find_places, pattern_type

__all__ = [
    "ReplayConfig",
    "ReplayResult",
    "ReplayStep",
    "estimate_building_axis",
    "replay",
    "scan_map_points",
]

REPLAY_PERCEPTION = PerceptionParams(wall_foot_margin_m=0.3)
"""The perception thresholds of a replay: see :class:`ReplayConfig`."""

REPLAY_LOCAL_MAP = LocalMapParams(near_m=0.75)
"""The local-map window of a replay: see :class:`ReplayConfig`."""

logger = logging.getLogger(__name__)
logger.addHandler(logging.NullHandler())

AMBIGUOUS = "ambiguous"


@dataclass(frozen=True, slots=True)
class ReplayConfig:
    """How a log is replayed.

    Parameters
    ----------
    sensor : {"laser", "ir5"}
        Each virtual robot's sensor: its sector of the laser, or the 5-ray infrared array.
    n_robots : int
        Virtual robots, each with one complementary sector of the field of view (2).
    step_s : float
        Log time between steps, seconds (1.0).
    laser_range_m : float
        The laser sensor's range limit: a local view (3.0 m, two cells of SPEC's grid).
    ir : IrParams
        The infrared array (its noise is off by default: the laser's own noise is real).
    local_map : LocalMapParams
        The local map's window (SPEC: the last 2 s of motion, or the last full turn);
        by default the package's, except ``near_m`` 0.75 m: the simulator's 1.05 m
        follows its turn rule (the team turns 0.45 m into an opening's 1.5 m cell),
        and a logged robot keeps no such rule.
    perception : PerceptionParams
        Perception thresholds; by default the package's, except ``wall_foot_margin_m``
        0.3 m (real corridors have doors: the wall beside the robot often has an opening
        at the foot of the perpendicular; with 0 the Intel ring's bottom corridor gets no
        decision at all, with 0.3 m it is the most frequent estimate there, a test).
    eta, zeta : float
        Evidence parameters (eq. 2); zeta follows each extraction's quality when
        ``quality_zeta`` is set.
    quality_zeta : bool
        Set zeta from the extraction's quality (default True).
    min_steps : int
        Fewest consecutive equal estimates that make a place (2).
    merge_radius_m : float
        A place within this distance of a known node with the same pattern is that node.
    axis_offset_rad : float, optional
        The building-axis offset; default: estimated from the log.
    seed : int
        Seed of the infrared noise.
    fusion : {"broadcast", "conjunctive"}
        How the team combines: :func:`tbmap.fusion.fuse` broadcasting the assignments
        over a complete, lossless radio graph (default; the bytes are counted), or the
        conjunctive rule applied directly (:func:`tbmap.evidence.decide_joint` /
        ``decide_two_step``). Both give the same combination.
    """

    sensor: SensorName = "laser"
    n_robots: int = 2
    step_s: float = 1.0
    laser_range_m: float = 3.0
    ir: IrParams = field(default_factory=IrParams)
    local_map: LocalMapParams = field(default_factory=lambda: REPLAY_LOCAL_MAP)
    perception: PerceptionParams = field(default_factory=lambda: REPLAY_PERCEPTION)
    eta: float = 0.6
    zeta: float = 0.1
    quality_zeta: bool = True
    min_steps: int = 2
    merge_radius_m: float = 1.5
    axis_offset_rad: float | None = None
    seed: int = 0
    fusion: Literal["conjunctive", "broadcast"] = "broadcast"

    def __post_init__(self) -> None:
        if self.fusion not in ("conjunctive", "broadcast"):
            msg = f"fusion must be 'conjunctive' or 'broadcast', got {self.fusion!r}"
            raise ScanError(msg)
        if self.sensor not in ("laser", "ir5"):
            msg = f"sensor must be 'laser' or 'ir5', got {self.sensor!r}"
            raise ScanError(msg)
        if self.n_robots < 1:
            msg = f"n_robots must be >= 1, got {self.n_robots}"
            raise ScanError(msg)
        for name in ("step_s", "laser_range_m", "merge_radius_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                msg = f"ReplayConfig.{name} must be positive and finite, got {value!r}"
                raise ScanError(msg)
        if self.min_steps < 1:
            msg = f"min_steps must be >= 1, got {self.min_steps}"
            raise ScanError(msg)
        if self.axis_offset_rad is not None and not math.isfinite(self.axis_offset_rad):
            msg = f"axis_offset_rad must be finite, got {self.axis_offset_rad!r}"
            raise ScanError(msg)


@dataclass(frozen=True, slots=True)
class ReplayStep:
    """One step of a replay.

    Attributes
    ----------
    index : int
        Step number.
    scan_index : int
        Index of the step's scan in the log, in time order.
    time_s : float
        The scan's time.
    pose : Pose
        The log's pose at the step (log frame).
    labels : tuple of tuple of str
        Each robot's labels (building frame), sorted.
    quality : tuple of float
        Each robot's extraction quality.
    joint, two_step : str or None
        Oriented estimates of the joint and the two-step procedures (None: ambiguous).
    types : str or None
        The two-step procedure's type-level estimate (step 1).
    joint_conflict, two_step_conflict : float
        m(empty) of the joint combination, and of step 1's type-frame combination.
    bytes_sent : int
        Bytes the team broadcast for both procedures at this step.
    """

    index: int
    scan_index: int
    time_s: float
    pose: Pose
    labels: tuple[tuple[str, ...], ...]
    quality: tuple[float, ...]
    joint: str | None
    two_step: str | None
    types: str | None
    joint_conflict: float
    two_step_conflict: float
    bytes_sent: int = 0


@dataclass(frozen=True, slots=True)
class ReplayResult:
    """A replayed log: its steps, the topological map, and what it took."""

    source: str
    config: ReplayConfig
    axis_offset_rad: float
    n_scans: int
    out_of_order: int
    steps: tuple[ReplayStep, ...]
    topomap: TopologicalMap
    seconds: float

    @property
    def scans_per_s(self) -> float:
        """Scans processed per second of wall-clock time."""
        return self.n_scans / self.seconds if self.seconds > 0 else math.inf

    def shares(self, which: Literal["two_step", "joint", "types"] = "two_step") -> dict[str, float]:
        """Return the share of steps per estimated pattern (``"ambiguous"`` for None)."""
        counts = Counter(getattr(step, which) or AMBIGUOUS for step in self.steps)
        total = max(len(self.steps), 1)
        return {name: counts[name] / total for name in sorted(counts)}

    def summary(self) -> dict[str, Any]:
        """Return the run's summary as a JSON-ready dict."""
        config = asdict(self.config)
        for key in ("ir", "local_map", "perception"):
            config.pop(key)
        conflicts = [step.two_step_conflict for step in self.steps]
        return {
            "source": self.source,
            "config": config,
            "axis_offset_rad": self.axis_offset_rad,
            "axis_offset_deg": math.degrees(self.axis_offset_rad),
            "scans": self.n_scans,
            "scans_out_of_order": self.out_of_order,
            "steps": len(self.steps),
            "share_two_step": self.shares("two_step"),
            "share_joint": self.shares("joint"),
            "share_types": self.shares("types"),
            "mean_conflict_two_step": float(np.mean(conflicts)) if conflicts else 0.0,
            "bytes_per_step": float(np.mean([s.bytes_sent for s in self.steps]))
            if self.steps
            else 0.0,
            "places": len(self.topomap.places),
            "nodes": self.topomap.graph.number_of_nodes(),
            "edges": self.topomap.graph.number_of_edges(),
            "seconds": self.seconds,
            "scans_per_s": self.scans_per_s,
        }

    def write(self, out_dir: str | Path) -> None:
        """Write ``steps.csv``, ``summary.json``, ``map.json`` and ``map.graphml``."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        robots = range(self.config.n_robots)
        header = ["step", "scan", "time_s", "x_m", "y_m", "heading_rad"]
        header += [f"labels_r{k}" for k in robots] + [f"quality_r{k}" for k in robots]
        header += ["joint", "joint_conflict", "two_step", "types", "two_step_conflict", "bytes"]
        with (out / "steps.csv").open("w", newline="", encoding="utf-8") as stream:
            writer = csv.writer(stream)
            writer.writerow(header)
            for step in self.steps:
                writer.writerow(
                    [
                        step.index,
                        step.scan_index,
                        f"{step.time_s:.6f}",
                        f"{step.pose.x_m:.4f}",
                        f"{step.pose.y_m:.4f}",
                        f"{step.pose.heading_rad:.5f}",
                        *(" ".join(labels) for labels in step.labels),
                        *(f"{q:.3f}" for q in step.quality),
                        step.joint or AMBIGUOUS,
                        f"{step.joint_conflict:.4f}",
                        step.two_step or AMBIGUOUS,
                        step.types or AMBIGUOUS,
                        f"{step.two_step_conflict:.4f}",
                        step.bytes_sent,
                    ]
                )
        text = json.dumps(self.summary(), indent=2) + "\n"
        (out / "summary.json").write_text(text, encoding="utf-8")
        self.topomap.write_json(out / "map.json")
        self.topomap.write_graphml(out / "map.graphml")


def scan_map_points(
    scans: Sequence[Scan], *, max_range_m: float | None = None, max_points: int | None = None
) -> NDArray[np.float64]:
    """Return the end-points of every usable reading of a log: the map the scans make.

    Parameters
    ----------
    scans : sequence of Scan
    max_range_m : float, optional
        Leave out readings beyond this range.
    max_points : int, optional
        Thin the result to about this many points by an even stride.

    Returns
    -------
    ndarray, shape (N, 2), metres, log frame
    """
    parts = []
    for scan in scans:
        if max_range_m is not None:
            keep = scan.valid & (scan.ranges_m <= max_range_m)
            scan = Scan(scan.time_s, scan.pose, scan.angles_rad, scan.ranges_m, keep)
        parts.append(scan.endpoints())
    points = np.concatenate(parts) if parts else np.zeros((0, 2))
    if max_points is not None and len(points) > max_points:
        points = points[:: math.ceil(len(points) / max_points)]
    return points


def estimate_building_axis(
    scans: Sequence[Scan],
    *,
    max_range_m: float = 4.0,
    max_points: int = 10_000,
    max_lines: int = 30,
) -> float:
    """Estimate the building-axis offset of a log from all its walls.

    The usable end-points within ``max_range_m`` of their scan's pose (near walls are
    measured best), thinned by an even stride to ``max_points``, go to
    :func:`tbmap.perception.estimate_axis_offset` with room for ``max_lines`` Hough lines:
    the smallest rotation, in [-45, 45) degrees, that aligns the dominant wall directions
    with the log frame's axes.

    Parameters
    ----------
    scans : sequence of Scan
    max_range_m : float
        Readings used.
    max_points : int
        Points that vote (the whole Freiburg log has 1.4 million within 4 m).
    max_lines : int
        Lines the Hough transform may find over the whole building.

    Returns
    -------
    float
        Radians, counter-clockwise from the log frame's axes.
    """
    points = scan_map_points(scans, max_range_m=max_range_m, max_points=max_points)
    if len(points) < 2:
        return 0.0
    params = PerceptionParams(
        max_points=max_points, hough_max_points=max_points, max_lines=max_lines
    )
    return float(estimate_axis_offset(points, params=params))


def _team_decisions(
    extractions: Sequence[Extraction], graph: nx.Graph, config: ReplayConfig
) -> tuple[TeamDecision, TeamDecision, int]:
    """Assign, combine across the team, and decide jointly and in two steps.

    Returns robot 0's joint and two-step decisions and the bytes the team sent.
    """
    params: dict[str, Any] = {"eta": config.eta, "zeta": config.zeta}
    if config.quality_zeta:
        params["quality"] = "auto"
    if config.fusion == "conjunctive":
        return decide_joint(extractions, **params), decide_two_step(extractions, **params), 0
    oriented = [assign(e, frame="oriented", **params) for e in extractions]
    types = [assign(e, frame="type", **params) for e in extractions]
    fused = fuse(oriented, graph, strategy="broadcast", track_error=False)
    joint = joint_decision(fused.per_robot[0])
    candidates: dict[int, tuple[str, ...]] = {}

    def step_two(robot: int, combined: MassFunction) -> MassFunction:
        chosen = candidate_types(combined)
        candidates[robot] = chosen
        if not chosen:  # total conflict at step 1: nothing to orient; a vacuous stand-in
            chosen = tuple(pattern_type(name) for name in combined.frame.elements)
        return assign_step_two(extractions[robot], chosen, **params)

    result = fuse_two_step(types, step_two, graph, strategy="broadcast", track_error=False)
    two_step = two_step_decision(
        result.first.per_robot[0], result.per_robot[0] if candidates.get(0) else None
    )
    return joint, two_step, int(fused.bytes_sent.sum()) + int(result.total_bytes)


def replay(
    scans: Sequence[Scan],
    *,
    config: ReplayConfig | None = None,
    source: str = "",
    progress: bool = False,
) -> ReplayResult:
    """Replay a laser log through the pipeline with a virtual team.

    Parameters
    ----------
    scans : sequence of Scan
        The log's scans (one robot: the log's); replayed in time order, so a stamp that
        goes back (real logs have a few) moves its scan into place.
    config : ReplayConfig, optional
        Sensor, team, step, thresholds.
    source : str
        Name of the log, for the summary.
    progress : bool
        Show a progress bar (tqdm, on stderr).

    Returns
    -------
    ReplayResult

    Raises
    ------
    ScanError
        When there is no scan.
    """
    config = config or ReplayConfig()
    if not scans:
        msg = "no scans to replay"
        raise ScanError(msg)
    times = np.array([scan.time_s for scan in scans])
    out_of_order = int(np.sum(np.diff(times) < 0.0))
    if out_of_order:
        # real logs have a few stamps that go back (the Intel log: 4, by up to 0.9 s)
        logger.info("%d scans out of time order: replayed in time order", out_of_order)
        scans = [scans[int(k)] for k in np.argsort(times, kind="stable")]
    started = time.perf_counter()
    offset = config.axis_offset_rad
    if offset is None:
        offset = estimate_building_axis(scans)
    rngs = [
        np.random.default_rng(s) for s in np.random.SeedSequence(config.seed).spawn(config.n_robots)
    ]
    horizon_s = config.local_map.max_window_s
    graph = complete_graph(config.n_robots)
    history: list[deque[Scan]] = [deque() for _ in range(config.n_robots)]
    steps: list[ReplayStep] = []
    next_step_s = -math.inf
    bar = tqdm(
        scans,
        total=len(scans),
        unit="scan",
        disable=not progress,
        desc=Path(source).name or "replay",
    )
    for index, scan in enumerate(bar):
        team = virtual_team(
            scan,
            n_robots=config.n_robots,
            sensor=config.sensor,
            laser_range_m=config.laser_range_m,
            ir_params=config.ir,
            rngs=rngs if config.ir.noise else None,
        )
        for robot, part in enumerate(team):
            queue = history[robot]
            queue.append(part)
            while queue and scan.time_s - queue[0].time_s > horizon_s:
                queue.popleft()
        if scan.time_s < next_step_s:
            continue
        next_step_s = scan.time_s + config.step_s
        extractions = []
        for queue in history:
            local = build_local_map(list(queue), axis_offset_rad=offset, params=config.local_map)
            extractions.append(extract(local.points_m, params=config.perception))
        joint, two_step, sent = _team_decisions(extractions, graph, config)
        steps.append(
            ReplayStep(
                index=len(steps),
                scan_index=index,
                time_s=scan.time_s,
                pose=scan.pose,
                labels=tuple(tuple(sorted(e.labels)) for e in extractions),
                quality=tuple(float(e.quality) for e in extractions),
                joint=joint.oriented_estimate,
                two_step=two_step.oriented_estimate,
                types=two_step.type_estimate,
                joint_conflict=float(joint.conflict),
                two_step_conflict=float(two_step.conflict),
                bytes_sent=sent,
            )
        )
    bar.close()
    places = find_places(
        [step.two_step for step in steps],
        times_s=[step.time_s for step in steps],
        positions_m=[(step.pose.x_m, step.pose.y_m) for step in steps],
        min_steps=config.min_steps,
    )
    topomap = build_map(places, merge_radius_m=config.merge_radius_m)
    seconds = time.perf_counter() - started
    return ReplayResult(
        source=source,
        config=config,
        axis_offset_rad=float(offset),
        n_scans=len(scans),
        out_of_order=out_of_order,
        steps=tuple(steps),
        topomap=topomap,
        seconds=seconds,
    )
