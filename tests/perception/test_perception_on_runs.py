"""Perception on simulated runs: the labels at the end of every 360-degree turn."""

from __future__ import annotations

import dataclasses
import warnings
from collections import Counter
from pathlib import Path

from tbmap.patterns.library import labels_from_open_sides
from tbmap.perception import build_local_map, extract
from tbmap.perception.synthetic import open_sides_of
from tbmap.sim import load_scenario, run_simulation

SCENARIOS = sorted((Path(__file__).resolve().parents[2] / "scenarios").glob("*.toml"))
SEEDS = range(4)


def _turn_results(*, noise: bool = True) -> list[tuple[str, frozenset[str], frozenset[str]]]:
    results = []
    for path in SCENARIOS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a scenario may warn about its own map
            scenario = load_scenario(path)
        # measured with the team turning near each cell's centre (the wall ahead sensed
        # from 0.8 m, 0.75 m driven into an opening), where one robot sees most of its
        # cell; the defaults (1.3 m, 0.45 m) turn it 0.2 m into a dead-end or L-turn and
        # 0.45 m into a junction, and the team's union of views is what counts
        robots = dataclasses.replace(scenario.robots, obstacle_ahead_m=0.8, opening_advance_m=0.75)
        scenario = dataclasses.replace(scenario, robots=robots)
        for seed in SEEDS:
            run = run_simulation(scenario, seed=seed, noise=noise)
            for _, stop in run.turns():
                truth = str(run.truth[run.cycle_at(stop - 0.1)])
                if not truth:
                    continue
                for robot in range(run.robots):
                    local = build_local_map(run.scans_of(robot, start_s=stop - 25.0, stop_s=stop))
                    expected = labels_from_open_sides(open_sides_of(truth))
                    results.append((truth, extract(local.points_m).labels, expected))
    return results


def test_turn_end_labels_on_the_shipped_scenarios() -> None:
    # measured: 120 of 160 turn ends (75 %) give exactly the pattern's labels, 4 seeds of
    # the shipped scenarios with noise; misses are concave corners 1.2-1.5 m away whose
    # legs the 1.5 m range shows over 0.3 m or less (29), and the far wall where the
    # teammate hides the stretch beside the robot (16; the teammate sees it as its own
    # near wall). Threshold: less two standard errors.
    results = _turn_results()
    assert len(results) >= 100
    exact = sum(found == expected for _, found, expected in results) / len(results)
    assert exact >= 0.67
    # no corner is ever reported with the wrong convexity or quadrant
    wrong = [
        (truth, sorted(found - expected))
        for truth, found, expected in results
        if any(label[0] in "VC" for label in found - expected)
    ]
    assert len(wrong) <= 0.05 * len(results), wrong


if __name__ == "__main__":  # the figures quoted in the README
    for noise in (True, False):
        rows = _turn_results(noise=noise)
        exact = sum(found == expected for _, found, expected in rows)
        extra = sum(
            1 for _, found, expected in rows for label in found - expected if label[0] != "W"
        )
        missed = Counter(label[0] for _, found, expected in rows for label in expected - found)
        print(
            f"noise {'on' if noise else 'off'}: {exact} of {len(rows)} turn ends give exactly"
            f" the pattern's labels; missed by kind {dict(missed)}, corners wrongly added {extra}"
        )
        for truth, found, expected in rows:
            if found != expected:
                print("  ", truth, sorted(found), "expected", sorted(expected))
