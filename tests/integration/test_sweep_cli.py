"""``tbmap sweep`` end to end: files into tmp_path, user mistakes, a local Dask cluster."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from tbmap.cli import main

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
L_TURN = str(SCENARIOS / "paper-3-l-turn.toml")
TINY = ["--seeds", "1", "--period", "2", "--no-plots"]


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8", newline="") as handle:
        return list(csv.DictReader(handle))


def test_sweep_writes_results_summary_and_plots(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "sweep"
    code = main(
        [
            "sweep",
            L_TURN,
            "--robots",
            "1,2",
            "--seeds",
            "2",
            "--period",
            "2",
            "--param",
            "sensor.noise=0,1",
            "--jobs",
            "1",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    rows = _rows(out / "results.csv")
    assert len(rows) == 2 * 2 * 2
    assert list(rows[0])[:4] == ["scenario", "robots", "seed", "sensor.noise"]
    assert [(r["robots"], r["sensor.noise"], r["seed"]) for r in rows[:3]] == [
        ("1", "0", "0"),
        ("1", "0", "1"),
        ("1", "1", "0"),
    ]
    for row in rows:
        assert row["scenario"] == "paper-3-l-turn"
        for key in ("accuracy_type", "accuracy_oriented", "accuracy_two_step"):
            assert 0.0 <= float(row[key]) <= 1.0
    # a noise-free sensor gives the same run whatever the seed
    quiet = [r for r in rows if r["sensor.noise"] == "0" and r["robots"] == "2"]
    assert quiet[0]["accuracy_oriented"] == quiet[1]["accuracy_oriented"]
    summary = (out / "summary.md").read_text()
    assert "95% Student t-interval" in summary
    table, _, gains = summary.partition("## Team against a single robot")
    assert table.count("| paper-3-l-turn |") == 4
    assert gains.count("| paper-3-l-turn | 2 |") == 2  # one per noise setting
    info = json.loads((out / "sweep.json").read_text())
    assert info["runs"] == 8
    assert info["parameters"] == {"sensor.noise": ["0", "1"]}
    assert info["wall_s"] > 0
    plots = sorted(p.name for p in (out / "plots").iterdir())
    assert plots == ["paper-3-l-turn-robots.png", "paper-3-l-turn-sensor.noise.png"]
    for name in plots:
        assert (out / "plots" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    printed = capsys.readouterr().out
    assert "8 runs with 1 process(es)" in printed
    assert "oriented, joint" in printed


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (["--param", "evidence.zeta"], "expected TABLE.KEY=v1,v2"),
        (["--param", "evidence.theta=1"], "unknown key 'theta'"),
        (["--param", "evidence.zeta=0,2"], "--param evidence.zeta=2: zeta: must be in [0, 1]"),
        (["--param", "sensor.noise=-1"], "multiplier must be >= 0"),
        (["--param", "robots.count=1,2"], "with --robots"),
        (["--robots", "1,1"], "distinct"),
        (["--robots", "1,40"], "--robots 40"),
    ],
)
def test_sweep_user_mistakes_are_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], fragment: str
) -> None:
    code = main(["sweep", L_TURN, *TINY, "--out", str(tmp_path / "x"), *extra])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("tbmap: error: ")
    assert fragment in err
    assert "\n" not in err
    assert not (tmp_path / "x").exists()  # checked before anything ran


def test_sweep_argument_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", L_TURN, "--jobs", "0", "--out", str(tmp_path)]) == 2
    assert "positive whole number" in capsys.readouterr().err
    assert main(["sweep", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "cannot read the scenario" in capsys.readouterr().err


def test_sweep_on_a_local_dask_cluster_gives_the_same_results(tmp_path: Path) -> None:
    import dask.distributed as distributed  # in the dev extra: this test never skips

    local = tmp_path / "local"
    args = [L_TURN, "--robots", "1,2", *TINY]
    assert main(["sweep", *args, "--jobs", "2", "--out", str(local)]) == 0
    remote = tmp_path / "remote"
    # no warning filter: Dask raises none here, and pytest turns any into an error
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        scheduler_port=0,
        dashboard_address=None,
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        code = main(["sweep", *args, "--cluster", address, "--out", str(remote)])
    assert code == 0
    assert (remote / "results.csv").read_bytes() == (local / "results.csv").read_bytes()
    info = json.loads((remote / "sweep.json").read_text())
    assert info["cluster"] == address
    assert info["jobs"] == 0


def test_sweep_unreachable_cluster_is_one_line(tmp_path: Path) -> None:
    from tbmap.errors import SweepError
    from tbmap.experiments.sweep import expand_grid, run_sweep
    from tbmap.sim import load_scenario

    tasks = expand_grid([load_scenario(L_TURN)], robots=[1], seeds=1, period_s=2.0)
    with pytest.raises(SweepError, match=r"cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        run_sweep(tasks, cluster="tcp://127.0.0.1:9", timeout_s=1.0)


def test_sweep_malformed_cluster_address_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["sweep", L_TURN, *TINY, "--cluster", "nonsense", "--out", str(tmp_path / "x")])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("tbmap: error: --cluster 'nonsense': not a scheduler address")
    assert "\n" not in err
