"""Failure cases at the crossing: robot verdicts, counts, the zeta table, the command."""

from __future__ import annotations

import csv
import functools
from pathlib import Path

import pytest

from tbmap.belief import MassFunction
from tbmap.cli import main
from tbmap.evidence import assign
from tbmap.experiments.failures import (
    OUTCOMES,
    count_failures,
    failure_table,
    format_failures,
    robot_verdict,
    write_failures,
)
from tbmap.experiments.sweep import SweepResult, expand_grid, parse_parameter, run_sweep
from tbmap.patterns import oriented_frame
from tbmap.sim import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
CROSSING = SCENARIOS / "paper-2-crossing.toml"


@pytest.mark.parametrize(
    ("labels", "zeta", "verdict"),
    [
        (["C_NE", "C_SE"], 0.0, "right"),  # {T:NES, X}
        (["C_NE", "C_SE"], 0.1, "right"),
        (["W_W"], 0.0, "wrong"),  # {O:NS, T:NES}: the paper's first failure case
        (["W_W"], 0.2, "wrong"),  # m(Omega) = zeta is no evidence for the crossing
        (["V_NW"], 0.1, "wrong"),  # a convex corner: the third failure case
        ([], 0.1, "none"),  # no feature (the second case): vacuous
    ],
)
def test_robot_verdict(labels: list[str], zeta: float, verdict: str) -> None:
    assert robot_verdict(assign(labels, frame="oriented", zeta=zeta), "X:NESW") == verdict


def test_robot_verdict_of_a_total_ignorance_with_conflict() -> None:
    frame = oriented_frame()
    only_empty = MassFunction(frame, {0: 1.0})
    assert robot_verdict(only_empty, "X:NESW") == "wrong"
    assert robot_verdict(MassFunction.vacuous(frame), "X:NESW") == "none"


@pytest.fixture(scope="module")
def crossing_result() -> SweepResult:
    tasks = expand_grid(
        [load_scenario(CROSSING)],
        robots=[3],
        seeds=4,
        parameters=[
            parse_parameter("evidence.zeta=0,0.1"),
            parse_parameter("evidence.zeta_from_quality=false"),
        ],
    )
    return run_sweep(tasks, jobs=1, worker=functools.partial(count_failures, pattern="X"))


def test_counts_add_up(crossing_result: SweepResult) -> None:
    for row in crossing_result.rows:
        assert row["pattern"] == "X"
        assert sum(row[o] for o in OUTCOMES) == row["steps"] > 0
        assert sum(row[f"one_wrong_{o}"] for o in OUTCOMES) == row["one_wrong"]
        assert row["one_wrong"] + row["silent"] <= row["steps"]


def test_zeta_keeps_the_truth_plausible(crossing_result: SweepResult) -> None:
    # zeta > 0 gives every assignment m(Omega) >= zeta: the combination can never veto
    by_zeta: dict[str, int] = {}
    for row in crossing_result.rows:
        by_zeta[row["evidence.zeta"]] = by_zeta.get(row["evidence.zeta"], 0) + row["vetoed"]
    assert by_zeta["0.1"] == 0
    assert by_zeta["0"] > 0


def test_zeta_recovers_the_one_robot_wrong_steps(crossing_result: SweepResult) -> None:
    # measured on seeds 0-3, 3 robots: the same 3 steps with one robot wrong end in total
    # conflict (no estimate) at zeta = 0 and are decided right (X) at zeta = 0.1
    table = {dict(row.settings)["evidence.zeta"]: row for row in failure_table(crossing_result)}
    strict, kept = table["0"], table["0.1"]
    assert strict.counts["one_wrong"] == kept.counts["one_wrong"] > 0
    assert strict.counts["one_wrong_right"] < kept.counts["one_wrong_right"]
    assert strict.counts["one_wrong_ambiguous"] > kept.counts["one_wrong_ambiguous"]
    text = format_failures(list(table.values()))
    assert text.splitlines()[0].startswith("| robots | evidence.zeta |")
    assert len(text.splitlines()) == 2 + 2


def test_write_failures(crossing_result: SweepResult, tmp_path: Path) -> None:
    paths = write_failures(crossing_result, tmp_path)
    assert {p.name for p in paths.values()} == {"failures.csv", "failures.md", "failures.png"}
    with paths["csv"].open(encoding="utf-8", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == len(crossing_result.rows)
    assert paths["png"].stat().st_size > 10_000
    assert "truth vetoed" in paths["md"].read_text(encoding="utf-8")


def test_failures_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "f"
    args = ["failures", str(CROSSING), "--robots", "2", "--seeds", "1", "--zeta", "0,0.1"]
    assert main([*args, "--jobs", "1", "--no-plots", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| 2 | 0 | false | 1 |" in printed
    assert (out / "failures.csv").exists()
    assert (out / "failures.md").exists()
    assert not (out / "failures.png").exists()


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (["--pattern", "Q"], "--pattern must be one of"),
        (["--zeta", "0,2"], "zeta"),
    ],
)
def test_failures_command_errors(
    extra: list[str], fragment: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["failures", str(CROSSING), *extra, "--out", str(tmp_path)]) == 2
    assert fragment in capsys.readouterr().err


def test_failures_command_needs_the_pattern_on_the_route(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    l_turn = SCENARIOS / "paper-3-l-turn.toml"
    assert main(["failures", str(l_turn), "--out", str(tmp_path)]) == 2
    assert "never enters a cell of type X" in capsys.readouterr().err
