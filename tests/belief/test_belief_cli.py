"""The belief commands: combine, pignistic, demo; bad input is one line and exit code 2."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from tbmap.belief import MassFunction
from tbmap.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _write(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def _example(name: str) -> str:
    return str(EXAMPLES / f"{name}.json")


def test_combine_prints_the_conjunctive_combination(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["combine", _example("abcd_m1"), _example("abcd_m2")]) == 0
    result = MassFunction.from_json(capsys.readouterr().out)
    assert result.conflict == pytest.approx(0.45)


@pytest.mark.parametrize(
    ("rule", "expected"),
    [("dempster", {"{tumour}": 1.0}), ("conjunctive", {"{}": 0.9999, "{tumour}": 0.0001})],
)
def test_combine_rules(
    rule: str, expected: dict[str, float], capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["combine", "--rule", rule, _example("zadeh_doctor1"), _example("zadeh_doctor2")]
    assert main(argv) == 0
    result = MassFunction.from_json(capsys.readouterr().out)
    got = {result.frame.format(k): v for k, v in result.focal.items()}
    assert got == pytest.approx(expected)


def test_combine_disjunctive_and_stdin(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (EXAMPLES / "classes_m1.json").read_text(encoding="utf-8")
    monkeypatch.setattr("sys.stdin", io.StringIO(text))
    assert main(["combine", "--rule", "disjunctive", "-", _example("classes_m2")]) == 0
    result = MassFunction.from_json(capsys.readouterr().out)
    assert result.to_dense().tolist() == pytest.approx([0, 0.15, 0.28, 0.57])


def test_pignistic_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["pignistic", _example("abcd_m1")]) == 0
    assert json.loads(capsys.readouterr().out) == pytest.approx(
        {"a": 0.525, "b": 0.275, "c": 0.075, "d": 0.125}
    )


GOOD = '{"frame": ["a", "b"], "masses": [{"set": ["a"], "mass": 1.0}]}'


@pytest.mark.parametrize(
    ("texts", "argv_extra", "match"),
    [
        (["{not json"], [], "malformed JSON"),
        (['{"frame": ["a"], "masses": [{"set": ["z"], "mass": 1.0}]}'], [], "not an element"),
        (
            [
                '{"frame": ["a", "b"], "masses": [{"set": ["a"], "mass": -0.5},'
                ' {"set": ["b"], "mass": 1.5}]}'
            ],
            [],
            "finite and >= 0",
        ),
        (['{"frame": ["a"], "masses": [{"set": ["a"], "mass": NaN}]}'], [], "finite and >= 0"),
        (['{"frame": ["a", "b"], "masses": [{"set": ["a"], "mass": 0.5}]}'], [], "sum to 1"),
        ([GOOD, '{"frame": ["a", "c"], "masses": [{"set": ["a"], "mass": 1.0}]}'], [], "frame"),
        (
            [GOOD, '{"frame": ["a", "b"], "masses": [{"set": ["b"], "mass": 1.0}]}'],
            ["--rule", "dempster"],
            "total conflict",
        ),
        (['{"frame": ["a"], "masses": {}}'], [], "masses"),
        (["[1, 2]"], [], "JSON object"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    texts: list[str],
    argv_extra: list[str],
    match: str,
) -> None:
    files = [_write(tmp_path, f"m{i}.json", text) for i, text in enumerate(texts)]
    assert main(["combine", *argv_extra, *files]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("tbmap: error:")
    assert match in lines[0]


def test_missing_file_and_pignistic_of_total_conflict(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["combine", str(tmp_path / "missing.json")]) == 2
    assert "missing.json" in capsys.readouterr().err
    path = _write(tmp_path, "k.json", '{"frame": ["a"], "masses": [{"set": [], "mass": 1.0}]}')
    assert main(["pignistic", path]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "empty set" in err


def test_examples_prints_the_table_of_the_examples(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["examples"]) == 0
    out = capsys.readouterr().out
    assert "paper Fig. 10" in out
    assert "tumour (1.000)" in out
    row = next(line for line in out.splitlines() if line.startswith("two classes"))
    assert "0.719" in row


def test_examples_with_a_missing_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["examples", "--examples", str(tmp_path / "none")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_unreadable_inputs_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    binary = tmp_path / "binary.json"
    binary.write_bytes(b"\xff\xfe\x00")
    for argv in (["combine", str(binary)], ["combine", str(tmp_path)]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1
        assert err.startswith("tbmap: error:")
