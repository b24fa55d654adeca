"""Sweeps: parameter specifications, the grid, intervals, determinism across workers."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tbmap.errors import ScenarioError, SweepError, TbmapError
from tbmap.experiments.sweep import (
    NOISE_TERMS,
    SweepResult,
    apply_settings,
    difference_interval,
    expand_grid,
    format_gains,
    mean_interval,
    parse_parameter,
    run_sweep,
    summarise,
    t_quantile,
    write_sweep,
)
from tbmap.sim import Scenario, load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
L_TURN = SCENARIOS / "paper-3-l-turn.toml"
TINY = 'name = "c"\nmap = "#....#"\nroute = [[0, 1], [0, 2], [0, 3]]'


@pytest.fixture(scope="module")
def tiny() -> Scenario:
    return parse_scenario(TINY)


@pytest.fixture(scope="module")
def l_turn() -> Scenario:
    return load_scenario(L_TURN)


# --- parameters ----------------------------------------------------------------------


def test_parse_parameter_types_values() -> None:
    p = parse_parameter(" evidence.zeta = 0, 0.05 ,0.1")
    assert p.name == "evidence.zeta"
    assert p.texts == ("0", "0.05", "0.1")
    assert p.values == (0, 0.05, 0.1)
    assert parse_parameter("fusion.rounds=none,3").values == (None, 3)
    assert parse_parameter("evidence.zeta_from_quality=true,False").values == (True, False)
    assert parse_parameter("fusion.strategy=broadcast,flooding").values == (
        "broadcast",
        "flooding",
    )
    assert parse_parameter("sensor.noise=0,1,2").values == (0, 1, 2)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("evidence.zeta", "expected TABLE.KEY=v1,v2"),
        ("zeta=0,1", "expected TABLE.KEY=v1,v2"),
        ("=0,1", "expected TABLE.KEY=v1,v2"),
        ("world.zeta=0", "unknown table 'world'"),
        ("evidence.theta=0", "unknown key 'theta'"),
        ("robots.noise=1", "unknown key 'noise'"),
        ("robots.count=1,2", "with --robots"),
        ("sensor.ray_angles_deg=0", "list-valued"),
        ("evidence.zeta=", "comma-separated list"),
        ("evidence.zeta=0,,1", "comma-separated list"),
        ("evidence.zeta=0,0.1,0", "repeated"),
        ("sensor.noise=-1", ">= 0"),
        ("sensor.noise=loud", "must be a number"),
        ("sensor.noise=nan", ">= 0"),
    ],
)
def test_parse_parameter_errors(text: str, fragment: str) -> None:
    with pytest.raises(SweepError) as info:
        parse_parameter(text)
    assert fragment in str(info.value)
    assert "\n" not in str(info.value)
    assert isinstance(info.value, TbmapError)


def test_apply_settings_sets_fields_through_validation(tiny: Scenario) -> None:
    changed = apply_settings(tiny, [("evidence.zeta", 0), ("fusion.loss", 0.25)])
    assert changed.evidence.zeta == 0.0
    assert isinstance(changed.evidence.zeta, float)  # the dataclass normalised the int
    assert changed.fusion.loss == 0.25
    assert tiny.evidence.zeta == 0.1  # the argument is untouched
    assert changed.sensor == tiny.sensor


def test_sensor_noise_multiplies_every_noise_term(tiny: Scenario) -> None:
    base = tiny.sensor
    double = apply_settings(tiny, [("sensor.noise", 2)]).sensor
    silent = apply_settings(tiny, [("sensor.noise", 0)]).sensor
    for term in NOISE_TERMS:
        assert_allclose(getattr(double, term), 2 * getattr(base, term))
        assert getattr(silent, term) == 0.0
    assert double.max_range_m == base.max_range_m
    assert double.occlusion_margin_deg == base.occlusion_margin_deg


@pytest.mark.parametrize(
    ("name", "value", "fragment"),
    [
        ("evidence.zeta", 2, "evidence.zeta=2: zeta: must be in [0, 1], got 2.0"),
        ("evidence.eta", 0.95, "eta + zeta must be at most 1"),
        ("fusion.strategy", "shout", "must be one of"),
        ("fusion.rounds", 0.5, "must be a positive integer"),
        ("sensor.noise", 100, "outlier_probability: must be in [0, 1]"),
        ("robots.spacing_m", 2.0, "cannot pivot inside a corridor"),
        ("evidence.zeta_from_quality", 1, "must be true or false"),
    ],
)
def test_apply_settings_refuses_bad_values(
    tiny: Scenario, name: str, value: object, fragment: str
) -> None:
    with pytest.raises(ScenarioError) as info:
        apply_settings(tiny, [(name, value)])
    assert fragment in str(info.value)
    assert str(info.value).startswith(f"{name}=")


# --- the grid ------------------------------------------------------------------------


def test_expand_grid_is_the_cartesian_product_in_order(tiny: Scenario) -> None:
    other = parse_scenario(TINY.replace('"c"', '"d"'))
    params = [parse_parameter("evidence.zeta=0,0.1"), parse_parameter("sensor.noise=0,1,2")]
    tasks = expand_grid([tiny, other], robots=[1, 2], seeds=3, parameters=params)
    assert len(tasks) == 2 * 2 * 2 * 3 * 3
    assert [t.index for t in tasks] == list(range(len(tasks)))
    keys = [(t.scenario.name, t.robots, t.settings, t.seed) for t in tasks]
    assert len(set(keys)) == len(keys)
    assert keys[:4] == [
        ("c", 1, (("evidence.zeta", "0"), ("sensor.noise", "0")), 0),
        ("c", 1, (("evidence.zeta", "0"), ("sensor.noise", "0")), 1),
        ("c", 1, (("evidence.zeta", "0"), ("sensor.noise", "0")), 2),
        ("c", 1, (("evidence.zeta", "0"), ("sensor.noise", "1")), 0),
    ]
    assert keys[-1] == ("d", 2, (("evidence.zeta", "0.1"), ("sensor.noise", "2")), 2)
    for t in tasks:
        assert t.scenario.robots.count == t.robots
        assert t.scenario.evidence.zeta == float(dict(t.settings)["evidence.zeta"])
        factor = float(dict(t.settings)["sensor.noise"])
        assert_allclose(t.scenario.sensor.compass_sigma_deg, 2.0 * factor)
    assert len({t.cell for t in tasks}) == len(tasks) // 3


def test_expand_grid_defaults_to_each_scenarios_team(tiny: Scenario) -> None:
    three = tiny.with_robots(1)
    tasks = expand_grid([tiny, three], seeds=1)
    assert [t.robots for t in tasks] == [2, 1]
    assert tasks[0].settings == ()


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"seeds": 0}, "seeds must be a positive integer"),
        ({"robots": []}, "non-empty list"),
        ({"robots": [1, 1]}, "distinct"),
        ({"robots": [0]}, "positive"),
        ({"period_s": 0.0}, "period_s must be a positive number"),
        ({"period_s": math.inf}, "period_s must be a positive number"),
        ({"strategy": "shout"}, "strategy: strategy: must be one of"),
        (
            {
                "parameters": [
                    parse_parameter("evidence.zeta=0"),
                    parse_parameter("evidence.zeta=1"),
                ]
            },
            "swept twice",
        ),
        (
            {
                "parameters": [
                    parse_parameter("sensor.noise=1"),
                    parse_parameter("sensor.noise_sigma_m=0.1"),
                ]
            },
            "not both",
        ),
    ],
)
def test_expand_grid_errors(tiny: Scenario, kwargs: dict[str, object], fragment: str) -> None:
    with pytest.raises(SweepError, match=fragment):
        expand_grid([tiny], **kwargs)  # type: ignore[arg-type]


def test_expand_grid_checks_settings_and_teams_before_running(tiny: Scenario) -> None:
    with pytest.raises(ScenarioError, match=r"--param evidence.zeta=2: zeta"):
        expand_grid([tiny], parameters=[parse_parameter("evidence.zeta=0,2")])
    with pytest.raises(ScenarioError, match=r"--robots 20: .*cannot pivot"):
        expand_grid([tiny], robots=[1, 20])
    with pytest.raises(SweepError, match="at least one scenario"):
        expand_grid([])


# --- intervals -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("p", "df", "expected"),
    [
        # scipy.stats.t.ppf(p, df)
        (0.975, 1, 12.706204736174698),
        (0.975, 2, 4.302652729749464),
        (0.975, 4, 2.7764451051977934),
        (0.975, 19, 2.093024054408263),
        (0.975, 1000, 1.9623390808264078),
        (0.95, 10, 1.8124611228107335),
        (0.5, 7, 0.0),
        (0.025, 19, -2.093024054408263),
    ],
)
def test_t_quantile_known_values(p: float, df: float, expected: float) -> None:
    assert_allclose(t_quantile(p, df), expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("df", [0.5, 2.5, 7.25])
def test_t_quantile_of_fractional_freedom_integrates_to_p(df: float) -> None:
    q = t_quantile(0.975, df)
    grid = np.linspace(0.0, q, 200_001)
    scale = math.gamma((df + 1) / 2) / (math.sqrt(df * math.pi) * math.gamma(df / 2))
    density = scale * (1 + grid**2 / df) ** (-(df + 1) / 2)
    area = float(np.sum((density[1:] + density[:-1]) / 2 * np.diff(grid)))
    assert_allclose(area, 0.475, rtol=1e-8)


def test_t_quantile_errors() -> None:
    with pytest.raises(ValueError, match="p must be"):
        t_quantile(1.0, 3)
    with pytest.raises(ValueError, match="df must be"):
        t_quantile(0.9, 0)


def test_mean_interval_known_numbers() -> None:
    iv = mean_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    half = 2.7764451051977934 * math.sqrt(2.5 / 5)
    assert iv.n == 5
    assert_allclose([iv.mean, iv.low, iv.high], [3.0, 3.0 - half, 3.0 + half], rtol=1e-12)
    clipped = mean_interval([0.9, 1.0, 1.0, None, math.nan], bounds=(0.0, 1.0))
    assert clipped.n == 3
    assert_allclose(clipped.mean, 29 / 30)
    assert clipped.high == 1.0
    assert clipped.low < clipped.mean
    constant = mean_interval([0.5] * 4)
    assert (constant.low, constant.high) == (0.5, 0.5)
    ninety = mean_interval([1.0, 2.0, 3.0, 4.0, 5.0], level=0.9)
    assert ninety.high - ninety.low < iv.high - iv.low


def test_difference_interval_known_numbers() -> None:
    # equal variances and sizes: Welch's df is 2n - 2 = 8, t(0.975, 8) = 2.306004135
    iv = difference_interval([2.0, 3.0, 4.0, 5.0, 6.0], [1.0, 2.0, 3.0, 4.0, 5.0])
    assert_allclose([iv.mean, iv.low, iv.high], [1.0, 1.0 - 2.306004135, 1.0 + 2.306004135])
    constant = difference_interval([1.0, 1.0], [0.25, 0.25, None])
    assert (constant.n, constant.mean, constant.low, constant.high) == (2, 0.75, 0.75, 0.75)
    assert math.isnan(difference_interval([1.0], [0.5, 0.6]).low)
    assert difference_interval([], [0.5]).n == 0


def test_mean_interval_without_enough_values() -> None:
    one = mean_interval([0.7])
    assert one.n == 1
    assert one.mean == 0.7
    assert math.isnan(one.low)
    assert math.isnan(one.high)
    assert one.format() == "0.700"
    none = mean_interval([None])
    assert none.n == 0
    assert none.format() == "-"
    with pytest.raises(ValueError, match="level"):
        mean_interval([1.0, 2.0], level=95)


# --- running -------------------------------------------------------------------------


def _read(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8", newline="") as handle:
        return list(csv.DictReader(handle))


def test_results_do_not_depend_on_the_number_of_jobs(l_turn: Scenario, tmp_path: Path) -> None:
    tasks = expand_grid(
        [l_turn],
        robots=[1, 2],
        seeds=2,
        parameters=[parse_parameter("evidence.zeta=0.05")],
        period_s=2.0,
    )
    seen: list[tuple[int, int]] = []
    serial = run_sweep(tasks, jobs=1, progress=lambda done, total: seen.append((done, total)))
    parallel = run_sweep(tasks, jobs=2)
    assert seen == [(i, 4) for i in range(1, 5)]
    assert serial.jobs == 1
    assert parallel.jobs == 2
    assert serial.rows == parallel.rows
    write_sweep(serial, tmp_path / "one", plots=False)
    write_sweep(parallel, tmp_path / "two", plots=False)
    one = (tmp_path / "one" / "results.csv").read_bytes()
    assert one == (tmp_path / "two" / "results.csv").read_bytes()
    rows = _read(tmp_path / "one" / "results.csv")
    assert [(r["robots"], r["seed"]) for r in rows] == [
        ("1", "0"),
        ("1", "1"),
        ("2", "0"),
        ("2", "1"),
    ]
    assert {r["evidence.zeta"] for r in rows} == {"0.05"}
    assert "elapsed_s" not in rows[0]
    assert not any(key.endswith("_s") for key in rows[0])  # wall times live in timings.csv
    for row, result_row in zip(rows, serial.rows, strict=True):
        assert float(row["accuracy_oriented"]) == result_row["accuracy_oriented"]
    timings = _read(tmp_path / "one" / "timings.csv")
    assert len(timings) == 4
    assert all(float(t["total_s"]) > 0 for t in timings)
    gains = format_gains(serial).splitlines()
    assert len(gains) == 3
    assert gains[0] == "| scenario | robots | evidence.zeta | accuracy_oriented: team - 1 robot |"
    assert gains[2].startswith("| paper-3-l-turn | 2 | 0.05 | ")
    cells = summarise(serial)
    assert [(c.robots, c.runs) for c in cells] == [(1, 2), (2, 2)]
    joint = cells[1].metrics["accuracy_oriented"]
    assert_allclose(joint.mean, sum(r["accuracy_oriented"] for r in serial.rows[2:]) / 2)


def test_zero_noise_multiplier_is_a_noise_free_sensor(l_turn: Scenario) -> None:
    quiet = expand_grid(
        [l_turn], robots=[2], seeds=1, parameters=[parse_parameter("sensor.noise=0")], period_s=2.0
    )
    exact = expand_grid([l_turn], robots=[2], seeds=1, noise=False, period_s=2.0)
    quiet_row = run_sweep(quiet, jobs=1).rows[0]
    exact_row = run_sweep(exact, jobs=1).rows[0]
    for key in ("accuracy_type", "accuracy_oriented", "accuracy_two_step", "places_found"):
        assert quiet_row[key] == exact_row[key]


def test_run_sweep_errors(tiny: Scenario) -> None:
    tasks = expand_grid([tiny], seeds=1)
    with pytest.raises(SweepError, match="jobs must be"):
        run_sweep(tasks, jobs=0)


# --- files and pictures without running ----------------------------------------------


def _synthetic(tiny: Scenario) -> SweepResult:
    params = [
        parse_parameter("fusion.strategy=broadcast,consensus"),
        parse_parameter("evidence.zeta=0,0.1"),
    ]
    tasks = expand_grid([tiny], robots=[1, 2], seeds=3, parameters=params)
    rows = []
    for t in tasks:
        settings = dict(t.settings)
        accuracy = 0.3 * t.robots + 0.1 * float(settings["evidence.zeta"]) + 0.01 * t.seed
        rows.append(
            {
                "scenario": t.scenario.name,
                "robots": t.robots,
                "seed": t.seed,
                **settings,
                "accuracy_type": 0.5,
                "accuracy_oriented": accuracy,
                "accuracy_two_step": None if t.seed == 0 else accuracy,
                "mean_conflict": 0.0,
            }
        )
    elapsed = tuple({"total": 1.0, "cpu": 0.5} for _ in tasks)
    return SweepResult(
        tasks=tuple(tasks),
        rows=tuple(rows),
        elapsed_s=elapsed,
        parameters=("fusion.strategy", "evidence.zeta"),
        wall_s=2.0,
        jobs=2,
    )


def test_write_sweep_files_and_pictures(tiny: Scenario, tmp_path: Path) -> None:
    result = _synthetic(tiny)
    paths = write_sweep(result, tmp_path)
    assert sorted(k for k in paths if k.startswith("plot:")) == [
        "plot:c-evidence.zeta",
        "plot:c-fusion.strategy",
        "plot:c-robots",
    ]
    for key, path in paths.items():
        if key.startswith("plot:"):
            assert path.read_bytes()[:4] == b"\x89PNG"
    rows = _read(tmp_path / "results.csv")
    assert len(rows) == 24
    assert rows[0]["accuracy_two_step"] == ""  # a missing value is an empty cell
    summary = (tmp_path / "summary.md").read_text()
    # cell (robots 2, consensus, zeta 0.1): accuracies 0.61, 0.62, 0.63
    half = 2 * 4.302652729749464 * 0.01 / math.sqrt(3) / 2
    line = next(
        row for row in summary.splitlines() if row.startswith("| c | 2 | consensus | 0.1 | 3 |")
    )
    assert f"0.620 [{0.62 - half:.3f}, {0.62 + half:.3f}]" in line
    gains = summary.partition("## Team against a single robot")[2]
    # equal spreads and sizes: Welch's df = 4, t(0.975, 4) = 2.776445105
    welch = 2.7764451051977934 * math.sqrt(2 * 0.0001 / 3)
    assert f"| c | 2 | consensus | 0.1 | 0.300 [{0.3 - welch:.3f}, {0.3 + welch:.3f}] |" in gains
    timings = _read(tmp_path / "timings.csv")
    assert timings[0]["cpu_s"] == "0.5"


def test_gains_need_a_single_robot(tiny: Scenario) -> None:
    result = _synthetic(tiny)
    keep = [i for i, t in enumerate(result.tasks) if t.robots == 2]
    teams_only = SweepResult(
        tasks=tuple(result.tasks[i] for i in keep),
        rows=tuple(result.rows[i] for i in keep),
        elapsed_s=tuple(result.elapsed_s[i] for i in keep),
        parameters=result.parameters,
        wall_s=1.0,
        jobs=1,
    )
    assert format_gains(teams_only) == ""


def test_perception_and_local_map_are_swept_on_the_runner(l_turn: Scenario) -> None:
    tasks = expand_grid(
        [l_turn],
        robots=[2],
        seeds=1,
        parameters=[
            parse_parameter("perception.min_length_m=0.25,5"),
            parse_parameter("local_map.near_m=0.75"),
        ],
    )
    assert [t.settings for t in tasks] == [
        (("perception.min_length_m", "0.25"), ("local_map.near_m", "0.75")),
        (("perception.min_length_m", "5"), ("local_map.near_m", "0.75")),
    ]
    assert tasks[1].perception is not None
    assert tasks[1].perception.min_length_m == 5.0
    assert tasks[1].local_map is not None
    assert tasks[1].local_map.near_m == 0.75
    assert tasks[0].scenario == tasks[1].scenario == l_turn  # not a scenario setting
    result = run_sweep(tasks, jobs=1)
    normal, blind = (row["accuracy_oriented"] for row in result.rows)
    assert normal > 0.8
    assert blind < 0.5  # no segment is 5 m long: no feature, every step ambiguous but none
    # no sweep: the runner's defaults
    assert expand_grid([l_turn], seeds=1)[0].perception is None


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("perception.min_points=0", "perception.min_points=0"),
        ("perception.min_points=2.5", "min_points"),
        ("local_map.near_m=-1", "local_map.near_m=-1"),
    ],
)
def test_bad_perception_values_are_refused_before_running(
    l_turn: Scenario, text: str, fragment: str
) -> None:
    with pytest.raises(SweepError, match=fragment.replace(".", r"\.")):
        expand_grid([l_turn], seeds=1, parameters=[parse_parameter(text)])


def test_unknown_perception_key() -> None:
    with pytest.raises(SweepError, match="unknown key 'gap'"):
        parse_parameter("perception.gap=0.3")


def test_apply_settings_refuses_a_runner_table(tiny: Scenario) -> None:
    with pytest.raises(ScenarioError, match="not a table of the scenario"):
        apply_settings(tiny, [("perception.gap_m", 0.3)])
