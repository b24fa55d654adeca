"""Failure cases at a junction: one robot wrong, and what the team then decides.

The paper's second experiment (section V, Figs. 8-11) names the ways a two-robot team
misses a crossing: one robot extracts features that no crossing has (a single wall, a
convex corner instead of a concave one), and the team decides a T-junction or an L-turn;
or one robot extracts nothing and T and X stay tied. With ``zeta = 0`` the wrong robot
gives the true pattern no plausibility at all, so no other robot can bring it back; with
``zeta > 0`` the truth keeps ``pl >= zeta`` and more evidence can recover it (Figs. 10-11).

:func:`count_failures` runs one grid cell (a :class:`~tbmap.experiments.sweep.SweepTask`)
and counts, over the scored steps whose true pattern is of the chosen type, how often a
robot was wrong and what the team decided; :func:`failure_table` pools the seeds of each
(team size, zeta) cell. The grid and the worker processes are the sweep's.
"""

from __future__ import annotations

import csv
import math
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tbmap.belief import MassFunction
from tbmap.errors import SweepError
from tbmap.experiments.sweep import SweepResult, SweepTask, mean_interval

__all__ = [
    "OUTCOMES",
    "FailureRow",
    "count_failures",
    "failure_table",
    "format_failures",
    "robot_verdict",
    "write_failures",
]

OUTCOMES = ("right", "T", "L", "other", "ambiguous")
"""What the team decided at a step: the true pattern, a T-junction or an L-turn (the
paper's failure cases), any other wrong pattern, or no estimate (a tie, or total
conflict)."""


def robot_verdict(assignment: MassFunction, truth: str) -> str:
    """Return ``"none"``, ``"right"`` or ``"wrong"`` for one robot's oriented assignment.

    ``"none"``: no evidence (vacuous, or only ``m(Omega)``). ``"wrong"``: the robot's
    features fit no pattern holding the truth (every focal set but Omega excludes it).
    ``"right"``: some focal set other than Omega holds the truth.

    Examples
    --------
    >>> from tbmap.evidence import assign
    >>> robot_verdict(assign(["C_SE", "C_NE"], frame="oriented"), "X:NESW")
    'right'
    >>> robot_verdict(assign(["V_NW"], frame="oriented"), "X:NESW")
    'wrong'
    >>> robot_verdict(assign([], frame="oriented"), "X:NESW")
    'none'
    """
    frame = assignment.frame
    full, bit = frame.full, frame.mask([truth])
    informative = [mask for mask in assignment.focal if mask != full]
    if not informative:
        return "none"
    return "right" if any(mask & bit for mask in informative) else "wrong"


def _outcome(estimate: str | None, truth: str) -> str:
    if estimate is None:
        return "ambiguous"
    if estimate == truth:
        return "right"
    kind = estimate.split(":", 1)[0]
    return kind if kind in ("T", "L") else "other"


def count_failures(
    task: SweepTask, pattern: str = "X"
) -> tuple[int, dict[str, Any], dict[str, float]]:
    """Run one grid cell and count its failure cases (a sweep worker).

    Steps counted: scored steps (SPEC section 11) whose true pattern is of type
    ``pattern`` (bind it with :func:`functools.partial` to pass this as a worker). A
    step is *one robot wrong* when at least one robot is ``"wrong"``
    (:func:`robot_verdict`) and at least one is ``"right"``.

    Returns
    -------
    index, row, wall times
        The row holds the grid keys, ``steps``, ``one_wrong``, ``silent`` (a robot with no
        evidence beside a right one), ``vetoed`` (the team's combination gives the truth
        no plausibility), and for each outcome ``o`` of :data:`OUTCOMES`: ``o`` (over all
        counted steps) and ``one_wrong_o`` (over the one-robot-wrong steps).
    """
    started = time.perf_counter()
    result = task.run(decision="joint")
    counts: Counter[str] = Counter()
    for record in result.records:
        truth = record.truth
        if record.kind != "scored" or truth is None or not truth.startswith(pattern + ":"):
            continue
        verdicts = [robot_verdict(m, truth) for m in record.assignments]
        outcome = _outcome(record.estimate_joint, truth)
        counts["steps"] += 1
        counts[outcome] += 1
        joint = record.joint
        if joint is None or joint.oriented_mass is None:  # decision="joint" always sets it
            msg = f"step {record.index}: no joint decision to count"
            raise SweepError(msg)
        combined = joint.oriented_mass
        bit = combined.frame.mask([truth])
        if not any(mask & bit for mask in combined.focal):
            counts["vetoed"] += 1
        if "right" in verdicts and "wrong" in verdicts:
            counts["one_wrong"] += 1
            counts[f"one_wrong_{outcome}"] += 1
        elif "right" in verdicts and "none" in verdicts:
            counts["silent"] += 1
    row: dict[str, Any] = {
        "scenario": task.scenario.name,
        "robots": task.robots,
        "seed": task.seed,
        "pattern": pattern,
    }
    row.update(dict(task.settings))
    for key in ("steps", "one_wrong", "silent", "vetoed", *OUTCOMES):
        row[key] = counts[key]
    for outcome in OUTCOMES:
        row[f"one_wrong_{outcome}"] = counts[f"one_wrong_{outcome}"]
    return task.index, row, {"total": time.perf_counter() - started}


@dataclass(frozen=True, slots=True)
class FailureRow:
    """The failure counts of one (team size, settings) cell, seeds pooled.

    Attributes
    ----------
    robots : int
    settings : tuple of (str, str)
        The swept settings, e.g. ``(("evidence.zeta", "0"),)``.
    runs : int
    counts : dict of str to int
        Sums over the runs of every count of :func:`count_failures`.
    accuracy : tuple of float
        Mean accuracy over the counted steps and its 95% interval (low, high) over seeds.
    """

    robots: int
    settings: tuple[tuple[str, str], ...]
    runs: int
    counts: dict[str, int]
    accuracy: tuple[float, float, float]


def failure_table(result: SweepResult) -> list[FailureRow]:
    """Pool the seeds of each (team size, settings) cell of a failure sweep."""
    cells: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for task, row in zip(result.tasks, result.rows, strict=True):
        cells.setdefault((task.scenario_index, task.robots, task.settings), []).append(row)
    table: list[FailureRow] = []
    for (_, robots, settings), rows in cells.items():
        keys = [k for k in rows[0] if isinstance(rows[0][k], int) and k not in ("robots", "seed")]
        counts = {k: sum(int(r[k]) for r in rows) for k in keys}
        shares = [r["right"] / r["steps"] for r in rows if r["steps"]]
        if shares:
            interval = mean_interval(shares)
            accuracy = (interval.mean, interval.low, interval.high)
        else:
            accuracy = (math.nan, math.nan, math.nan)
        table.append(FailureRow(robots, settings, len(rows), counts, accuracy))
    return table


def format_failures(table: Sequence[FailureRow], *, pattern: str = "X") -> str:
    """Return the table as Markdown: one line per (team size, settings) cell."""
    if not table:
        raise SweepError("no failure counts to show")
    names = [k for k, _ in table[0].settings]
    header = [
        "robots",
        *names,
        "runs",
        f"{pattern} steps",
        "one robot silent",
        "one robot wrong",
        "-> T",
        "-> L",
        f"-> {pattern} (right)",
        "-> other",
        "-> none",
        "truth vetoed",
        f"accuracy at {pattern} (95% CI)",
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in table:
        c = row.counts
        mean, low, high = row.accuracy
        accuracy = "n/a" if math.isnan(mean) else f"{mean:.3f} [{low:.3f}, {high:.3f}]"
        cells = [
            str(row.robots),
            *[v for _, v in row.settings],
            str(row.runs),
            str(c["steps"]),
            str(c["silent"]),
            str(c["one_wrong"]),
            str(c["one_wrong_T"]),
            str(c["one_wrong_L"]),
            str(c["one_wrong_right"]),
            str(c["one_wrong_other"]),
            str(c["one_wrong_ambiguous"]),
            str(c["vetoed"]),
            accuracy,
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_failures(
    result: SweepResult, out_dir: str | Path, *, pattern: str = "X", plots: bool = True
) -> dict[str, Path]:
    """Write ``failures.csv`` (one row per run), ``failures.md`` and ``failures.png``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    rows = list(result.rows)
    columns = list(dict.fromkeys(k for row in rows for k in row))
    csv_path = out / "failures.csv"
    with csv_path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    paths["csv"] = csv_path
    table = failure_table(result)
    md_path = out / "failures.md"
    intro = (
        f"# Failure cases at {pattern} cells\n\n"
        "Scored steps whose true pattern is of this type. *One robot silent*: a robot "
        "extracted nothing while a teammate's features fit the truth (the paper's second "
        "case). *One robot wrong*: a robot's features fit no pattern holding the truth "
        "while a teammate's do; the arrows say what the team then decided. *Truth "
        "vetoed*: the team's combination leaves the true pattern no plausibility.\n\n"
    )
    md_path.write_text(intro + format_failures(table, pattern=pattern) + "\n", encoding="utf-8")
    paths["md"] = md_path
    if plots:
        from tbmap.experiments.sweep_plots import plot_failures

        paths["png"] = plot_failures(table, out / "failures.png", pattern=pattern)
    return paths
