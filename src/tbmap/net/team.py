"""A team of robot processes on loopback: start them, wait for them, gather their outputs.

:func:`launch_team` starts ``python -m tbmap robot`` once per robot, each listening on
its own free ``tcp/127.0.0.1`` port and connecting to its teammates', with the team key
in its environment; :func:`run_team` waits for them (with a timeout; every process still
running then is killed) and writes the team's ``summary.json`` over the robots'
``robot-K/summary.json``.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import socket
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tbmap.errors import TbmapError
from tbmap.net.messages import KEY_ENV

__all__ = ["TeamProcesses", "free_ports", "launch_team", "run_team", "team_summary"]


def free_ports(count: int) -> list[int]:
    """Return ``count`` distinct TCP ports of 127.0.0.1 free at the time of the call."""
    sockets = []
    try:
        for _ in range(count):
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.bind(("127.0.0.1", 0))
            sockets.append(s)
        return [s.getsockname()[1] for s in sockets]
    finally:
        for s in sockets:
            s.close()


@dataclass(frozen=True, slots=True)
class TeamProcesses:
    """The robot processes of a team, and where each writes."""

    processes: tuple[subprocess.Popen[bytes], ...]
    out_dirs: tuple[Path, ...]
    endpoints: tuple[str, ...]

    def kill(self) -> None:
        """Kill every process still running and reap it."""
        for process in self.processes:
            if process.poll() is None:
                process.kill()
        for process in self.processes:
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.wait(timeout=10.0)


def launch_team(
    scenario: str | Path,
    *,
    robots: int,
    out_dir: str | Path,
    key: bytes,
    team: str = "team",
    seed: int = 0,
    noise: bool = True,
    extra_args: Sequence[str] = (),
    robot_args: dict[int, Sequence[str]] | None = None,
) -> TeamProcesses:
    """Start one ``tbmap robot`` process per robot on loopback; return them at once.

    Each robot writes into ``out_dir/robot-K`` (``steps.csv``, ``summary.json``, and its
    standard output and error in ``log.txt``).
    """
    if robots < 1:
        msg = f"a team needs at least one robot, got {robots}"
        raise TbmapError(msg)
    out = Path(out_dir)
    ports = free_ports(robots)
    endpoints = tuple(f"tcp/127.0.0.1:{port}" for port in ports)
    env = dict(os.environ)
    env[KEY_ENV] = key.decode("latin-1")
    processes = []
    dirs = []
    try:
        for k in range(robots):
            robot_dir = out / f"robot-{k}"
            robot_dir.mkdir(parents=True, exist_ok=True)
            dirs.append(robot_dir)
            command = [
                sys.executable,
                "-m",
                "tbmap",
                "robot",
                "--team",
                team,
                "--id",
                str(k),
                "--robots",
                str(robots),
                "--scenario",
                str(scenario),
                "--seed",
                str(seed),
                "--listen",
                endpoints[k],
                "--out",
                str(robot_dir),
                *(["--no-noise"] if not noise else []),
                *extra_args,
                *((robot_args or {}).get(k, ())),
            ]
            others = [e for j, e in enumerate(endpoints) if j != k]
            if others:
                command += ["--connect", *others]
            with (robot_dir / "log.txt").open("wb") as log:
                processes.append(
                    subprocess.Popen(
                        command,
                        stdin=subprocess.DEVNULL,
                        stdout=log,
                        stderr=subprocess.STDOUT,
                        env=env,
                    )
                )
    except BaseException:
        TeamProcesses(tuple(processes), tuple(dirs), endpoints).kill()
        raise
    return TeamProcesses(tuple(processes), tuple(dirs), endpoints)


def team_summary(out_dirs: Sequence[Path], exit_codes: Sequence[int | None]) -> dict[str, Any]:
    """Return the team's summary from its robots' ``summary.json`` files."""
    robots: list[dict[str, Any] | None] = []
    for d in out_dirs:
        path = d / "summary.json"
        robots.append(json.loads(path.read_text(encoding="utf-8")) if path.exists() else None)
    done = [r for r in robots if r is not None]
    agree = None
    if done and len(done) == len(robots):
        agree = all(
            r["estimates_joint"] == done[0]["estimates_joint"]
            and r["estimates_two_step"] == done[0]["estimates_two_step"]
            for r in done
        )
    rejected: dict[str, int] = {}
    for r in done:
        for reason, n in r["rejected"].items():
            rejected[reason] = rejected.get(reason, 0) + n
    return {
        "robots": len(robots),
        "finished": len(done),
        "exit_codes": list(exit_codes),
        "estimates_agree": agree,
        "steps": [None if r is None else r["steps"] for r in robots],
        "steps_with_missing": [None if r is None else r["steps_with_missing"] for r in robots],
        "accuracy_oriented": [None if r is None else r.get("accuracy_oriented") for r in robots],
        "accuracy_two_step": [None if r is None else r.get("accuracy_two_step") for r in robots],
        "bytes_per_step": [None if r is None else r["bytes_per_step"] for r in robots],
        "latency_s_median": [None if r is None else r["latency_s_median"] for r in robots],
        "steady_s": [None if r is None else r.get("steady_s") for r in robots],
        "rejected": dict(sorted(rejected.items())),
    }


def run_team(
    scenario: str | Path,
    *,
    robots: int,
    out_dir: str | Path,
    key: bytes | None = None,
    seed: int = 0,
    noise: bool = True,
    timeout_s: float = 300.0,
    extra_args: Sequence[str] = (),
) -> dict[str, Any]:
    """Run a team of robot processes on loopback and write ``out_dir/summary.json``.

    Parameters
    ----------
    scenario : path
        The scenario file every robot simulates.
    robots : int
        Team size.
    key : bytes, optional
        The team key (default: a fresh random one).
    timeout_s : float
        The whole team's wall-time budget; processes still running then are killed and
        the run is an error.

    Returns
    -------
    dict
        The team summary (also written).

    Raises
    ------
    TbmapError
        A robot failed or the team ran out of time.
    """
    key = secrets.token_hex(16).encode() if key is None else key
    out = Path(out_dir)
    team = launch_team(
        scenario,
        robots=robots,
        out_dir=out,
        key=key,
        seed=seed,
        noise=noise,
        extra_args=extra_args,
    )
    deadline = time.monotonic() + timeout_s
    timed_out = False
    try:
        for process in team.processes:
            try:
                process.wait(timeout=max(deadline - time.monotonic(), 0.0))
            except subprocess.TimeoutExpired:
                timed_out = True
                break
    finally:
        team.kill()
    codes = [p.returncode for p in team.processes]
    summary = team_summary(team.out_dirs, codes)
    summary["scenario"] = str(scenario)
    summary["seed"] = seed
    summary["noise"] = noise
    summary["endpoints"] = list(team.endpoints)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(
        json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8"
    )
    if timed_out:
        msg = f"the team did not finish within {timeout_s:g} s (robots killed)"
        raise TbmapError(msg)
    failed = [k for k, code in enumerate(codes) if code != 0]
    if failed:
        msg = f"robots {failed} failed; see {out}/robot-K/log.txt"
        raise TbmapError(msg)
    return summary
