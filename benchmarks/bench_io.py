"""Scans per second on the shared CARMEN logs: reading, and replaying through the pipeline.

Cases, for each log in ``../shared/data/carmen/``:

- ``read_carmen``: the log into ``Scan`` records (gunzip, parse, validate), against the
  baseline of gunzipping and splitting every line into words, nothing more;
- ``replay``: the whole pipeline with a virtual team of 2 laser robots (virtual sectors,
  local maps, Hough perception, evidence, joint and two-step decisions, places), and with
  2 infrared robots, against the baseline of 1 laser robot (the same pipeline with one
  perception per step instead of two).

Prints medians over repeats and ratios to the baselines. ``--quick`` replays the first
300 scans of each log once; the full run replays the whole logs.
"""

from __future__ import annotations

import gzip
import statistics
import time
from collections.abc import Callable
from pathlib import Path

from tbmap.io import read_carmen
from tbmap.io.replay import ReplayConfig, replay

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "carmen"
LOGS = ("intel-corrected.log.gz", "freiburg-079-corrected.log.gz")


def _median_time(function: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _split_only(path: Path) -> int:
    with gzip.open(path, "rt", encoding="utf-8") as stream:
        return sum(len(line.split()) for line in stream)


def _row(log: str, case: str, scans: int, seconds: float, baseline: float) -> None:
    print(
        f"{log:32} {case:28} {scans:6d} {seconds:9.3f} {scans / seconds:9.0f} "
        f"{baseline / seconds:7.2f}"
    )


def run(quick: bool) -> None:
    """Print the table of scans per second."""
    data = DATA
    if not data.is_dir():  # a worktree: shared/ is two levels up
        data = Path(__file__).resolve().parents[1] / ".." / ".." / "shared" / "data" / "carmen"
    repeats = 1 if quick else 3
    extent = "the first 300 scans" if quick else "whole logs"
    print(f"medians of {repeats} run(s); replay of {extent}; ratio: baseline time / time\n")
    print(f"{'log':32} {'case':28} {'scans':>6} {'median s':>9} {'scans/s':>9} {'ratio':>7}")
    for name in LOGS:
        path = data / name
        log = read_carmen(path)
        n = len(log.scans)
        base = _median_time(lambda path=path: _split_only(path), repeats)
        read = _median_time(lambda path=path: read_carmen(path), repeats)
        _row(name, "baseline: gunzip + split", n, base, base)
        _row(name, "read_carmen", n, read, base)
        scans = log.scans[:300] if quick else log.scans
        cases = {
            "baseline: replay 1 laser": ReplayConfig(sensor="laser", n_robots=1),
            "replay 2 laser": ReplayConfig(sensor="laser", n_robots=2),
            "replay 2 ir5": ReplayConfig(sensor="ir5", n_robots=2),
        }
        seconds = {
            case: _median_time(lambda c=config, s=scans: replay(s, config=c), repeats)
            for case, config in cases.items()
        }
        one = seconds["baseline: replay 1 laser"]
        for case, t in seconds.items():
            _row(name, case, len(scans), t, one)
