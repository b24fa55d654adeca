"""A run's files: ``steps.csv``, ``summary.json``, the resolved configuration, the map."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path
from typing import Any

from tbmap.experiments.runner import RunResult, StepRecord
from tbmap.topomap import pattern_type

__all__ = ["STEP_COLUMNS", "step_row", "write_run"]

STEP_COLUMNS = (
    "index",
    "time_s",
    "x_m",
    "y_m",
    "heading_rad",
    "truth",
    "truth_type",
    "kind",
    "turning",
    "labels",
    "quality",
    "assignments",
    "fused",
    "type_estimate",
    "two_step_estimate",
    "joint_estimate",
    "conflict",
    "conflict_type",
    "agree",
    "bytes_joint",
    "bytes_two_step",
)
"""The columns of ``steps.csv``. Per-robot fields are separated by `` | ``, robot 0 first;
labels are space-separated; masses are ``{set}=mass`` pairs separated by ``;``; an
ambiguous estimate is empty."""


def _text(value: str | None) -> str:
    return "" if value is None else value


def step_row(record: StepRecord) -> dict[str, Any]:
    """Return one ``steps.csv`` row of a record."""
    fused = record.joint.oriented_mass if record.joint is not None else None
    return {
        "index": record.index,
        "time_s": f"{record.time_s:.2f}",
        "x_m": f"{record.x_m:.3f}",
        "y_m": f"{record.y_m:.3f}",
        "heading_rad": f"{record.heading_rad:.4f}",
        "truth": _text(record.truth),
        "truth_type": "" if record.truth is None else pattern_type(record.truth),
        "kind": record.kind,
        "turning": int(record.turning),
        "labels": " | ".join(" ".join(sorted(labels)) for labels in record.labels),
        "quality": " | ".join(f"{q:.3f}" for q in record.quality),
        "assignments": " | ".join(m.format() for m in record.assignments),
        "fused": "" if fused is None else fused.format(),
        "type_estimate": _text(record.estimate_type),
        "two_step_estimate": _text(record.estimate_two_step),
        "joint_estimate": _text(record.estimate_joint),
        "conflict": f"{record.conflict:.6g}",
        "conflict_type": f"{record.conflict_type:.6g}",
        "agree": int(record.agree_joint and record.agree_two_step),
        "bytes_joint": record.bytes_joint,
        "bytes_two_step": record.bytes_two_step,
    }


def configuration(result: RunResult) -> dict[str, Any]:
    """Return the run's resolved configuration: every table with its defaults filled in.

    The scenario's tables, and the runner's: the perception thresholds (``perception``),
    the local-map window (``local_map``) and the estimate the places come from
    (``map_from``).
    """
    scenario = result.scenario
    return {
        "scenario": scenario.name,
        "source": scenario.source,
        "seed": result.seed,
        "noise": result.noise,
        "cell": scenario.grid.cell_m,
        "route": [list(cell) for cell in scenario.route],
        "robots": dataclasses.asdict(scenario.robots),
        "sensor": dataclasses.asdict(scenario.sensor),
        "evidence": dataclasses.asdict(scenario.evidence),
        "fusion": dataclasses.asdict(scenario.fusion),
        "perception": dataclasses.asdict(result.perception),
        "local_map": dataclasses.asdict(result.local_map),
        "map_from": result.map_from,
    }


def write_run(result: RunResult, out_dir: str | Path, *, plots: bool = True) -> dict[str, Path]:
    """Write a run's files into ``out_dir`` (created) and return them by name.

    Files: ``steps.csv`` (:data:`STEP_COLUMNS`), ``summary.json``
    (:meth:`RunResult.summary`), ``config.json`` (the resolved configuration),
    ``scenario.toml`` (the scenario's text), ``topomap.graphml`` and ``topomap.json``, and
    with ``plots`` the pictures ``timeline.png`` and ``map.png``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "steps": out / "steps.csv",
        "summary": out / "summary.json",
        "config": out / "config.json",
        "scenario": out / "scenario.toml",
        "graphml": out / "topomap.graphml",
        "topomap": out / "topomap.json",
    }
    with paths["steps"].open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=STEP_COLUMNS)
        writer.writeheader()
        for record in result.records:
            writer.writerow(step_row(record))
    _write_json(paths["summary"], result.summary())
    _write_json(paths["config"], configuration(result))
    paths["scenario"].write_text(result.scenario.to_toml(), encoding="utf-8")
    result.topomap.write_graphml(paths["graphml"])
    result.topomap.write_json(paths["topomap"])
    if plots:
        from tbmap.experiments.plots import draw_map, draw_timeline

        paths["timeline"] = draw_timeline(result, out / "timeline.png")
        paths["map"] = draw_map(result, out / "map.png")
    return paths


def _write_json(path: Path, data: object) -> None:
    path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
