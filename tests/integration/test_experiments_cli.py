"""End to end through the command line: ``tbmap run`` and ``tbmap demo`` into tmp_path."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import networkx as nx
import pytest

from tbmap.cli import main
from tbmap.experiments import STEP_COLUMNS

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
PAPER = ["paper-1-corridor-t-deadend", "paper-2-crossing", "paper-3-l-turn"]


@pytest.mark.parametrize("name", [*PAPER, "office-loop"])
def test_run_writes_well_formed_outputs(name: str, tmp_path: Path) -> None:
    out = tmp_path / name
    plots = [] if name == "paper-3-l-turn" else ["--no-plots"]
    code = main(["run", str(SCENARIOS / f"{name}.toml"), "--seed", "1", "--out", str(out), *plots])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "scenario",
        "robots",
        "seed",
        "steps",
        "scored_steps",
        "transition_steps",
        "accuracy_type",
        "accuracy_oriented",
        "accuracy_two_step",
        "mean_conflict",
        "bytes_per_step",
        "places_true",
        "places_found",
        "places_correct",
    ):
        assert key in summary
    assert summary["scenario"] == name
    assert summary["robots"] == 2
    with (out / "steps.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == summary["steps"] > 0
    assert tuple(rows[0]) == STEP_COLUMNS
    assert all(len(row["labels"].split(" | ")) == 2 for row in rows)
    graph = nx.read_graphml(out / "topomap.graphml")
    assert 0 < graph.number_of_nodes() <= summary["places_found"]
    assert json.loads((out / "config.json").read_text())["seed"] == 1
    if not plots:
        assert (out / "timeline.png").stat().st_size > 10_000
        assert (out / "map.png").stat().st_size > 10_000


def test_same_seed_gives_the_same_summary(tmp_path: Path) -> None:
    scenario = str(SCENARIOS / "paper-3-l-turn.toml")
    summaries = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        assert main(["run", scenario, "--seed", "7", "--no-plots", "--out", str(out)]) == 0
        summary = json.loads((out / "summary.json").read_text())
        summary.pop("elapsed_s")
        summaries.append(summary)
    assert summaries[0] == summaries[1]


def test_run_param_sets_the_scenario_and_the_runner_and_is_recorded(tmp_path: Path) -> None:
    scenario = str(SCENARIOS / "paper-3-l-turn.toml")
    plain, tuned = tmp_path / "plain", tmp_path / "tuned"
    assert main(["run", scenario, "--seed", "10", "--no-plots", "--out", str(plain)]) == 0
    params = ["--param", "perception.corner_dist_m=0.35", "--param", "robots.spacing_m=0.3"]
    argv = ["run", scenario, "--seed", "10", "--no-plots", "--out", str(tuned), *params]
    assert main(argv) == 0
    config = json.loads((tuned / "config.json").read_text())
    assert config["perception"]["corner_dist_m"] == 0.35
    assert config["robots"]["spacing_m"] == 0.3
    assert config["seed"] == 10
    assert config["map_from"] == "two-step"
    assert json.loads((tuned / "summary.json").read_text())["places_from"] == "two-step"
    default = json.loads((plain / "config.json").read_text())
    assert default["perception"]["corner_dist_m"] == 0.25
    assert default["local_map"] == config["local_map"]
    # the settings reached the run: its steps differ from the default run's
    assert (tuned / "steps.csv").read_text() != (plain / "steps.csv").read_text()


def test_demo_on_a_short_setting_writes_a_report(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "demo"
    code = main(
        [
            "demo",
            "--out",
            str(out),
            "--scenarios",
            str(SCENARIOS),
            "--only",
            "paper-3-l-turn",
            "--teams",
            "2,1",
        ]
    )
    assert code == 0
    report = (out / "report.md").read_text()
    assert "paper-3-l-turn-2robot/timeline.png" in report
    # each run says where its wrong steps are, and they add up to its scored errors
    summary = json.loads((out / "paper-3-l-turn-2robot" / "summary.json").read_text())
    wrong = round(summary["scored_steps"] * (1.0 - summary["accuracy_oriented"]))
    assert f"Wrong scored steps (joint): {wrong} of {summary['scored_steps']}:" in report
    assert (out / "paper-3-l-turn-1robot" / "map.png").exists()
    printed = capsys.readouterr().out
    assert "paper-3-l-turn" in printed


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "nope.toml", "--out", "x"], "nope.toml"),
        (
            ["run", str(SCENARIOS / "paper-3-l-turn.toml"), "--robots", "0", "--out", "x"],
            "positive",
        ),
        (["demo", "--scenarios", "/nonexistent", "--out", "x"], "nonexistent"),
        (
            [
                "run",
                str(SCENARIOS / "paper-3-l-turn.toml"),
                "--param",
                "evidence.zeta=0,0.1",
                "--out",
                "x",
            ],
            "one value",
        ),
        (
            [
                "run",
                str(SCENARIOS / "paper-3-l-turn.toml"),
                "--param",
                "perception.nope=1",
                "--out",
                "x",
            ],
            "unknown key 'nope'",
        ),
        (
            [
                "run",
                str(SCENARIOS / "paper-3-l-turn.toml"),
                "--param",
                "evidence.zeta=3",
                "--out",
                "x",
            ],
            "zeta",
        ),
    ],
)
def test_user_mistakes_give_one_line_and_exit_2(
    argv: list[str],
    message: str,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err


def test_scenario_defaults_agree_with_the_evidence_defaults() -> None:
    from tbmap import evidence
    from tbmap.sim import EvidenceConfig

    config = EvidenceConfig()
    assert (config.eta, config.zeta) == (evidence.DEFAULT_ETA, evidence.DEFAULT_ZETA)
    assert (config.zeta_min, config.zeta_max) == (
        evidence.DEFAULT_ZETA_MIN,
        evidence.DEFAULT_ZETA_MAX,
    )
