"""What the Zenoh loopback tests share: the scenario, seed, key, budget and reference run."""

from __future__ import annotations

import csv
import functools
import time
from pathlib import Path

from tbmap.experiments.runner import RunResult, run_scenario
from tbmap.net.team import TeamProcesses
from tbmap.sim import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "paper-3-l-turn.toml"
SEED = 3
KEY = b"integration-key"
BUDGET_S = 90.0


@functools.cache
def reference() -> RunResult:
    return run_scenario(load_scenario(SCENARIO), seed=SEED)


def estimates(path: Path) -> dict[str, list[str]]:
    with path.open(newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    return {
        column: [row[column] for row in rows]
        for column in ("joint_estimate", "two_step_estimate", "type_estimate", "missing")
    }


def reference_estimates() -> dict[str, list[str]]:
    records = reference().records
    return {
        "joint_estimate": [r.estimate_joint or "" for r in records],
        "two_step_estimate": [r.estimate_two_step or "" for r in records],
        "type_estimate": [r.estimate_type or "" for r in records],
    }


def wait_all(team: TeamProcesses, budget_s: float) -> list[int]:
    deadline = time.monotonic() + budget_s
    codes = []
    for process in team.processes:
        codes.append(process.wait(timeout=max(deadline - time.monotonic(), 0.1)))
    return codes
