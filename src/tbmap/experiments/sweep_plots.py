"""Pictures of a sweep: accuracy against team size and against each swept parameter.

One figure per scenario and axis, three panels (type, joint, two-step accuracy), every
point the mean over seeds with its 95% Student t-interval as an error bar. Drawn on
:class:`matplotlib.figure.Figure` objects (no pyplot state) and saved as PNG.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from matplotlib.figure import Figure

from tbmap.experiments.sweep import Interval, SweepResult, mean_interval

if TYPE_CHECKING:
    from tbmap.experiments.failures import FailureRow

__all__ = ["ACCURACIES", "draw_sweep", "plot_failures"]

ACCURACIES = (
    ("accuracy_type", "type (step 1)"),
    ("accuracy_oriented", "oriented, joint"),
    ("accuracy_two_step", "oriented, two-step"),
)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-") or "x"


def _numeric(texts: Sequence[str]) -> list[float] | None:
    values = []
    for text in texts:
        try:
            value = float(text)
        except ValueError:
            return None
        if not math.isfinite(value):
            return None
        values.append(value)
    return values


def _series(
    rows: Sequence[dict[str, Any]], metric: str, x_key: str, x_texts: Sequence[str]
) -> list[Interval]:
    return [
        mean_interval([r.get(metric) for r in rows if str(r[x_key]) == text], bounds=(0.0, 1.0))
        for text in x_texts
    ]


def _panel(
    figure: Figure,
    rows: Sequence[dict[str, Any]],
    *,
    x_key: str,
    x_texts: Sequence[str],
    line_key: str | None,
    line_texts: Sequence[str],
    x_label: str,
    title: str,
) -> None:
    axes = figure.subplots(1, len(ACCURACIES), sharey=True, squeeze=False)[0]
    numeric = _numeric(x_texts)
    positions = numeric if numeric is not None else [float(i) for i in range(len(x_texts))]
    lines = line_texts if line_key is not None else [""]
    width = (max(positions) - min(positions)) if len(positions) > 1 else 1.0
    for ax, (metric, name) in zip(axes, ACCURACIES, strict=True):
        for k, line in enumerate(lines):
            subset = [r for r in rows if line_key is None or str(r[line_key]) == line]
            stats = _series(subset, metric, x_key, x_texts)
            # a small offset per line keeps the error bars apart
            shift = (k - (len(lines) - 1) / 2) * 0.015 * width
            xs = [p + shift for p in positions]
            means = [s.mean for s in stats]
            below = [0.0 if math.isnan(s.low) else s.mean - s.low for s in stats]
            above = [0.0 if math.isnan(s.high) else s.high - s.mean for s in stats]
            label = f"{line_key} = {line}" if line_key is not None else None
            ax.errorbar(xs, means, yerr=[below, above], marker="o", capsize=3, label=label)
        ax.set_title(name)
        ax.set_xlabel(x_label)
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        if numeric is None or len(x_texts) <= 8:
            ax.set_xticks(positions)
            ax.set_xticklabels(list(x_texts))
        if numeric is None:
            ax.set_xlim(-0.5, len(x_texts) - 0.5)
    axes[0].set_ylabel("accuracy over scored steps")
    if line_key is not None and len(lines) > 1:
        axes[-1].legend(fontsize="small", loc="lower right")
    figure.suptitle(title)


def draw_sweep(result: SweepResult, out_dir: str | Path) -> dict[str, Path]:
    """Draw every scenario's accuracy against team size and against each swept parameter.

    Figures against team size draw one line per combination of the swept parameters;
    figures against a parameter draw one line per team size, pooling the seeds (and the
    values of any other swept parameter). Error bars: 95% Student t-intervals.

    Returns
    -------
    dict of str to Path
        ``"<scenario>-robots"`` and ``"<scenario>-<table.key>"`` to the PNG files.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    names = result.parameters
    scenarios = list(dict.fromkeys(t.scenario.name for t in result.tasks))
    for scenario in scenarios:
        rows = [dict(r) for r in result.rows if r["scenario"] == scenario]
        combo_key = "settings"
        for row in rows:
            row[combo_key] = ", ".join(f"{n}={row[n]}" for n in names)
        teams = [str(n) for n in sorted({int(r["robots"]) for r in rows})]
        combos = list(dict.fromkeys(str(r[combo_key]) for r in rows))
        figure = Figure(figsize=(12, 4))
        _panel(
            figure,
            rows,
            x_key="robots",
            x_texts=teams,
            line_key=combo_key if names else None,
            line_texts=combos,
            x_label="team size (robots)",
            title=f"{scenario}: accuracy against team size (mean, 95% t-interval)",
        )
        key = f"{scenario}-robots"
        paths[key] = out / f"{_slug(key)}.png"
        figure.savefig(paths[key], dpi=100, bbox_inches="tight")
        for name in names:
            values = list(dict.fromkeys(str(r[name]) for r in rows))
            pooled = " (other parameters pooled)" if len(names) > 1 else ""
            figure = Figure(figsize=(12, 4))
            _panel(
                figure,
                rows,
                x_key=name,
                x_texts=values,
                line_key="robots",
                line_texts=teams,
                x_label=name,
                title=f"{scenario}: accuracy against {name}{pooled}",
            )
            key = f"{scenario}-{name}"
            paths[key] = out / f"{_slug(key)}.png"
            figure.savefig(paths[key], dpi=100, bbox_inches="tight")
    return paths


_FAILURE_BARS = (
    ("one_wrong_T", "decided T", "tab:red"),
    ("one_wrong_L", "decided L", "tab:orange"),
    ("one_wrong_other", "decided other", "tab:purple"),
    ("one_wrong_ambiguous", "no estimate", "tab:gray"),
    ("one_wrong_right", "decided right", "tab:green"),
)


def plot_failures(table: Sequence[FailureRow], path: str | Path, *, pattern: str = "X") -> Path:
    """Draw what the team decided when one robot was wrong, per setting and team size.

    One panel per team size; one stacked bar per setting (e.g. each zeta): the
    one-robot-wrong steps split by the team's decision, with the steps where the team's
    combination vetoed the truth marked above the bars.
    """
    sizes = sorted({row.robots for row in table})
    # name on the axis only the settings that vary (zeta), not those fixed for all
    varying = [k for k, _ in table[0].settings if len({dict(row.settings)[k] for row in table}) > 1]
    figure = Figure(figsize=(3.6 * len(sizes) + 1.0, 3.8), layout="constrained")
    axes = figure.subplots(1, len(sizes), sharey=True, squeeze=False)[0]
    for ax, size in zip(axes, sizes, strict=True):
        rows = [row for row in table if row.robots == size]
        labels = [
            ", ".join(f"{k.split('.')[-1]}={dict(row.settings)[k]}" for k in varying) or "-"
            for row in rows
        ]
        xs = list(range(len(rows)))
        bottom = [0.0] * len(rows)
        for key, name, colour in _FAILURE_BARS:
            heights = [float(row.counts.get(key, 0)) for row in rows]
            ax.bar(xs, heights, bottom=bottom, color=colour, label=name, width=0.6)
            bottom = [b + h for b, h in zip(bottom, heights, strict=True)]
        vetoed = [float(row.counts.get("vetoed", 0)) for row in rows]
        ax.plot(xs, vetoed, "kv", label="truth vetoed (all steps)")
        ax.set_xticks(xs)
        ax.set_xticklabels(labels)
        ax.set_title(f"{size} robot(s)")
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel(f"{pattern} steps with one robot wrong")
    handles, names = axes[0].get_legend_handles_labels()
    figure.legend(handles, names, fontsize="small", loc="outside right center")
    figure.suptitle(f"Failure cases at {pattern} cells: what the team decided")
    out = Path(path)
    figure.savefig(out, dpi=110)
    return out
