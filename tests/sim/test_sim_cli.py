"""The ``scenario show`` and ``simulate`` commands, run through ``tbmap.cli.main``."""

from __future__ import annotations

from pathlib import Path

import pytest

from tbmap.cli import main
from tbmap.sim import load_run

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
PNG = b"\x89PNG\r\n\x1a\n"


def test_scenario_show_prints_and_draws(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "map.png"
    code = main(
        ["scenario", "show", str(SCENARIOS / "paper-1-corridor-t-deadend.toml"), "--out", str(out)]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "paper-1-corridor-t-deadend: 7 x 10 cells of 1.5 m" in text
    assert "places along the route: O:NS -> T:NEW -> O:EW -> D:W" in text
    assert "#DOtooood#" in text
    assert out.read_bytes().startswith(PNG)


def test_scenario_show_without_picture(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenario", "show", str(SCENARIOS / "paper-2-crossing.toml")]) == 0
    assert "O:NS -> X:NESW -> O:NS" in capsys.readouterr().out


def test_simulate_writes_the_run_and_a_picture(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(
        [
            "simulate",
            str(SCENARIOS / "paper-3-l-turn.toml"),
            "--out",
            str(tmp_path),
            "--seed",
            "4",
            "--robots",
            "3",
            "--no-noise",
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "3 robots" in text
    assert "seed 4" in text
    assert "noise off" in text
    run = load_run(tmp_path / "paper-3-l-turn.npz")
    assert run.robots == 3
    assert run.metadata["noise"] is False
    assert (tmp_path / "paper-3-l-turn-readings.png").read_bytes().startswith(PNG)


def test_bad_scenario_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nmap = "#.#"\nroute = [[0, 1], [0, 2]]\n', encoding="utf-8")
    assert main(["scenario", "show", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"tbmap: error: {bad}: route[1]: [0, 2] is a solid cell"
    assert main(["simulate", str(tmp_path / "missing.toml"), "--out", str(tmp_path)]) == 2
    assert "cannot read the scenario" in capsys.readouterr().err
    assert (
        main(
            [
                "simulate",
                str(SCENARIOS / "paper-3-l-turn.toml"),
                "--out",
                str(tmp_path),
                "--robots",
                "0",
            ]
        )
        == 2
    )
    assert "--robots must be in [1, 64]" in capsys.readouterr().err
