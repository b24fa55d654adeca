"""Simulated robot-cycles per second on ``scenarios/office-loop.toml``.

A robot-cycle is one robot's high-level cycle (0.2 s of simulated time): 5 infrared
samples of 5 rays, ray casting against walls and teammates, noise, occlusion, the turn
rule and the believed poses. Cases, for teams of 2 and 4 robots:

- ``run_simulation``: the whole run as arrays (the vectorised engine);
- ``simulate`` (records): the same, materialised as ``Step``/``Scan`` records;
- baseline: a naive simulator, one ray and one obstacle at a time in plain Python
  (``cast_rays_loop``) with per-reading noise draws, over the same poses.

Prints medians over repeats and the ratio to the baseline. Target: >= 20,000
robot-cycles/s on one core for the engine.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from tbmap.sim import Scenario, SimulationRun, load_scenario, run_simulation, simulate
from tbmap.sim.raycast import cast_rays_loop

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "office-loop.toml"


def _median_time(function: Callable[..., object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _naive(run: SimulationRun, scenario: Scenario, cycles: int, seed: int) -> int:
    """Re-sense ``cycles`` cycles of ``run`` one ray at a time; return robot-cycles done."""
    rng = np.random.default_rng(seed)
    sensor = scenario.sensor
    radius = scenario.robots.radius_m
    segments = np.asarray(scenario.grid.wall_segments())
    n_robots = run.robots
    for c in range(cycles):
        for j in range(run.true_pose.shape[1]):
            poses = run.true_pose[c, j]
            disks = [[float(p[0]), float(p[1]), radius] for p in poses]
            for i in range(n_robots):
                x, y, heading = (float(v) for v in poses[i])
                for angle in run.angles_rad[i]:
                    d = float(
                        cast_rays_loop(
                            [[x, y]],
                            [heading + float(angle)],
                            segments,
                            disks_m=disks,
                            owners=[i],
                            max_range_m=sensor.max_range_m,
                        )[0]
                    )
                    if rng.random() < sensor.outlier_probability:
                        d = float(rng.uniform(sensor.min_range_m, sensor.max_range_m))
                    elif math.isfinite(d):
                        sigma = sensor.noise_sigma_m + sensor.noise_sigma_per_m * d * d
                        d += sigma * float(rng.standard_normal())
    return cycles * n_robots


def run(quick: bool) -> None:
    """Print the table of robot-cycles per second."""
    scenario = load_scenario(SCENARIO)
    repeats = 3 if quick else 7
    naive_cycles = 40 if quick else 150
    print(
        f"scenario {SCENARIO.name}; medians of {repeats} runs (baseline: 1 run of "
        f"{naive_cycles} cycles)\n"
    )
    header = f"{'case':<34}{'robots':>7}{'cycles':>8}{'robot-cycles/s':>16}{'vs baseline':>13}"
    print(header)
    print("-" * len(header))
    for robots in (2, 4):
        whole = run_simulation(scenario, seed=0, robots=robots)
        cycles = len(whole)
        engine = _median_time(lambda n=robots: run_simulation(scenario, seed=0, robots=n), repeats)
        records = _median_time(
            lambda n=robots: sum(1 for _ in simulate(scenario, seed=0, robots=n)),
            max(1, repeats // 2),
        )
        start = time.perf_counter()
        done = _naive(whole, scenario, naive_cycles, seed=0)
        naive_rate = done / (time.perf_counter() - start)
        rates = {
            "run_simulation (arrays)": cycles * robots / engine,
            "simulate (Step records)": cycles * robots / records,
            "baseline: per-ray Python loop": naive_rate,
        }
        for name, rate in rates.items():
            shown_cycles = naive_cycles if name.startswith("baseline") else cycles
            print(
                f"{name:<34}{robots:>7}{shown_cycles:>8}{rate:>16,.0f}{rate / naive_rate:>12.1f}x"
            )
    print("\ntarget: >= 20,000 robot-cycles/s for run_simulation on one core")
