"""Robots as separate processes over Zenoh on loopback: equality, a killed robot, a rogue.

Every test is bounded: the team's processes have a wall-time budget and are killed in
``finally``; endpoints are tcp/127.0.0.1 on free ports; multicast scouting is off.
"""

from __future__ import annotations

import json
import os
import subprocess
import threading
import time
from pathlib import Path

import pytest
from net_helpers import (
    BUDGET_S,
    KEY,
    SCENARIO,
    SEED,
    estimates,
    reference,
    reference_estimates,
    wait_all,
)

from tbmap.cli import main
from tbmap.fusion.messages import frame_id
from tbmap.net.messages import VERSION, BbaMessage, Phase, sign
from tbmap.net.robot import plan_robot
from tbmap.net.team import free_ports, launch_team
from tbmap.net.zenoh_transport import ZenohTransport
from tbmap.patterns import default_library
from tbmap.sim import load_scenario


def test_team_over_zenoh_decides_as_the_in_process_run(tmp_path: Path) -> None:
    out = tmp_path / "team"
    code = main(
        [
            "team",
            str(SCENARIO),
            "--robots",
            "2",
            "--transport",
            "zenoh",
            "--seed",
            str(SEED),
            "--out",
            str(out),
            "--timeout",
            str(BUDGET_S),
            "--step-timeout",
            "10",
        ]
    )
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["finished"] == 2
    assert summary["estimates_agree"] is True
    assert summary["steps_with_missing"] == [0, 0]
    expected = reference_estimates()
    for k in range(2):
        got = estimates(out / f"robot-{k}" / "steps.csv")
        for column, values in expected.items():
            assert got[column] == values, (k, column)
        robot = json.loads((out / f"robot-{k}" / "summary.json").read_text())
        assert robot["steps"] == len(reference().records)
        assert set(robot["rejected"]) <= {"duplicate"}


def test_a_killed_robot_is_recorded_missing_and_the_others_go_on(tmp_path: Path) -> None:
    team = launch_team(
        SCENARIO,
        robots=3,
        out_dir=tmp_path,
        key=KEY,
        seed=SEED,
        extra_args=["--pace", "0.05", "--step-timeout", "3.0", "--join-timeout", "60"],
    )
    try:
        victim = team.processes[2]
        log = team.out_dirs[2] / "log.txt"
        deadline = time.monotonic() + BUDGET_S
        while "step 10 " not in log.read_text(errors="replace"):
            assert victim.poll() is None, log.read_text(errors="replace")
            assert time.monotonic() < deadline, "robot 2 never reached step 10"
            time.sleep(0.02)
        victim.kill()
        victim.wait(timeout=10.0)
        for process in team.processes[:2]:
            assert process.wait(timeout=max(deadline - time.monotonic(), 0.1)) == 0
    finally:
        team.kill()
    steps = len(plan_robot(load_scenario(SCENARIO).with_robots(3), 0, seed=SEED))
    for k in range(2):
        missing = estimates(team.out_dirs[k] / "steps.csv")["missing"]
        assert len(missing) == steps  # no step lost
        assert set(missing) <= {"", "2"}
        assert all(m == "" for m in missing[:10])
        first = missing.index("2")
        assert all(m == "2" for m in missing[first:])  # a dead robot never comes back


def rogue_messages() -> list[bytes]:
    library = default_library()
    types = library.frame("type")
    t = frame_id(types)

    def body(**changes: object) -> BbaMessage:
        fields: dict[str, object] = {
            "version": VERSION,
            "team": "team",
            "robot": 1,
            "seq": 5 * 3 + Phase.TYPE,
            "step": 5,
            "phase": Phase.TYPE,
            "time_s": 6.0,
            "frame": t,
            "focal": [(1, 1.0)],
        }
        fields.update(changes)
        return BbaMessage(**fields)  # type: ignore[arg-type]

    return [
        sign(body(), b"not the team key"),  # no key
        b"\xc1garbage" * 10,  # garbage bytes (fail the MAC)
        b"tiny",  # too short to carry a MAC
        sign(body(focal=[(1, 1.0), (2, 1.0)]), KEY),  # masses summing to 2
        sign(body(frame=t ^ 0xFFFF), KEY),  # wrong frame id
    ]


def test_a_rogue_publisher_is_rejected_and_counted(tmp_path: Path) -> None:
    # The rogue listens first and every robot connects to it from its start, so its
    # messages reach the robots during their whole run.
    endpoint = f"tcp/127.0.0.1:{free_ports(1)[0]}"
    rogue = ZenohTransport(team="team", robot=1, listen=[endpoint], connect=[])
    try:
        team = launch_team(
            SCENARIO,
            robots=2,
            out_dir=tmp_path,
            key=KEY,
            seed=SEED,
            extra_args=[
                "--pace",
                "0.05",
                "--step-timeout",
                "10",
                "--join-timeout",
                "60",
                "--connect",
                endpoint,
            ],
        )
    except BaseException:
        rogue.close()
        raise
    stop = threading.Event()

    def attack() -> None:
        attacks = rogue_messages()
        while not stop.is_set():
            for data in attacks:
                rogue.publish(data)
            stop.wait(0.05)

    thread = threading.Thread(target=attack, daemon=True)
    thread.start()
    try:
        codes = wait_all(team, BUDGET_S)
    finally:
        stop.set()
        thread.join(timeout=10.0)
        rogue.close()
        team.kill()
    assert codes == [0, 0]
    expected = reference_estimates()
    for k in range(2):
        got = estimates(team.out_dirs[k] / "steps.csv")
        for column, values in expected.items():
            assert got[column] == values, (k, column)
        rejected = json.loads((team.out_dirs[k] / "summary.json").read_text())["rejected"]
        assert rejected.get("mac", 0) >= 2
        assert rejected.get("malformed", 0) >= 1
        assert rejected.get("mass", 0) >= 1
        assert rejected.get("frame", 0) >= 1
        assert set(rejected) <= {"mac", "malformed", "mass", "frame", "duplicate"}


def test_the_robot_command_needs_a_key(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("TBMAP_TEAM_KEY", raising=False)
    code = main(
        ["robot", "--team", "t", "--id", "0", "--scenario", str(SCENARIO), "--out", str(tmp_path)]
    )
    assert code == 2
    assert "no team key" in capsys.readouterr().err


def test_a_restarted_robot_rejoins_and_its_teammate_uses_it_again(tmp_path: Path) -> None:
    team = launch_team(
        SCENARIO,
        robots=2,
        out_dir=tmp_path,
        key=KEY,
        seed=SEED,
        # Robot 1 stays down longer than the step timeout: robot 0 goes on without it.
        extra_args=["--pace", "0.1", "--step-timeout", "1.0", "--join-timeout", "60"],
    )
    restarted: subprocess.Popen[bytes] | None = None
    again = tmp_path / "robot-1-again"
    try:
        victim = team.processes[1]
        log = team.out_dirs[1] / "log.txt"
        deadline = time.monotonic() + BUDGET_S
        while "step 10 " not in log.read_text(errors="replace"):
            assert victim.poll() is None, log.read_text(errors="replace")
            assert time.monotonic() < deadline, "robot 1 never reached step 10"
            time.sleep(0.02)
        victim.kill()
        victim.wait(timeout=10.0)
        time.sleep(1.5)
        command = [str(a) for a in victim.args]  # type: ignore[union-attr]
        command[command.index("--out") + 1] = str(again)
        env = {**os.environ, "TBMAP_TEAM_KEY": KEY.decode()}
        again.mkdir()
        with (again / "log.txt").open("wb") as out:
            restarted = subprocess.Popen(
                [*command, "--resume"], stdout=out, stderr=subprocess.STDOUT, env=env
            )
        assert team.processes[0].wait(timeout=max(deadline - time.monotonic(), 0.1)) == 0
        assert restarted.wait(timeout=max(deadline - time.monotonic(), 0.1)) == 0
    finally:
        if restarted is not None and restarted.poll() is None:
            restarted.kill()
            restarted.wait(timeout=10.0)
        team.kill()
    missing = estimates(team.out_dirs[0] / "steps.csv")["missing"]
    assert len(missing) == len(reference().records)
    assert set(missing) <= {"", "1"}
    assert all(m == "" for m in missing[:10])
    gone = [i for i, m in enumerate(missing) if m == "1"]
    assert gone, "robot 1 was never missed"
    assert gone == list(range(gone[0], gone[-1] + 1))  # one outage
    assert gone[-1] < len(missing) - 1  # used again until the end
    assert missing[-1] == ""
    back = estimates(again / "steps.csv")
    assert 0 < len(back["missing"]) < len(missing)
    expected = reference_estimates()
    start = len(missing) - len(back["missing"])
    assert back["joint_estimate"][-5:] == expected["joint_estimate"][start:][-5:]
