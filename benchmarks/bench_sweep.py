"""Wall time of the issue's speed case: ``tbmap sweep`` of the four shipped scenarios.

The full case is 4 scenarios x robots 1, 2, 3, 4 x 20 seeds = 320 runs on 2 worker
processes (target: under 10 minutes on the 2-core machine). ``--quick`` runs one seed
(16 runs) and *extrapolates* the wall time to 320 runs (x 20), labelled as such.

Baselines measured in the same run: the serial time (the sum of every run's own wall time,
what one process would take) and the processor time; their ratios to the sweep's wall time
are the parallel speed-up and how busy the two workers were. Prints the medians per
scenario and team size and where the time goes (simulation, perception, fusion).
"""

from __future__ import annotations

import math
import os
import statistics
from pathlib import Path

from tbmap.experiments.sweep import expand_grid, run_sweep
from tbmap.sim import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
NAMES = ("paper-1-corridor-t-deadend", "paper-2-crossing", "paper-3-l-turn", "office-loop")
TEAMS = (1, 2, 3, 4)
FULL_SEEDS = 20
JOBS = 2
TARGET_S = 600.0


def run(quick: bool) -> None:
    seeds = 1 if quick else FULL_SEEDS
    scenarios = [load_scenario(SCENARIOS / f"{name}.toml") for name in NAMES]
    tasks = expand_grid(scenarios, robots=TEAMS, seeds=seeds)
    load = os.getloadavg()[0]
    print(f"{len(tasks)} runs ({len(NAMES)} scenarios x robots {TEAMS} x {seeds} seed(s));")
    print(f"{JOBS} worker processes; 1-minute load average before: {load:.1f}\n")
    result = run_sweep(tasks, jobs=JOBS)
    serial = math.fsum(e["total"] for e in result.elapsed_s)
    cpu = math.fsum(e["cpu"] for e in result.elapsed_s)
    print("| scenario | robots | median run wall (s) | median run cpu (s) |")
    print("|---|---|---|---|")
    for name in NAMES:
        for team in TEAMS:
            runs = [
                e
                for t, e in zip(result.tasks, result.elapsed_s, strict=True)
                if t.scenario.name == name and t.robots == team
            ]
            wall = statistics.median(e["total"] for e in runs)
            used = statistics.median(e["cpu"] for e in runs)
            print(f"| {name} | {team} | {wall:.2f} | {used:.2f} |")
    print("\n| phase | share of run wall time |")
    print("|---|---|")
    for phase in ("simulate", "perceive", "fuse"):
        share = math.fsum(e[phase] for e in result.elapsed_s) / serial
        print(f"| {phase} | {share:.0%} |")
    print("\n| measure | value |")
    print("|---|---|")
    print(f"| sweep wall time, {len(tasks)} runs, {JOBS} jobs | {result.wall_s:.1f} s |")
    print(f"| baseline: serial time (sum of run wall times) | {serial:.1f} s |")
    print(f"| speed-up over serial | {serial / result.wall_s:.2f}x |")
    print(f"| processor time of the runs | {cpu:.1f} s |")
    print(f"| workers busy (cpu / (jobs x wall)) | {cpu / (JOBS * result.wall_s):.0%} |")
    full = FULL_SEEDS * len(NAMES) * len(TEAMS)
    if quick:
        scale = full / len(tasks)
        print(
            f"| EXTRAPOLATED to {full} runs (x{scale:g}, not measured) | "
            f"{result.wall_s * scale:.0f} s |"
        )
        print(
            f"| EXTRAPOLATED, cpu-bound ideal (cpu x{scale:g} / {JOBS}) | "
            f"{cpu * scale / JOBS:.0f} s |"
        )
    else:
        verdict = "under" if result.wall_s < TARGET_S else "OVER"
        print(f"| target {TARGET_S:.0f} s | {verdict} |")
