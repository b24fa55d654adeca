"""One robot's loop as its own process: sense, assign, publish, wait, combine, decide.

:func:`plan_robot` runs the shared scenario's simulation (deterministic from the seed)
and this robot's perception and evidence for every extraction, as
:func:`tbmap.experiments.runner.run_scenario` does for each robot. :func:`run_robot` then
goes through the steps over a :class:`Transport`: at every step it publishes its oriented
and type assignments, waits for its teammates' up to a deadline, combines what arrived
(conjunctive rule, robots in id order), decides jointly and, for the two-step procedure,
publishes its step-2 assignment over step 1's candidates, waits and combines those. With
every message arriving, this is broadcast fusion on a complete graph: each robot's
decisions equal the in-process run's.

A robot resends its messages of the step it waits on (lost publications before the
links are up), and answers a teammate's message of a step it has passed with its own of
that step, so a slower teammate catches up without waiting for its deadline.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import queue
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from tbmap.belief import MassFunction, conjunctive
from tbmap.evidence import (
    TeamDecision,
    assign,
    assign_step_two,
    candidate_types,
    joint_decision,
    two_step_decision,
)
from tbmap.experiments.metrics import score, step_truth
from tbmap.experiments.outputs import STEP_COLUMNS, step_row
from tbmap.experiments.runner import (
    StepRecord,
    evidence_params,
    extraction_cycles,
    extraction_time_s,
    observe,
)
from tbmap.fusion.messages import frame_id
from tbmap.net.messages import PHASES, VERSION, BbaMessage, Phase, Received, Verifier, sign
from tbmap.perception import Extraction, LocalMapParams, PerceptionParams
from tbmap.sim import MODES, Scenario, run_simulation
from tbmap.topomap import pattern_type

__all__ = [
    "NET_COLUMNS",
    "MemoryBus",
    "MemoryTransport",
    "PlannedStep",
    "RobotRun",
    "RobotStep",
    "Timing",
    "Transport",
    "plan_robot",
    "run_robot",
    "write_robot_run",
]

logger = logging.getLogger(__name__)

_SCAN = MODES.index("scan")
_ANSWERS = 3

NET_COLUMNS = (*STEP_COLUMNS, "missing", "latency_s", "bytes_sent")
"""The columns of a robot's ``steps.csv``: those of ``tbmap run`` (per-robot fields hold
this robot's only; ``agree`` is 1; ``bytes_*`` are the bytes this robot sent), then the
teammates missing at that step (space-separated ids), the wall time from the step's
first publication to its last decision, and this robot's bytes sent at that step."""


class Transport(Protocol):
    """What a robot's loop needs of a network: publish bytes, receive bytes."""

    def publish(self, data: bytes) -> None:
        """Send ``data`` to every teammate (not back to this robot)."""

    def receive(self, timeout_s: float) -> bytes | None:
        """Return the next message that arrived, waiting up to ``timeout_s``; else None."""

    def close(self) -> None:
        """Release the transport's resources."""


class MemoryBus:
    """An in-process network for tests: every publication reaches every other transport.

    ``fault(sender, data) -> list of bytes`` (optional) decides what is delivered for each
    publication: ``[]`` drops it, ``[data, data]`` duplicates it; a fault may also hold
    messages back and release them later (reordering).

    Examples
    --------
    >>> bus = MemoryBus()
    >>> a, b = bus.transport(0), bus.transport(1)
    >>> a.publish(b"hello")
    >>> b.receive(0.1), a.receive(0.0)
    (b'hello', None)
    """

    def __init__(self, fault: Callable[[int, bytes], list[bytes]] | None = None) -> None:
        self._queues: dict[int, queue.SimpleQueue[bytes]] = {}
        self._fault = fault

    def transport(self, robot: int) -> MemoryTransport:
        """Return robot ``robot``'s end of the bus."""
        inbox: queue.SimpleQueue[bytes] = queue.SimpleQueue()
        self._queues[robot] = inbox
        return MemoryTransport(self, robot, inbox)

    def deliver(self, sender: int, data: bytes) -> None:
        """Carry one publication of ``sender`` to every other robot."""
        copies = [data] if self._fault is None else self._fault(sender, data)
        for robot, inbox in list(self._queues.items()):
            if robot != sender:
                for copy in copies:
                    inbox.put(copy)


@dataclass(slots=True)
class MemoryTransport:
    """One robot's end of a :class:`MemoryBus`."""

    bus: MemoryBus
    robot: int
    inbox: queue.SimpleQueue[bytes]

    def publish(self, data: bytes) -> None:
        """Send ``data`` to every other robot of the bus."""
        self.bus.deliver(self.robot, data)

    def receive(self, timeout_s: float) -> bytes | None:
        """Return the next message, waiting up to ``timeout_s``."""
        try:
            return self.inbox.get(timeout=max(timeout_s, 0.0))
        except queue.Empty:
            return None

    def close(self) -> None:
        """Nothing to release."""


@dataclass(frozen=True, slots=True)
class PlannedStep:
    """What one robot perceives and assigns at one extraction, before any message."""

    index: int
    cycle: int
    time_s: float
    x_m: float
    y_m: float
    heading_rad: float
    truth: str | None
    kind: str
    turning: bool
    extraction: Extraction
    oriented: MassFunction
    types: MassFunction


def plan_robot(
    scenario: Scenario,
    robot: int,
    *,
    seed: int = 0,
    noise: bool = True,
    period_s: float = 1.0,
    perception: PerceptionParams | None = None,
    local_map: LocalMapParams | None = None,
    reach_m: float = 1.3,
) -> tuple[PlannedStep, ...]:
    """Return robot ``robot``'s extractions and assignments at every step of a scenario.

    The same simulation, windows and evidence as
    :func:`~tbmap.experiments.runner.run_scenario` with the same arguments.
    """
    count = scenario.robots.count
    if not 0 <= robot < count:
        msg = f"robot id must be in 0..{count - 1} for this scenario, got {robot}"
        raise ValueError(msg)
    perception = perception or PerceptionParams()
    local_map = local_map or LocalMapParams()
    simulation = run_simulation(scenario, seed=seed, noise=noise)
    scans = simulation.scans_of(robot)
    scan_times = [s.time_s for s in scans]
    cycles = extraction_cycles(simulation, period_s)
    centroids = simulation.centroid_m[cycles]
    truth = step_truth(scenario.grid, centroids, reach_m=reach_m)
    params = evidence_params(scenario.evidence)
    steps = []
    for index, cycle in enumerate(cycles):
        t = extraction_time_s(simulation, cycle)
        extraction = observe(scans, scan_times, t, local_map=local_map, perception=perception)
        steps.append(
            PlannedStep(
                index=index,
                cycle=int(cycle),
                time_s=float(simulation.time_s[cycle]),
                x_m=float(centroids[index, 0]),
                y_m=float(centroids[index, 1]),
                heading_rad=float(simulation.travel_heading_rad[cycle]),
                truth=truth.truth[index],
                kind=truth.kind[index],
                turning=bool(simulation.mode[cycle] == _SCAN),
                extraction=extraction,
                oriented=assign(extraction, frame="oriented", **params),
                types=assign(extraction, frame="type", **params),
            )
        )
    return tuple(steps)


@dataclass(frozen=True, slots=True)
class Timing:
    """How long a robot waits.

    Attributes
    ----------
    join_timeout_s : float
        At the first step, how long to wait for every teammate (they start apart).
    step_timeout_s : float
        At later steps, how long to wait for a teammate heard at the previous step.
    absent_wait_s : float
        How long to wait for a teammate missing at the previous step (it may be gone).
    resend_s : float
        Period of resending this step's messages while waiting.
    linger_s : float
        After the last step, how long to keep answering slower teammates.
    pace_s : float
        Least wall time between the starts of two steps (0: as fast as the team can; a
        robot deciding in real time paces at its extraction period).
    """

    join_timeout_s: float = 30.0
    step_timeout_s: float = 2.0
    absent_wait_s: float = 0.05
    resend_s: float = 0.05
    linger_s: float = 0.5
    pace_s: float = 0.0

    def __post_init__(self) -> None:
        for name in self.__slots__:
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                msg = f"{name} must be a non-negative number of seconds, got {value!r}"
                raise ValueError(msg)


@dataclass(frozen=True, slots=True)
class RobotStep:
    """What one robot decided at one step, and whom it missed."""

    planned: PlannedStep
    joint: TeamDecision
    two_step: TeamDecision
    missing: tuple[int, ...]
    latency_s: float
    bytes_sent: int

    @property
    def estimate_joint(self) -> str | None:
        """The joint oriented estimate (``None``: ambiguous)."""
        return self.joint.oriented_estimate

    @property
    def estimate_two_step(self) -> str | None:
        """The two-step oriented estimate (``None``: ambiguous or no candidate)."""
        return self.two_step.oriented_estimate

    @property
    def estimate_type(self) -> str | None:
        """Step 1's type estimate."""
        return self.two_step.type_estimate

    def record(self) -> StepRecord:
        """Return this step as a :class:`~tbmap.experiments.runner.StepRecord` of one robot."""
        p = self.planned
        return StepRecord(
            index=p.index,
            cycle=p.cycle,
            time_s=p.time_s,
            x_m=p.x_m,
            y_m=p.y_m,
            heading_rad=p.heading_rad,
            truth=p.truth,
            kind=p.kind,
            turning=p.turning,
            labels=(p.extraction.labels,),
            quality=(p.extraction.quality,),
            assignments=(p.oriented,),
            type_assignments=(p.types,),
            joint=self.joint,
            two_step=self.two_step,
            agree_joint=True,
            agree_two_step=True,
            bytes_joint=self.bytes_sent,
            bytes_two_step=0,
        )


@dataclass(frozen=True, slots=True)
class RobotRun:
    """A robot's whole run: its steps and what it rejected."""

    team: str
    robot: int
    count: int
    steps: tuple[RobotStep, ...]
    rejected: Mapping[str, int]
    late: int
    elapsed_s: float
    steady_s: float = math.nan
    extra: Mapping[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """Return the run's figures as a JSON-ready dict (``summary.json``)."""
        steps = self.steps
        planned = [s.planned for s in steps]
        truth_kind = [p.kind for p in planned]
        result: dict[str, Any] = dict(self.extra)
        result.update(
            {
                "team": self.team,
                "robot": self.robot,
                "robots": self.count,
                "steps": len(steps),
                "scored_steps": sum(1 for k in truth_kind if k == "scored"),
                "transition_steps": sum(1 for k in truth_kind if k == "transition"),
                "estimates_joint": [s.estimate_joint for s in steps],
                "estimates_two_step": [s.estimate_two_step for s in steps],
                "estimates_type": [s.estimate_type for s in steps],
                "steps_with_missing": sum(1 for s in steps if s.missing),
                "missing": {str(s.planned.index): list(s.missing) for s in steps if s.missing},
                "rejected": dict(sorted(self.rejected.items())),
                "late": self.late,
                "bytes_per_step": float(np.mean([s.bytes_sent for s in steps])) if steps else None,
                "latency_s_median": float(np.median([s.latency_s for s in steps]))
                if steps
                else None,
                "elapsed_s": round(self.elapsed_s, 3),
                "steady_s": None if math.isnan(self.steady_s) else round(self.steady_s, 4),
            }
        )
        return result


class _Loop:
    def __init__(
        self,
        *,
        transport: Transport,
        verifier: Verifier,
        key: bytes,
        robot: int,
        timing: Timing,
        params: Mapping[str, Any],
        clock: Callable[[], float],
    ) -> None:
        self.transport = transport
        self.verifier = verifier
        self.key = key
        self.robot = robot
        self.timing = timing
        self.params = params
        self.clock = clock
        self.count = verifier.count
        self.inbox: dict[tuple[int, int], dict[int, Received]] = {}
        self.sent: dict[tuple[int, int], bytes] = {}
        self.late = 0
        self.answered: dict[tuple[int, int, int], tuple[int, float]] = {}
        self.current = 0
        self.now_s = 0.0

    def publish(self, step: PlannedStep, phase: int, mass: MassFunction) -> int:
        message = BbaMessage(
            VERSION,
            self.verifier.team,
            self.robot,
            step.index * PHASES + phase,
            step.index,
            phase,
            step.time_s,
            frame_id(mass.frame),
            list(zip(mass.masks.tolist(), mass.values.tolist(), strict=True)),
        )
        data = sign(message, self.key)
        self.sent[(step.index, phase)] = data
        self.transport.publish(data)
        return len(data)

    def handle(self, data: bytes) -> None:
        received = self.verifier.check(data, now_s=self.now_s)
        message = self.verifier.duplicate_of if received is None else received.message
        if message is None or message.robot == self.robot:
            return
        if message.step < self.current or received is None:
            # A teammate's late message, or one it sent again: it is still on that step
            # and may lack this robot's message of it. Answer, a few times at most (two
            # robots answering each other's answers would otherwise never stop).
            self.late += received is not None
            key = (message.robot, message.step, message.phase)
            answers, after = self.answered.get(key, (0, -math.inf))
            answer = self.sent.get((message.step, message.phase))
            now = self.clock()
            if answer is not None and answers < _ANSWERS and now >= after:
                self.answered[key] = (answers + 1, now + self.timing.resend_s)
                self.transport.publish(answer)
        if received is None or message.step < self.current:
            return
        self.inbox.setdefault((message.step, message.phase), {})[message.robot] = received

    def wait(self, keys: Sequence[tuple[int, int]], deadlines: Mapping[int, float]) -> set[int]:
        """Wait until every teammate's messages of ``keys`` arrived or its deadline passed."""
        next_resend = self.clock() + self.timing.resend_s
        while True:
            missing = {r for r in deadlines if any(r not in self.inbox.get(k, {}) for k in keys)}
            now = self.clock()
            open_deadlines = [deadlines[r] for r in missing if deadlines[r] > now]
            if not open_deadlines:
                return missing
            if now >= next_resend:
                for k in keys:
                    self.transport.publish(self.sent[k])
                next_resend = now + self.timing.resend_s
            timeout = min(max(open_deadlines), next_resend) - now
            data = self.transport.receive(max(timeout, 0.0))
            if data is not None:
                self.handle(data)

    def linger(self) -> None:
        self.current += 1
        end = self.clock() + self.timing.linger_s
        while (now := self.clock()) < end:
            data = self.transport.receive(end - now)
            if data is not None:
                self.handle(data)

    def gathered(self, key: tuple[int, int], own: MassFunction) -> list[MassFunction]:
        others = self.inbox.get(key, {})
        masses = {r: received.mass for r, received in others.items()}
        masses[self.robot] = own
        return [masses[r] for r in sorted(masses) if masses[r].frame == own.frame]

    def step(self, step: PlannedStep, present: set[int], first: bool) -> RobotStep:
        self.current = step.index
        self.now_s = step.time_s
        teammates = [r for r in range(self.count) if r != self.robot]
        started = self.clock()
        bytes_sent = self.publish(step, Phase.ORIENTED, step.oriented)
        bytes_sent += self.publish(step, Phase.TYPE, step.types)
        for key in [k for k in self.inbox if k[0] < step.index]:
            del self.inbox[key]

        def deadlines() -> dict[int, float]:
            now = self.clock()
            t = self.timing
            wait = {True: t.step_timeout_s, False: t.absent_wait_s}
            return {r: now + (t.join_timeout_s if first else wait[r in present]) for r in teammates}

        keys = [(step.index, Phase.ORIENTED), (step.index, Phase.TYPE)]
        missing = self.wait(keys, deadlines())
        joint = joint_decision(conjunctive(*self.gathered(keys[0], step.oriented)))
        first_step = conjunctive(*self.gathered(keys[1], step.types))
        candidates = candidate_types(first_step)
        # Under total conflict there is nothing to orient; a placeholder over every type
        # keeps teammates from waiting for this robot (as the in-process runner does).
        chosen = candidates or tuple(pattern_type(n) for n in first_step.frame.elements)
        second = assign_step_two(step.extraction, chosen, **self.params)
        bytes_sent += self.publish(step, Phase.STEP_TWO, second)
        heard = [r for r in teammates if r not in missing]
        later = deadlines()
        missing |= self.wait([(step.index, Phase.STEP_TWO)], {r: later[r] for r in heard})
        combined = conjunctive(*self.gathered((step.index, Phase.STEP_TWO), second))
        two = two_step_decision(first_step, combined if candidates else None)
        return RobotStep(
            planned=step,
            joint=joint,
            two_step=two,
            missing=tuple(sorted(missing)),
            latency_s=self.clock() - started,
            bytes_sent=bytes_sent,
        )


def run_robot(
    steps: Sequence[PlannedStep],
    *,
    transport: Transport,
    key: bytes,
    team: str,
    robot: int,
    count: int,
    evidence: Mapping[str, Any],
    timing: Timing | None = None,
    staleness_s: float = 10.0,
    clock: Callable[[], float] = time.monotonic,
    on_step: Callable[[RobotStep], None] | None = None,
    resume: bool = False,
) -> RobotRun:
    """Run one robot's steps over ``transport`` and return what it decided.

    Parameters
    ----------
    steps : sequence of PlannedStep
        From :func:`plan_robot`.
    transport : Transport
        The robot's network end (its messages are not delivered back to it).
    key : bytes
        The team key (HMAC-SHA256).
    team : str
        The team's name (in every message).
    robot, count : int
        This robot's id and the team size.
    evidence : mapping
        The keyword arguments of :func:`~tbmap.evidence.assign_step_two`
        (:func:`~tbmap.experiments.runner.evidence_params` of the scenario).
    timing : Timing, optional
        Deadlines and resend period.
    staleness_s : float
        Messages older than this (step time, seconds) are rejected.
    on_step : callable, optional
        Called with every step's result as soon as it is decided.
    resume : bool
        A robot restarted while its team runs: first listen (up to the join timeout) for
        the teammates' messages, then start one step after the latest they are on; the
        steps before it are not run.

    Returns
    -------
    RobotRun
        Its ``steady_s`` is the wall time from the end of the first step (when the team
        has joined) to the end of the last.
    """
    timing = timing or Timing()
    verifier = Verifier(key=key, team=team, count=count, staleness_s=staleness_s)
    loop = _Loop(
        transport=transport,
        verifier=verifier,
        key=key,
        robot=robot,
        timing=timing,
        params=evidence,
        clock=clock,
    )
    started = clock()
    results: list[RobotStep] = []
    present = {r for r in range(count) if r != robot}
    if resume:
        steps = _resume_from(loop, steps, timing, clock)
    next_start = joined = clock()
    for i, step in enumerate(steps):
        while (now := clock()) < next_start:  # keep answering teammates while pacing
            data = transport.receive(next_start - now)
            if data is not None:
                loop.handle(data)
        next_start = clock() + timing.pace_s
        result = loop.step(step, present, first=i == 0 and not resume)
        results.append(result)
        if result.missing:
            logger.info("step %d: robots %s missing", step.index, list(result.missing))
        present = {r for r in range(count) if r != robot and r not in result.missing}
        if on_step is not None:
            on_step(result)
        if i == 0:
            joined = clock()
    steady_s = clock() - joined if len(results) > 1 else math.nan
    loop.linger()
    if verifier.rejected:
        logger.info("rejected messages: %s", dict(verifier.rejected))
    return RobotRun(
        team=team,
        robot=robot,
        count=count,
        steps=tuple(results),
        rejected=dict(verifier.rejected),
        late=loop.late,
        elapsed_s=clock() - started,
        steady_s=steady_s,
    )


def _resume_from(
    loop: _Loop, steps: Sequence[PlannedStep], timing: Timing, clock: Callable[[], float]
) -> Sequence[PlannedStep]:
    end = clock() + timing.join_timeout_s
    heard_until: float | None = None
    while (now := clock()) < (end if heard_until is None else heard_until):
        data = loop.transport.receive((end if heard_until is None else heard_until) - now)
        if data is not None:
            loop.handle(data)
            if loop.inbox and heard_until is None:
                # The teammates publish every step: a few resend periods hear them all.
                heard_until = clock() + 4 * timing.resend_s
    if not loop.inbox:
        return steps
    # One step ahead of the latest heard: this robot's messages of that step are there
    # before its teammates reach it, so they count it present again.
    latest = max(step for step, _ in loop.inbox) + 1
    logger.info("resuming at step %d", latest)
    return [s for s in steps if s.index >= latest]


def write_robot_run(
    run: RobotRun, out_dir: str | Path, *, scenario: Scenario | None = None
) -> dict[str, Path]:
    """Write a robot's ``steps.csv`` (:data:`NET_COLUMNS`) and ``summary.json``.

    With ``scenario``, the summary also has the accuracies of the robot's estimates.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"steps": out / "steps.csv", "summary": out / "summary.json"}
    with paths["steps"].open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=NET_COLUMNS)
        writer.writeheader()
        for step in run.steps:
            row = step_row(step.record())
            row["missing"] = " ".join(str(r) for r in step.missing)
            row["latency_s"] = f"{step.latency_s:.4f}"
            row["bytes_sent"] = step.bytes_sent
            writer.writerow(row)
    summary = run.summary()
    if scenario is not None and run.steps:
        centroids = np.array([[s.planned.x_m, s.planned.y_m] for s in run.steps])
        truth = step_truth(scenario.grid, centroids)
        for name, estimates, level in (
            ("accuracy_oriented", summary["estimates_joint"], "oriented"),
            ("accuracy_two_step", summary["estimates_two_step"], "oriented"),
            ("accuracy_type", summary["estimates_type"], "type"),
        ):
            value = score(truth, estimates, level=level).accuracy
            summary[name] = None if math.isnan(value) else value
    paths["summary"].write_text(
        json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8"
    )
    return paths
