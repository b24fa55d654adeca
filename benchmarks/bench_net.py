"""Robots over a network: messages per second, publish-to-decision latency, bytes per step.

For teams of 2 and 4 robots (and 8 unless quick), each robot a separate ``tbmap robot``
process over Zenoh on loopback (tcp/127.0.0.1), running the paper's L-turn scenario
without pacing (as fast as the team can). The baseline, measured in the same run, is the
same robots' loop as threads of one process over the in-memory bus (no sockets, no
serialisation cost beyond the signed messages). Bytes per step are the team's first
publications (3 signed messages per robot and step), against a ZigBee link's budget.
"""

from __future__ import annotations

import csv
import statistics
import tempfile
import threading
from pathlib import Path

from tbmap.experiments.runner import evidence_params
from tbmap.net.robot import MemoryBus, RobotRun, Timing, plan_robot, run_robot
from tbmap.net.team import run_team
from tbmap.sim import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper-3-l-turn.toml"
ZIGBEE_BYTES_PER_STEP = 250_000 * 0.2 / 8  # 250 kbit/s shared by the team, 0.2 s cycle
KEY = b"bench-key"
MESSAGES_PER_STEP = 3  # oriented, type (step 1), step 2


def _memory(robots: int) -> list[RobotRun]:
    scenario = load_scenario(SCENARIO).with_robots(robots)
    plans = [plan_robot(scenario, i, seed=0) for i in range(robots)]
    bus = MemoryBus()
    transports = [bus.transport(i) for i in range(robots)]
    runs: dict[int, RobotRun] = {}

    def work(i: int) -> None:
        runs[i] = run_robot(
            plans[i],
            transport=transports[i],
            key=KEY,
            team="bench",
            robot=i,
            count=robots,
            evidence=evidence_params(scenario.evidence),
            timing=Timing(linger_s=0.05),
        )

    threads = [threading.Thread(target=work, args=(i,), daemon=True) for i in range(robots)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120.0)
    return [runs[i] for i in range(robots)]


def _memory_figures(robots: int) -> tuple[float, float, float]:
    runs = _memory(robots)
    steps = len(runs[0].steps)
    steady = max(r.steady_s for r in runs)
    rate = robots * MESSAGES_PER_STEP * (steps - 1) / steady
    latency = statistics.median(s.latency_s for r in runs for s in r.steps[1:])
    team_bytes = sum(statistics.mean(s.bytes_sent for s in r.steps) for r in runs)
    return rate, latency, team_bytes


def _zenoh_figures(robots: int) -> tuple[float, float, float]:
    with tempfile.TemporaryDirectory() as out:
        summary = run_team(SCENARIO, robots=robots, out_dir=out, key=KEY, timeout_s=300.0)
        steps = summary["steps"][0]
        steady = max(summary["steady_s"])
        rate = robots * MESSAGES_PER_STEP * (steps - 1) / steady
        latencies = []
        for k in range(robots):
            with (Path(out) / f"robot-{k}" / "steps.csv").open(newline="") as handle:
                rows = list(csv.DictReader(handle))
            latencies += [float(row["latency_s"]) for row in rows[1:]]
        team_bytes = sum(summary["bytes_per_step"])
    return rate, statistics.median(latencies), team_bytes


def run(quick: bool) -> None:
    """Print the table of the network figures."""
    sizes = (2, 4) if quick else (2, 4, 8)
    print("\n### Robots as processes over Zenoh on loopback (paper-3-l-turn, no pacing)\n")
    print(
        "| robots | team messages/s (zenoh) | in-memory | median publish-to-decision "
        "(zenoh) | in-memory | ratio | team bytes per step | share of ZigBee budget |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for robots in sizes:
        z_rate, z_latency, team_bytes = _zenoh_figures(robots)
        m_rate, m_latency, _ = _memory_figures(robots)
        print(
            f"| {robots} | {z_rate:,.0f} | {m_rate:,.0f} | {z_latency * 1e3:.2f} ms | "
            f"{m_latency * 1e3:.2f} ms | {z_latency / m_latency:.1f}x | {team_bytes:,.0f} | "
            f"{team_bytes / ZIGBEE_BYTES_PER_STEP:.1%} |"
        )
    print(f"\nZigBee budget: {ZIGBEE_BYTES_PER_STEP:,.0f} bytes per 0.2 s decision for the team.")
