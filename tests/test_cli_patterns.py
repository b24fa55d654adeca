"""The patterns, evidence and fuse commands, through tbmap.cli.main."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tbmap.belief import MassFunction
from tbmap.cli import main
from tbmap.evidence import assign


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_patterns_prints_the_oriented_library_as_a_table(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = run(capsys, "patterns")
    assert code == 0
    lines = out.splitlines()
    assert lines[0].split() == ["pattern", "type", "labels", "|F|", "pair", "features"]
    assert len(lines) == 2 + 15
    assert lines[2].split() == ["O:NS", "O", "W_E", "W_W", "3", "W_E+W_W"]
    assert lines[-1].split()[:7] == ["X:NESW", "X", "C_NE", "C_SE", "C_SW", "C_NW", "10"]


def test_patterns_prints_the_type_frame(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "patterns", "--frame", "type")
    assert code == 0
    rows = {line.split()[0]: line.split() for line in out.splitlines()[2:]}
    assert list(rows) == ["L", "O", "D", "T", "X"]
    assert rows["T"][-2:] == ["W+C:away", "C+C:adjacent"]


def test_evidence_prints_the_assignment_in_the_belief_cores_json(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = run(capsys, "evidence", "--frame", "type", "--zeta", "0.2", "C_SE")
    assert code == 0
    m = MassFunction.from_json(out)
    assert m == assign(["C_SE"], frame="type", zeta=0.2)


def test_evidence_without_labels_is_vacuous(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "evidence")
    assert code == 0
    m = MassFunction.from_json(out)
    assert m == MassFunction.vacuous(m.frame)


def test_fuse_shows_each_robot_the_combination_and_both_decisions(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = run(capsys, "fuse", "--robot", "W_W", "--robot", "W_E", "--frame", "type")
    assert code == 0
    assert "robot 1 [W_W]: {O,T}=0.9;{L,O,D,T,X}=0.1" in out
    assert "combination: {O,T}=0.99;{L,O,D,T,X}=0.01" in out
    assert "joint: oriented O:NS" in out
    assert "two-step: oriented O:NS" in out
    assert "type ambiguous {O,T}" in out
    assert "T 0.81" in out


def test_fuse_json_carries_assignments_and_decisions(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = run(capsys, "fuse", "--robot", "C_SE", "--robot", "", "--json")
    assert code == 0
    data = json.loads(out)
    assert [r["labels"] for r in data["robots"]] == [["C_SE"], []]
    second = MassFunction.from_json_dict(data["robots"][1]["assignment"])
    assert second == MassFunction.vacuous(second.frame)
    assert data["joint"]["oriented"]["estimate"] == "L:ES"
    assert data["two_step"]["type"]["top"] == ["L", "X"]


def test_a_user_library_is_used_by_every_command(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(
        '[[pattern]]\nname = "hall"\ntype = "O"\nlabels = ["W_E", "W_W"]\n'
        '[[pattern]]\nname = "nook"\ntype = "D"\nlabels = ["V_NE", "V_NW"]\n',
        encoding="utf-8",
    )
    code, out, _ = run(capsys, "patterns", "--library", str(path))
    assert code == 0
    assert [line.split()[0] for line in out.splitlines()[2:]] == ["hall", "nook"]
    code, out, _ = run(capsys, "evidence", "--library", str(path), "W_E")
    assert MassFunction.from_json(out).frame.elements == ("hall", "nook")
    code, out, _ = run(capsys, "fuse", "--library", str(path), "--robot", "W_E")
    assert code == 0
    assert "joint: oriented hall" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["evidence", "W_Q"], "unknown atomic label 'W_Q'"),
        (["fuse", "--robot", "W_N", "--robot", "X_1"], "unknown atomic label 'X_1'"),
        (["evidence", "--eta", "0.8", "--zeta", "0.3", "W_N"], "eta + zeta must not exceed 1"),
        (["evidence", "--zeta", "-1", "W_N"], "zeta must be in [0, 1]"),
        (["evidence", "--quality", "2", "W_N"], "quality must be in [0, 1]"),
        (["patterns", "--library", "MISSING"], "No such file or directory"),
    ],
)
def test_user_mistakes_are_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1
    assert message in err


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[[pattern\n", "malformed TOML"),
        (
            '[[pattern]]\nname = "a"\ntype = "A"\nlabels = ["W_N", "W_S"]\n'
            '[[pattern]]\nname = "b"\ntype = "B"\nlabels = ["W_N"]\n',
            "property (1) fails in the oriented frame: F(b) is inside F(a)",
        ),
    ],
)
def test_broken_libraries_are_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, text: str, message: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    for argv in (["patterns"], ["evidence", "W_N"], ["fuse", "--robot", "W_N"]):
        code, _, err = run(capsys, *argv, "--library", str(path))
        assert code == 2
        assert len(err.strip().splitlines()) == 1
        assert message in err
        assert str(path) in err
