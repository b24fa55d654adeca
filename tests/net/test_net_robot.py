"""A robot's loop over the in-memory transport: equality with the in-process run, faults."""

from __future__ import annotations

import functools
import random
import threading
from collections.abc import Callable
from pathlib import Path

import pytest

from tbmap.experiments.runner import RunResult, evidence_params, run_scenario
from tbmap.net.messages import BbaMessage, sign
from tbmap.net.robot import (
    MemoryBus,
    PlannedStep,
    RobotRun,
    Timing,
    plan_robot,
    run_robot,
    write_robot_run,
)
from tbmap.sim import Scenario, load_scenario

ROOT = Path(__file__).resolve().parents[2]
KEY = b"unit-test-key"
SEED = 3
FAST = Timing(join_timeout_s=10.0, step_timeout_s=5.0, absent_wait_s=0.0, linger_s=0.5)


@functools.cache
def scenario() -> Scenario:
    return load_scenario(ROOT / "scenarios" / "paper-3-l-turn.toml")


@functools.cache
def reference() -> RunResult:
    return run_scenario(scenario(), seed=SEED)


@functools.cache
def plans() -> tuple[tuple[PlannedStep, ...], ...]:
    return tuple(plan_robot(scenario(), i, seed=SEED) for i in range(2))


def run_team(
    bus: MemoryBus,
    *,
    robots: tuple[int, ...] = (0, 1),
    steps: Callable[[int], tuple[PlannedStep, ...]] = lambda i: plans()[i],
    timing: Timing = FAST,
) -> dict[int, RobotRun]:
    results: dict[int, RobotRun] = {}
    errors: list[BaseException] = []
    transports = {i: bus.transport(i) for i in robots}

    def work(i: int) -> None:
        try:
            results[i] = run_robot(
                steps(i),
                transport=transports[i],
                key=KEY,
                team="red",
                robot=i,
                count=2,
                evidence=evidence_params(scenario().evidence),
                timing=timing,
            )
        except BaseException as exc:  # reported below, in the test's thread
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(i,), daemon=True) for i in robots]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60.0)
    assert not any(t.is_alive() for t in threads), "a robot hung"
    assert not errors, errors
    return results


def assert_equal_to_reference(run: RobotRun) -> None:
    ref = reference().records
    assert len(run.steps) == len(ref)
    assert [s.estimate_joint for s in run.steps] == [r.estimate_joint for r in ref]
    assert [s.estimate_two_step for s in run.steps] == [r.estimate_two_step for r in ref]
    assert [s.estimate_type for s in run.steps] == [r.estimate_type for r in ref]
    assert all(not s.missing for s in run.steps)


def test_plans_are_the_runner_assignments() -> None:
    for i in range(2):
        assert [p.oriented for p in plans()[i]] == [r.assignments[i] for r in reference().records]
        assert [p.types for p in plans()[i]] == [r.type_assignments[i] for r in reference().records]


def test_a_lossless_team_decides_as_the_in_process_run(tmp_path: Path) -> None:
    runs = run_team(MemoryBus())
    for i in range(2):
        assert_equal_to_reference(runs[i])
        # A robot delayed past the resend period (a loaded machine) resends: a harmless
        # duplicate, counted and not combined.
        assert set(runs[i].rejected) <= {"duplicate"}
    paths = write_robot_run(runs[0], tmp_path, scenario=scenario())
    text = paths["steps"].read_text()
    assert text.splitlines()[0].endswith("missing,latency_s,bytes_sent")
    assert len(text.splitlines()) == len(reference().records) + 1
    assert '"steps_with_missing": 0' in paths["summary"].read_text()


def test_duplicates_and_reordering_change_nothing() -> None:
    rng = random.Random(7)
    held: dict[int, list[bytes]] = {0: [], 1: []}
    lock = threading.Lock()

    def fault(sender: int, data: bytes) -> list[bytes]:
        # Every message twice; one in three held back and released after the sender's next.
        with lock:
            out = list(held[sender])
            held[sender].clear()
            if rng.random() < 1 / 3:
                held[sender].append(data)
                return out
            return [data, data, *out]

    runs = run_team(MemoryBus(fault))
    for i in range(2):
        assert_equal_to_reference(runs[i])
        assert runs[i].rejected.get("duplicate", 0) > 0
        assert set(runs[i].rejected) <= {"duplicate"}


def test_lost_messages_are_resent() -> None:
    seen: set[bytes] = set()
    lock = threading.Lock()

    def fault(sender: int, data: bytes) -> list[bytes]:
        # The first publication of every message is lost; its resends get through.
        with lock:
            first = data not in seen
            seen.add(data)
            return [] if first else [data]

    runs = run_team(MemoryBus(fault))
    for i in range(2):
        assert_equal_to_reference(runs[i])


def test_a_robot_that_stops_is_recorded_missing_and_the_other_goes_on() -> None:
    stop_after = 10
    timing = Timing(join_timeout_s=10.0, step_timeout_s=0.3, absent_wait_s=0.0, linger_s=0.05)
    runs = run_team(
        MemoryBus(),
        steps=lambda i: plans()[i] if i == 0 else plans()[i][:stop_after],
        timing=timing,
    )
    survivor = runs[0]
    assert len(survivor.steps) == len(reference().records)
    missing = [s.missing for s in survivor.steps]
    assert all(m == () for m in missing[:stop_after])
    assert all(m == (1,) for m in missing[stop_after:])
    ref = reference().records
    assert [s.estimate_joint for s in survivor.steps[:stop_after]] == [
        r.estimate_joint for r in ref[:stop_after]
    ]


def test_rogue_messages_are_rejected_and_never_combined() -> None:
    bus = MemoryBus()
    rogue = bus.transport(9)
    planned = plans()[0]
    first = planned[0]
    frame_of = BbaMessage(1, "red", 1, 0, 0, 1, first.time_s, 0, [(31, 1.0)])
    from tbmap.fusion.messages import frame_id

    types_id = frame_id(first.types.frame)
    attacks = [
        sign(BbaMessage(1, "red", 1, 1, 0, 1, first.time_s, types_id, [(1, 1.0)]), b"wrong"),
        b"\x00garbage" * 8,
        sign(BbaMessage(1, "red", 1, 1, 0, 1, first.time_s, types_id, [(1, 1.0), (2, 1.0)]), KEY),
        sign(frame_of, KEY),
    ]
    sent = threading.Event()

    def steps(i: int) -> tuple[PlannedStep, ...]:
        if i == 0 and not sent.is_set():
            for data in attacks:
                rogue.publish(data)
            sent.set()
        return plans()[i]

    runs = run_team(bus, steps=steps)
    for i in (0, 1):
        assert_equal_to_reference(runs[i])
    rejected = runs[1].rejected
    assert rejected.get("mac") == 2
    assert rejected.get("mass") == 1
    assert rejected.get("frame") == 1


@pytest.mark.parametrize("bad", [-1.0, float("nan")])
def test_timing_is_checked(bad: float) -> None:
    with pytest.raises(ValueError, match="step_timeout_s"):
        Timing(step_timeout_s=bad)
