"""The runner's own choices: extraction times, the channel from the scenario, team sizes."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest

from tbmap.errors import TbmapError
from tbmap.experiments import PHASES, extraction_cycles, run_scenario
from tbmap.sim import FusionConfig, load_scenario, run_simulation
from tbmap.topomap import find_places

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "paper-3-l-turn.toml"


def test_extractions_every_period_and_at_the_end_of_every_turn() -> None:
    scenario = load_scenario(SCENARIO)
    simulation = run_simulation(scenario, seed=0, noise=False)
    cycles = extraction_cycles(simulation, 1.0)
    data_end = simulation.time_s[cycles] + simulation.cycle_s  # an extraction's last sample
    turns = simulation.turns()
    assert turns
    for start, stop in turns:
        inside = data_end[(data_end > start + 1e-9) & (data_end <= stop + 1e-9)]
        # the turn restarts the clock: a period into it, every period, and at its end
        assert inside == pytest.approx(start + np.arange(1, 9))
        assert stop == pytest.approx(start + 8.0)  # 360 degrees at 45 deg/s
    starts = [start for start, _ in turns]
    for before, after in itertools.pairwise(data_end.tolist()):
        first_of_a_turn = any(before <= s < after for s in starts)
        assert after - before <= (2.0 if first_of_a_turn else 1.0) + 1e-9


def test_a_team_out_of_radio_range_decides_alone() -> None:
    scenario = load_scenario(SCENARIO)
    apart = dataclasses.replace(scenario, fusion=FusionConfig(graph="disk", range_m=0.1))
    together = run_scenario(scenario, seed=2, decision="joint")
    alone = run_scenario(apart, seed=2, decision="joint")
    assert all(r.agree_joint for r in together.records)
    assert not all(r.agree_joint for r in alone.records)
    assert sum(r.bytes_joint for r in alone.records) < sum(r.bytes_joint for r in together.records)


def test_single_robot_baseline_sends_nothing() -> None:
    result = run_scenario(load_scenario(SCENARIO), robots=1, seed=0, decision="joint")
    assert result.robots == 1
    assert all(len(r.labels) == 1 and r.bytes_joint == 0 for r in result.records)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"robots": 0}, "robots"),
        ({"decision": "vote"}, "decision"),
        ({"decision": "joint", "map_from": "two-step"}, "map_from"),
        ({"period_s": 0.0}, "period_s"),
    ],
)
def test_bad_arguments_raise(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(TbmapError, match=match):
        run_scenario(load_scenario(SCENARIO), **kwargs)  # type: ignore[arg-type]


def test_the_map_is_built_from_the_two_step_estimate_unless_told() -> None:
    crossing = SCENARIO.with_name("paper-2-crossing.toml")
    # seed 5 at default noise: the joint decision leaves a short T:ESW before the X (measured)
    result = run_scenario(load_scenario(crossing), seed=5)
    times = [r.time_s for r in result.records]
    positions = np.array([[r.x_m, r.y_m] for r in result.records])

    def places(estimates: list[str | None]) -> list[str]:
        found = find_places(estimates, times_s=times, positions_m=positions, min_steps=2)
        return [p.pattern for p in found]

    two_step = places([r.estimate_two_step for r in result.records])
    joint = places([r.estimate_joint for r in result.records])
    assert [p.pattern for p in result.places] == two_step
    assert two_step != joint
    other = run_scenario(load_scenario(crossing), seed=5, map_from="joint")
    assert [p.pattern for p in other.places] == joint
    alone = run_scenario(load_scenario(crossing), seed=5, decision="joint")
    assert [p.pattern for p in alone.places] == joint


def test_the_wrong_steps_by_phase_add_up_to_the_errors() -> None:
    result = run_scenario(load_scenario(SCENARIO), seed=1, decision="joint")
    summary = result.summary()
    wrong = sum(summary[f"wrong_{phase}"] for phase in PHASES)
    accuracy = result.accuracy_oriented
    assert wrong == accuracy.scored - accuracy.correct > 0
    # noise-free, every error is in the L-turn's cell before or during the turn there
    clean = run_scenario(load_scenario(SCENARIO), seed=0, noise=False, decision="joint")
    phases = {p: clean.summary()[f"wrong_{p}"] for p in PHASES}
    assert phases["corridor"] == phases["after_turn"] == phases["no_turn"] == 0
