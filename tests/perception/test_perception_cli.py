"""``tbmap perceive``: one robot's local map of a saved run, drawn and summarised."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tbmap.cli import main
from tbmap.sim import load_scenario, run_simulation, save_run

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "paper-3-l-turn.toml"


@pytest.fixture(scope="module")
def run_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    run = run_simulation(load_scenario(SCENARIO), seed=0, noise=False)
    return save_run(run, tmp_path_factory.mktemp("run") / "l-turn.npz")


def test_perceive_draws_and_reports_the_turn(
    run_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tbmap.sim import load_run

    start, stop = load_run(run_file).turns()[0]
    at = stop - 0.1  # the end of the 360-degree turn in the L-turn
    code = main(
        ["perceive", str(run_file), "--robot", "1", "--at", f"{at}", "--out", str(tmp_path)]
    )
    assert code == 0
    out = capsys.readouterr().out
    pictures = list(tmp_path.glob("l-turn-robot1-t*.png"))
    reports = list(tmp_path.glob("l-turn-robot1-t*.json"))
    assert len(pictures) == 1
    assert len(reports) == 1
    assert pictures[0].read_bytes()[:4] == b"\x89PNG"
    report = json.loads(reports[0].read_text(encoding="utf-8"))
    assert report["truth"] == "L:ES"
    assert report["labels"] == ["C_SE", "V_NW"]
    assert report["window_start_s"] <= start + 0.5
    assert {e["label"] for e in report["elements"]} == {"C_SE", "V_NW"}
    assert "C_SE, V_NW" in out


def test_perceive_defaults_to_the_end_of_the_run(run_file: Path, tmp_path: Path) -> None:
    assert main(["perceive", str(run_file), "--out", str(tmp_path)]) == 0
    assert len(list(tmp_path.glob("*.png"))) == 1


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--robot", "5"], "--robot must be in [0, 1]"),
        (["--at", "-3"], "--at must be in"),
        (["--at", "1e6"], "--at must be in"),
    ],
)
def test_perceive_rejects_bad_arguments(
    run_file: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    extra: list[str],
    message: str,
) -> None:
    assert main(["perceive", str(run_file), "--out", str(tmp_path), *extra]) == 2
    assert message in capsys.readouterr().err


def test_perceive_rejects_a_file_that_is_no_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bogus = tmp_path / "bogus.npz"
    bogus.write_text("not a run", encoding="utf-8")
    assert main(["perceive", str(bogus), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tbmap: error:")
    assert "Traceback" not in err
