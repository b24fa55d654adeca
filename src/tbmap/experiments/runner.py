"""The end-to-end run: simulate, perceive, assign, fuse, decide, map (paper section V).

:func:`run_scenario` drives a team through a scenario and, at every extraction (every
``period_s`` seconds and at the end of every 360-degree turn), has each robot build its
local map, extract labelled features, assign on the oriented and the type frame; the team
fuses over its radio graph and decides jointly and in two steps. The topological map is
built from the per-step estimates and compared with the ground truth.
"""

from __future__ import annotations

import bisect
import dataclasses
import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import networkx as nx
import numpy as np

from tbmap.belief import MassFunction
from tbmap.errors import TbmapError
from tbmap.evidence import (
    TeamDecision,
    assign,
    assign_step_two,
    candidate_types,
    joint_decision,
    two_step_decision,
)
from tbmap.experiments.metrics import Accuracy, StepTruth, error_phases, score, step_truth
from tbmap.fusion import communication_graph, fuse, fuse_two_step
from tbmap.perception import Extraction, LocalMapParams, PerceptionParams, build_local_map, extract
from tbmap.scan import Scan
from tbmap.sim import MODES, EvidenceConfig, Scenario, SimulationRun, run_simulation
from tbmap.topomap import (
    Place,
    PlaceComparison,
    TopologicalMap,
    build_map,
    compare_places,
    find_places,
)

__all__ = [
    "RunResult",
    "StepRecord",
    "evidence_params",
    "extraction_cycles",
    "extraction_time_s",
    "observe",
    "run_scenario",
]

logger = logging.getLogger(__name__)

Decision = Literal["both", "joint", "two-step"]
MapFrom = Literal["joint", "two-step"]
Progress = Callable[[int, int], None]
_SCAN = MODES.index("scan")


@dataclass(frozen=True, slots=True)
class StepRecord:
    """What the team perceived and decided at one extraction.

    Attributes
    ----------
    index : int
        Extraction number, from 0.
    cycle : int
        The simulation cycle of the extraction.
    time_s : float
    x_m, y_m, heading_rad : float
        The formation's centroid and direction of travel, world frame.
    truth : str or None
        Ground-truth oriented pattern under the centroid.
    kind : str
        ``"scored"``, ``"transition"`` or ``"none"`` (SPEC section 11).
    turning : bool
        Whether the team was in a 360-degree turn.
    labels : tuple of frozenset of str
        Each robot's extracted labels.
    quality : tuple of float
        Each robot's extraction quality.
    assignments : tuple of MassFunction
        Each robot's oriented assignment.
    type_assignments : tuple of MassFunction
        Each robot's type-frame assignment.
    joint : TeamDecision or None
        Robot 0's joint decision (``None`` if not asked for).
    two_step : TeamDecision or None
        Robot 0's two-step decision (``None`` if not asked for).
    agree_joint, agree_two_step : bool
        Whether every robot reached robot 0's estimate.
    bytes_joint, bytes_two_step : int
        The team's bytes sent for each procedure at this step.
    """

    index: int
    cycle: int
    time_s: float
    x_m: float
    y_m: float
    heading_rad: float
    truth: str | None
    kind: str
    turning: bool
    labels: tuple[frozenset[str], ...]
    quality: tuple[float, ...]
    assignments: tuple[MassFunction, ...]
    type_assignments: tuple[MassFunction, ...]
    joint: TeamDecision | None
    two_step: TeamDecision | None
    agree_joint: bool
    agree_two_step: bool
    bytes_joint: int
    bytes_two_step: int

    @property
    def estimate_joint(self) -> str | None:
        """The joint oriented estimate (``None``: ambiguous or not run)."""
        return None if self.joint is None else self.joint.oriented_estimate

    @property
    def estimate_two_step(self) -> str | None:
        """The two-step oriented estimate (``None``: ambiguous or not run)."""
        return None if self.two_step is None else self.two_step.oriented_estimate

    @property
    def estimate_type(self) -> str | None:
        """Step 1's type estimate (two-step), else the joint decision's type."""
        chosen = self.two_step if self.two_step is not None else self.joint
        return None if chosen is None else chosen.type_estimate

    @property
    def conflict(self) -> float:
        """m(empty) of the joint combination (else step 1's)."""
        chosen = self.joint if self.joint is not None else self.two_step
        return float("nan") if chosen is None else chosen.conflict

    @property
    def conflict_type(self) -> float:
        """m(empty) of step 1's type-frame combination (NaN if two-step did not run)."""
        return float("nan") if self.two_step is None else self.two_step.types.conflict


@dataclass(frozen=True, slots=True, eq=False)
class RunResult:
    """A whole run: its steps, scores and topological map.

    Attributes
    ----------
    scenario : Scenario
        The scenario as run (team size applied).
    seed : int
    noise : bool
    strategy : str
    records : tuple of StepRecord
    truth : StepTruth
        Ground truth and scoring kind of each record.
    accuracy_type, accuracy_oriented, accuracy_two_step : Accuracy
        Step 1's type estimate, the joint and the two-step oriented estimates.
    true_places, places : tuple of Place
        The route's true place sequence, and the places the estimates make.
    topomap : TopologicalMap
    comparison : PlaceComparison
    simulation : SimulationRun
        The simulated run the records were made from.
    elapsed_s : dict of str to float
        Wall time of each phase (``simulate``, ``perceive``, ``fuse``, ``total``).
    perception : PerceptionParams
        The perception thresholds the robots used.
    local_map : LocalMapParams
        The local-map window the robots used.
    map_from : {"two-step", "joint"}
        Which oriented estimate the places were found in.
    """

    scenario: Scenario
    seed: int
    noise: bool
    strategy: str
    records: tuple[StepRecord, ...]
    truth: StepTruth
    accuracy_type: Accuracy
    accuracy_oriented: Accuracy
    accuracy_two_step: Accuracy
    true_places: tuple[Place, ...]
    places: tuple[Place, ...]
    topomap: TopologicalMap
    comparison: PlaceComparison
    simulation: SimulationRun
    elapsed_s: dict[str, float]
    perception: PerceptionParams = field(default_factory=PerceptionParams)
    local_map: LocalMapParams = field(default_factory=LocalMapParams)
    map_from: MapFrom = "two-step"

    @property
    def robots(self) -> int:
        """Team size."""
        return self.scenario.robots.count

    def summary(self) -> dict[str, Any]:
        """Return the run's figures as a JSON-ready dict (``summary.json``)."""
        records = self.records
        conflicts = [r.conflict for r in records if not math.isnan(r.conflict)]
        bytes_per_step = [r.bytes_joint + r.bytes_two_step for r in records]
        return {
            "scenario": self.scenario.name,
            "robots": self.robots,
            "seed": self.seed,
            "noise": self.noise,
            "strategy": self.strategy,
            "steps": len(records),
            "scored_steps": self.accuracy_oriented.scored,
            "transition_steps": self.accuracy_oriented.transition,
            "accuracy_type": _finite(self.accuracy_type.accuracy),
            "accuracy_oriented": _finite(self.accuracy_oriented.accuracy),
            "accuracy_two_step": _finite(self.accuracy_two_step.accuracy),
            "transition_as_corridor": self.accuracy_oriented.transition_as_corridor,
            "transition_as_neighbour": self.accuracy_oriented.transition_as_neighbour,
            "mean_conflict": _finite(float(np.mean(conflicts))) if conflicts else None,
            "bytes_per_step": _finite(float(np.mean(bytes_per_step))) if records else None,
            "bytes_per_step_joint": _finite(float(np.mean([r.bytes_joint for r in records])))
            if records
            else None,
            "bytes_per_step_two_step": _finite(float(np.mean([r.bytes_two_step for r in records])))
            if records
            else None,
            **{
                f"wrong_{phase}": count
                for phase, count in error_phases(
                    self.truth,
                    [r.estimate_joint for r in records],
                    [r.turning for r in records],
                ).items()
            },
            "places_true": self.comparison.true,
            "places_found": self.comparison.found,
            "places_correct": self.comparison.correct,
            "places_exact": self.comparison.exact,
            "true_places": [p.pattern for p in self.true_places],
            "found_places": [p.pattern for p in self.places],
            "places_from": self.map_from,
            "confusion_oriented": self.accuracy_oriented.confusion,
            "confusion_type": self.accuracy_type.confusion,
            "elapsed_s": {k: round(v, 3) for k, v in self.elapsed_s.items()},
        }


def _finite(value: float) -> float | None:
    return None if math.isnan(value) else value


def extraction_cycles(simulation: SimulationRun, period_s: float = 1.0) -> list[int]:
    """Cycles at which the team extracts: every ``period_s`` and at the end of every turn.

    A 360-degree turn restarts the clock: its first extraction is the one whose data end
    ``period_s`` after the turn began (45 degrees swept at 45 deg/s: every gap between a
    team's rays, 45 degrees apart, filled once), not whatever fraction of a period the
    drive's clock had left (0.2 s in, 9 degrees, nothing new seen). An extraction's data
    end with its cycle.
    """
    times = simulation.time_s
    cycle_s = simulation.cycle_s
    scanning = simulation.mode == _SCAN
    starts = scanning & ~np.concatenate([[False], scanning[:-1]])
    chosen: set[int] = set()
    next_t = times[0] + period_s
    for c, t in enumerate(times.tolist()):
        if starts[c]:
            next_t = t + period_s - cycle_s
        if t + 1e-9 >= next_t:
            chosen.add(c)
            next_t += period_s * max(1, math.floor((t - next_t) / period_s + 1e-9) + 1)
    ends = np.flatnonzero(scanning[:-1] & ~scanning[1:])
    chosen.update(int(c) for c in ends)
    if scanning[-1]:
        chosen.add(len(times) - 1)
    return sorted(chosen)


def extraction_time_s(simulation: SimulationRun, cycle: int) -> float:
    """Time of an extraction at ``cycle``: its last sample (a hair before the cycle ends)."""
    return float(simulation.time_s[cycle]) + simulation.cycle_s - 1e-6


def observe(
    scans: Sequence[Scan],
    scan_times: Sequence[float],
    end_s: float,
    *,
    local_map: LocalMapParams,
    perception: PerceptionParams,
) -> Extraction:
    """Return what one robot extracts from its scans up to ``end_s``.

    Parameters
    ----------
    scans : sequence of Scan
        One robot's scans in time order; ``scan_times`` are their times, seconds.
    end_s : float
        The extraction's time: scans after it are not used.
    local_map, perception
        The local map's window and the extraction's thresholds.

    Returns
    -------
    Extraction
        Empty (no labels, quality 0) when no scan falls in the window.
    """
    lo = bisect.bisect_left(scan_times, end_s - local_map.max_window_s)
    hi = bisect.bisect_right(scan_times, end_s + 1e-9)
    window = list(scans[lo:hi])
    if not window:
        return Extraction.empty()
    local = build_local_map(window, params=local_map)
    return extract(local.points_m, params=perception)


def evidence_params(evidence: EvidenceConfig) -> dict[str, Any]:
    """Return the keyword arguments of :func:`tbmap.evidence.assign` a scenario sets."""
    quality: Literal["auto"] | None = "auto" if evidence.zeta_from_quality else None
    return {
        "eta": evidence.eta,
        "zeta": evidence.zeta,
        "quality": quality,
        "zeta_min": evidence.zeta_min,
        "zeta_max": evidence.zeta_max,
        "min_width_m": evidence.min_width_m,
    }


def run_scenario(
    scenario: Scenario,
    *,
    robots: int | None = None,
    seed: int = 0,
    noise: bool = True,
    strategy: str | None = None,
    decision: Decision = "both",
    map_from: MapFrom | None = None,
    period_s: float = 1.0,
    perception: PerceptionParams | None = None,
    local_map: LocalMapParams | None = None,
    reach_m: float = 1.3,
    min_steps: int = 2,
    progress: Progress | None = None,
) -> RunResult:
    """Run a scenario end to end and score it.

    Parameters
    ----------
    scenario : Scenario
        From :func:`tbmap.sim.load_scenario`; its ``[evidence]`` and ``[fusion]`` tables
        set the assignment and the channel.
    robots : int, optional
        Team size instead of the scenario's (``1``: the single-robot baseline).
    seed : int
        Root of every random draw (sensing, radio losses).
    noise : bool
        False: exact sensors (SPEC section 10's noise-free runs).
    strategy : {"broadcast", "flooding", "consensus"}, optional
        Instead of the scenario's ``fusion.strategy``.
    decision : {"both", "joint", "two-step"}
        Which decision procedures to run.
    map_from : {"joint", "two-step"}, optional
        Which oriented estimate the topological map is built from; default the two-step
        one (the paper's procedure, and the replay's) when it is decided, else the
        joint one: the joint decision's short wrong places at half-seen crossings made
        fewer maps exact (measured in the README, Topological map and experiments).
    period_s : float
        Extraction period, seconds (default 1 s); extractions also happen at the end of
        every 360-degree turn.
    perception, local_map : optional
        Perception thresholds and the local map's window.
    reach_m : float
        Transition distance of SPEC section 11 (1.3 m).
    min_steps : int
        Fewest consecutive equal estimates that make a place (2).
    progress : callable (done, total), optional
        Called after every extraction.

    Returns
    -------
    RunResult
    """
    if robots is not None:
        if isinstance(robots, bool) or not isinstance(robots, int) or robots < 1:
            msg = f"robots must be a positive integer, got {robots!r}"
            raise TbmapError(msg)
        if robots != scenario.robots.count:
            scenario = scenario.with_robots(robots)
    if strategy is not None:
        scenario = dataclasses.replace(
            scenario, fusion=dataclasses.replace(scenario.fusion, strategy=strategy)
        )
    if decision not in ("both", "joint", "two-step"):
        msg = f"decision must be 'both', 'joint' or 'two-step', got {decision!r}"
        raise TbmapError(msg)
    if map_from is None:
        map_from = "joint" if decision == "joint" else "two-step"
    if map_from not in ("joint", "two-step") or (decision != "both" and map_from != decision):
        msg = f"map_from={map_from!r} needs that decision to run (decision={decision!r})"
        raise TbmapError(msg)
    if not (math.isfinite(period_s) and period_s > 0.0):
        msg = f"period_s must be a positive number of seconds, got {period_s!r}"
        raise TbmapError(msg)
    perception = perception or PerceptionParams()
    local_map = local_map or LocalMapParams()
    started = time.perf_counter()
    simulation = run_simulation(scenario, seed=seed, noise=noise)
    simulated = time.perf_counter()
    count = scenario.robots.count
    scans = [simulation.scans_of(i) for i in range(count)]
    scan_times = [[s.time_s for s in robot_scans] for robot_scans in scans]
    cycles = extraction_cycles(simulation, period_s)
    centroids = simulation.centroid_m[cycles]
    truth = step_truth(scenario.grid, centroids, reach_m=reach_m)
    params = evidence_params(scenario.evidence)
    fusion = scenario.fusion
    channel_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(count + 1)[-1])
    records: list[StepRecord] = []
    fuse_s = 0.0
    for index, cycle in enumerate(cycles):
        t = extraction_time_s(simulation, cycle)
        extractions: list[Extraction] = []
        for i in range(count):
            extractions.append(
                observe(scans[i], scan_times[i], t, local_map=local_map, perception=perception)
            )
        oriented = [assign(e, frame="oriented", **params) for e in extractions]
        types = [assign(e, frame="type", **params) for e in extractions]
        positions = simulation.true_pose[cycle, 0, :, :2]
        graph = communication_graph(
            fusion.graph, count=count, positions_m=positions, range_m=fusion.range_m
        )
        tick = time.perf_counter()
        joint = two = None
        agree_joint = agree_two = True
        bytes_joint = bytes_two = 0
        common: dict[str, Any] = {
            "strategy": fusion.strategy,
            "rounds": fusion.rounds,
            "loss": fusion.loss,
        }
        if decision in ("both", "joint"):
            fused = fuse(oriented, graph, rng=channel_rng, track_error=False, **common)
            decisions = [joint_decision(m) for m in fused.per_robot]
            joint = decisions[0]
            agree_joint = all(d.oriented_estimate == joint.oriented_estimate for d in decisions)
            bytes_joint = int(fused.bytes_sent.sum())
        if decision in ("both", "two-step"):
            two, agree_two, bytes_two = _two_step(
                extractions, types, graph, channel_rng, common, params
            )
        fuse_s += time.perf_counter() - tick
        records.append(
            StepRecord(
                index=index,
                cycle=int(cycle),
                time_s=float(simulation.time_s[cycle]),
                x_m=float(centroids[index, 0]),
                y_m=float(centroids[index, 1]),
                heading_rad=float(simulation.travel_heading_rad[cycle]),
                truth=truth.truth[index],
                kind=truth.kind[index],
                turning=bool(simulation.mode[cycle] == _SCAN),
                labels=tuple(e.labels for e in extractions),
                quality=tuple(e.quality for e in extractions),
                assignments=tuple(oriented),
                type_assignments=tuple(types),
                joint=joint,
                two_step=two,
                agree_joint=agree_joint,
                agree_two_step=agree_two,
                bytes_joint=bytes_joint,
                bytes_two_step=bytes_two,
            )
        )
        if progress is not None:
            progress(index + 1, len(cycles))
    estimates_joint = [r.estimate_joint for r in records]
    estimates_two = [r.estimate_two_step for r in records]
    accuracy_oriented = score(truth, estimates_joint)
    accuracy_two = score(truth, estimates_two)
    accuracy_type = score(truth, [r.estimate_type for r in records], level="type")
    times = [r.time_s for r in records]
    positions_m = np.array([[r.x_m, r.y_m] for r in records]).reshape(-1, 2)
    chosen = estimates_joint if map_from == "joint" else estimates_two
    places = find_places(chosen, times_s=times, positions_m=positions_m, min_steps=min_steps)
    true_places = find_places(
        list(truth.truth), times_s=times, positions_m=positions_m, min_steps=1
    )
    topo = build_map(places, merge_radius_m=scenario.grid.cell_m)
    comparison = compare_places(true_places, places)
    finished = time.perf_counter()
    elapsed = {
        "simulate": simulated - started,
        "perceive": finished - simulated - fuse_s,
        "fuse": fuse_s,
        "total": finished - started,
    }
    return RunResult(
        scenario=scenario,
        seed=seed,
        noise=noise,
        strategy=fusion.strategy,
        records=tuple(records),
        truth=truth,
        accuracy_type=accuracy_type,
        accuracy_oriented=accuracy_oriented,
        accuracy_two_step=accuracy_two,
        true_places=true_places,
        places=places,
        topomap=topo,
        comparison=comparison,
        simulation=simulation,
        elapsed_s=elapsed,
        perception=perception,
        local_map=local_map,
        map_from=map_from,
    )


def _two_step(
    extractions: Sequence[Extraction],
    types: Sequence[MassFunction],
    graph: nx.Graph,
    rng: np.random.Generator,
    common: dict[str, Any],
    params: dict[str, Any],
) -> tuple[TeamDecision, bool, int]:
    def step_two(robot: int, combined: MassFunction) -> MassFunction | None:
        chosen = candidate_types(combined)
        if not chosen:  # total conflict at step 1 (zeta = 0): nothing to orient
            return None
        return assign_step_two(extractions[robot], chosen, **params)

    result = fuse_two_step(types, step_two, graph, rng=rng, track_error=False, **common)
    decisions = [
        two_step_decision(result.first.per_robot[i], result.per_robot[i]) for i in range(len(types))
    ]
    first = decisions[0]
    agree = all(d.oriented_estimate == first.oriented_estimate for d in decisions)
    return first, agree, result.total_bytes
