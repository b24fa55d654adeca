"""Scenario files: defaults, every table, and a clear ScenarioError for each bad file."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from tbmap.errors import ScenarioError
from tbmap.sim import (
    EvidenceConfig,
    FusionConfig,
    OpenHallWarning,
    RobotsConfig,
    SensorConfig,
    load_scenario,
    parse_scenario,
)

GOOD = '''
name = "corridor"
cell = 1.5
map = """
#####
#...#
#####
"""
route = [[1, 1], [1, 2], [1, 3]]
'''


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_defaults_follow_the_spec() -> None:
    scenario = parse_scenario(GOOD)
    robots, sensor = scenario.robots, scenario.sensor
    assert (robots.count, robots.radius_m, robots.spacing_m) == (2, 0.08, 0.4)
    assert (robots.speed_m_s, robots.turn_rate_deg_s) == (0.15, 45.0)
    assert (robots.cycle_s, robots.sample_rate_hz, robots.samples_per_cycle) == (0.2, 25.0, 5)
    assert robots.odometry_drift_m_per_sqrt_m == 0.0
    assert robots.discontinuity_m == 0.5
    assert sensor.ray_angles_deg == (-90.0, -45.0, 0.0, 45.0, 90.0)
    assert (sensor.min_range_m, sensor.max_range_m) == (0.2, 1.5)
    assert (sensor.noise_sigma_m, sensor.noise_sigma_per_m) == (0.01, 0.02)
    assert sensor.outlier_probability == 0.02
    assert sensor.compass_sigma_deg == 2.0
    evidence, fusion = scenario.evidence, scenario.fusion
    assert (evidence.eta, evidence.zeta, evidence.min_width_m) == (0.6, 0.1, 0.6)
    assert evidence.zeta_min <= evidence.zeta <= evidence.zeta_max
    assert (fusion.strategy, fusion.graph, fusion.loss, fusion.latency_s) == (
        "broadcast",
        "complete",
        0.0,
        0.0,
    )
    assert scenario.grid.cell_m == 1.5
    assert scenario.route == ((1, 1), (1, 2), (1, 3))


def test_tables_override_defaults() -> None:
    text = (
        GOOD
        + """
[robots]
count = 3
spacing_m = 0.35
mounting_offsets_deg = [90, 0, -90]
[sensor]
max_range_m = 1.2
ray_angles_deg = [-60, 0, 60]
[evidence]
eta = 0.5
zeta_from_quality = true
[fusion]
strategy = "consensus"
graph = "disk"
range_m = 2.5
loss = 0.1
latency_s = 0.05
rounds = 20
"""
    )
    scenario = parse_scenario(text)
    assert scenario.robots.count == 3
    assert scenario.robots.mounting_offsets_deg == (90.0, 0.0, -90.0)
    assert scenario.sensor.ray_angles_deg == (-60.0, 0.0, 60.0)
    assert scenario.sensor.max_range_m == 1.2
    assert scenario.evidence.zeta_from_quality is True
    assert scenario.fusion == FusionConfig("consensus", "disk", 2.5, 0.1, 0.05, 20)


def test_configs_are_frozen() -> None:
    scenario = parse_scenario(GOOD)
    with pytest.raises(dataclasses.FrozenInstanceError):
        scenario.robots.count = 4  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        scenario.name = "x"  # type: ignore[misc]
    assert scenario.with_robots(4).robots.count == 4
    assert scenario.robots.count == 2


@pytest.mark.parametrize(
    ("edit", "key", "problem"),
    [
        (lambda t: t + "colour = 1\n", "colour", "unknown key"),
        (lambda t: t + "[robots]\nsped_m_s = 1\n", "robots.sped_m_s", "unknown key"),
        (lambda t: t + "[sensor]\nrange = 1\n", "sensor.range", "unknown key"),
        (lambda t: t + "[evidence]\nalpha = 1\n", "evidence.alpha", "unknown key"),
        (lambda t: t + "[fusion]\nrule = 1\n", "fusion.rule", "unknown key"),
        (lambda t: t.replace("[1, 2], [1, 3]", "[0, 1], [1, 3]"), "route[1]", "a solid cell"),
        (lambda t: t.replace("[1, 2], [1, 3]", "[1, 3]"), "route[1]", "not a 4-neighbour"),
        (lambda t: t.replace("[1, 2], [1, 3]", "[1, 1]"), "route[1]", "not a 4-neighbour"),
        (lambda t: t.replace("[1, 3]]", "[1, 3], [1, 9]]"), "route[3]", "outside the map"),
        (lambda t: t.replace("[[1, 1], [1, 2], [1, 3]]", "[[1, 1]]"), "route", "at least 2"),
        (lambda t: t.replace("[1, 2], [1, 3]", "[1, 2.5]"), "route[1]", "pair of integers"),
        (lambda t: t.replace("route = [[1, 1], [1, 2], [1, 3]]", "route = 3"), "route", "list"),
        (lambda t: t.replace("#...#\n#####", "#...#\n####"), "map", "ragged rows"),
        (lambda t: t.replace("#...#", "#.o.#"), "map", "holds 'o'"),
        (lambda t: t.replace('name = "corridor"', "name = 3"), "name", "non-empty string"),
        (lambda t: t.replace('name = "corridor"\n', ""), "name", "is missing"),
        (lambda t: t.replace("cell = 1.5", "cell = -1"), "cell", "must be in"),
        (lambda t: t.replace("cell = 1.5", 'cell = "big"'), "cell", "must be a number"),
        (lambda t: t + "[robots]\nspeed_m_s = -0.1\n", "robots.speed_m_s", "must be in"),
        (lambda t: t + "[robots]\ncount = 0\n", "robots.count", "must be in [1, 64]"),
        (lambda t: t + "[robots]\ncount = 2.5\n", "robots.count", "integer"),
        (lambda t: t + "[robots]\nspacing_m = 0.1\n", "robots.spacing_m", "twice radius_m"),
        (lambda t: t + "[robots]\nsample_rate_hz = 7\n", "robots.sample_rate_hz", "whole"),
        (
            lambda t: t + "[robots]\nmounting_offsets_deg = [90]\n",
            "robots.mounting_offsets_deg",
            "list of 2 numbers",
        ),
        (
            lambda t: t + "[sensor]\noutlier_probability = 1.5\n",
            "sensor.outlier_probability",
            "must be in [0, 1]",
        ),
        (lambda t: t + "[sensor]\nmin_range_m = 2.0\n", "sensor.min_range_m", "below max"),
        (lambda t: t + "[sensor]\nray_angles_deg = []\n", "sensor.ray_angles_deg", "non-empty"),
        (
            lambda t: t + "[sensor]\ncompass_sigma_deg = true\n",
            "sensor.compass_sigma_deg",
            "must be a number",
        ),
        (lambda t: t + "[evidence]\neta = 0.95\n", "evidence.eta", "eta + zeta"),
        (lambda t: t + "[evidence]\nzeta_min = 0.5\n", "evidence.zeta_min", "zeta_max"),
        (lambda t: t + '[fusion]\nstrategy = "gossip"\n', "fusion.strategy", "one of"),
        (lambda t: t + '[fusion]\ngraph = "disk"\n', "fusion.range_m", "required"),
        (lambda t: t + "[fusion]\nloss = 1.0\n", "fusion.loss", "must be in [0, 1)"),
        (lambda t: t + "[fusion]\nrounds = 0\n", "fusion.rounds", "positive integer"),
        (lambda t: t + "robots = 3\n", "robots", "must be a table"),
    ],
)
def test_bad_files_name_file_key_and_fault(
    tmp_path: Path, edit: object, key: str, problem: str
) -> None:
    assert callable(edit)
    path = _write(tmp_path, edit(GOOD))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {key}: "), message
    assert problem in message, message


def test_bad_toml_and_missing_file(tmp_path: Path) -> None:
    path = _write(tmp_path, "name = \n")
    with pytest.raises(ScenarioError, match=r"bad\.toml: not valid TOML"):
        load_scenario(path)
    with pytest.raises(ScenarioError, match=r"nowhere\.toml: cannot read"):
        load_scenario(tmp_path / "nowhere.toml")
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ScenarioError, match=r"binary\.toml: not UTF-8"):
        load_scenario(binary)


def test_open_hall_in_a_file_warns(tmp_path: Path) -> None:
    text = GOOD.replace("#####\n#...#\n#####", "#####\n#...#\n#..##\n#####")
    path = _write(tmp_path, text)
    with pytest.warns(OpenHallWarning, match=r"bad\.toml: 2x2 blocks"):
        scenario = load_scenario(path)
    assert scenario.grid.open_halls() == [(1, 1)]


def test_configs_validate_when_built_directly() -> None:
    with pytest.raises(ScenarioError, match="speed_m_s: must be in"):
        RobotsConfig(speed_m_s=0.0)
    with pytest.raises(ScenarioError, match="max_range_m"):
        SensorConfig(max_range_m=-1.0)
    with pytest.raises(ScenarioError, match="zeta: must be in"):
        EvidenceConfig(zeta=2.0)
    with pytest.raises(ScenarioError, match="range_m: must be in"):
        FusionConfig(graph="disk", range_m=-1.0)


def test_a_formation_too_big_for_the_corridor_is_refused(tmp_path: Path) -> None:
    path = _write(tmp_path, GOOD + "[robots]\ncount = 16\n")
    with pytest.raises(ScenarioError, match=r"bad\.toml: robots\.count: a formation of 16"):
        load_scenario(path)
    scenario = parse_scenario(GOOD)
    assert scenario.with_robots(8).robots.count == 8
    with pytest.raises(ScenarioError, match="cannot pivot inside a corridor"):
        scenario.with_robots(16)


def test_to_toml_round_trips_every_table() -> None:
    text = (
        GOOD
        + """
[robots]
count = 3
mounting_offsets_deg = [90, 0, -90]
odometry_drift_m_per_sqrt_m = 0.01
[sensor]
ray_angles_deg = [-60, 0, 60]
[evidence]
zeta_from_quality = true
[fusion]
graph = "disk"
range_m = 2.5
"""
    )
    scenario = parse_scenario(text, source="a.toml")
    again = parse_scenario(scenario.to_toml(), source="a.toml")
    assert again == scenario
    assert parse_scenario(parse_scenario(GOOD).to_toml()) == parse_scenario(GOOD)
