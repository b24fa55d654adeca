"""The demo: the paper's three scenarios and the office loop, a team and a lone robot."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tbmap.experiments.metrics import PHASES
from tbmap.experiments.outputs import write_run
from tbmap.experiments.runner import RunResult, run_scenario
from tbmap.sim import Scenario

__all__ = ["DEMO_SCENARIOS", "DemoRow", "format_table", "run_demo", "write_report"]

DEMO_SCENARIOS = (
    "paper-1-corridor-t-deadend",
    "paper-2-crossing",
    "paper-3-l-turn",
    "office-loop",
)
"""The shipped scenarios the demo runs, in order (``scenarios/NAME.toml``)."""

_COLUMNS = (
    ("scenario", "scenario"),
    ("robots", "robots"),
    ("steps", "steps"),
    ("scored", "scored_steps"),
    ("acc. joint", "accuracy_oriented"),
    ("acc. two-step", "accuracy_two_step"),
    ("acc. type", "accuracy_type"),
    ("conflict", "mean_conflict"),
    ("bytes/step", "bytes_per_step"),
    ("places", "places_true"),
    ("found", "places_found"),
    ("correct", "places_correct"),
)


@dataclass(frozen=True, slots=True)
class DemoRow:
    """One demo run: its summary and where its files went."""

    summary: dict[str, Any]
    out_dir: Path


def _cell(value: object) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


def format_table(summaries: Sequence[dict[str, Any]], *, markdown: bool = False) -> str:
    """Return the summaries as a text table (or a Markdown one)."""
    header = [name for name, _ in _COLUMNS]
    rows = [[_cell(s.get(key)) for _, key in _COLUMNS] for s in summaries]
    if markdown:
        lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(row) + " |" for row in rows]
        return "\n".join(lines)
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in rows]
    return "\n".join(lines)


def run_demo(
    scenarios: Sequence[Scenario],
    out_dir: str | Path,
    *,
    teams: Sequence[int] = (2, 1),
    seed: int = 0,
    noise: bool = True,
    on_run: Callable[[Scenario, int], Callable[[int, int], None] | None] | None = None,
) -> list[DemoRow]:
    """Run every scenario with every team size, write each run's files and the report.

    Runs go to ``out_dir/<scenario>-<N>robot/``; the report is ``out_dir/report.md``.
    ``on_run(scenario, robots)`` may return a progress callback for that run.
    """
    out = Path(out_dir)
    rows: list[DemoRow] = []
    results: list[RunResult] = []
    for scenario in scenarios:
        for robots in teams:
            progress = on_run(scenario, robots) if on_run is not None else None
            result = run_scenario(
                scenario, robots=robots, seed=seed, noise=noise, progress=progress
            )
            run_dir = out / f"{scenario.name}-{robots}robot"
            write_run(result, run_dir)
            rows.append(DemoRow(result.summary(), run_dir))
            results.append(result)
    write_report(rows, out / "report.md")
    return rows


def write_report(rows: Sequence[DemoRow], path: str | Path) -> Path:
    """Write a Markdown report with the summary table and every run's figures."""
    path = Path(path)
    lines = [
        "# tbmap demo report",
        "",
        "Each scenario driven by a team of robots and by a single robot (the paper's",
        "limited local view). Accuracy over scored steps (SPEC section 11); an ambiguous",
        "estimate is never correct.",
        "",
        format_table([row.summary for row in rows], markdown=True),
        "",
    ]
    for row in rows:
        rel = (
            row.out_dir.relative_to(path.parent)
            if row.out_dir.is_relative_to(path.parent)
            else row.out_dir
        )
        s = row.summary
        lines += [
            f"## {s['scenario']}, {s['robots']} robot(s)",
            "",
            f"True places: {' → '.join(s['true_places'])}  ",
            f"Found places ({s['places_from']} estimate): "
            f"{' → '.join(s['found_places']) or '(none)'}  ",
            _wrong_steps(s),
            "",
            f"![timeline]({rel}/timeline.png)",
            "",
            f"![map]({rel}/map.png)",
            "",
        ]
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


def _wrong_steps(summary: dict[str, Any]) -> str:
    """One line: the run's wrong scored steps (joint estimate) by phase."""
    counts = {phase: int(summary[f"wrong_{phase}"]) for phase in PHASES}
    return (
        f"Wrong scored steps (joint): {sum(counts.values())} of {summary['scored_steps']}: "
        f"{counts['before_turn']} before the turn in their cell, {counts['turning']} during "
        f"it, {counts['after_turn']} after it, {counts['no_turn']} in a cell crossed "
        f"without a turn, {counts['corridor']} in corridors"
    )
