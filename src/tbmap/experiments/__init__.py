"""Experiments: the end-to-end runner, its scoring, files, pictures, the demo and sweeps.

The only stage that draws (matplotlib, through :mod:`tbmap.experiments.plots`).
"""

from __future__ import annotations

from tbmap.experiments.metrics import (
    AMBIGUOUS,
    PHASES,
    Accuracy,
    StepTruth,
    error_phases,
    score,
    step_truth,
)
from tbmap.experiments.outputs import STEP_COLUMNS, write_run
from tbmap.experiments.report import DEMO_SCENARIOS, format_table, run_demo, write_report
from tbmap.experiments.runner import (
    RunResult,
    StepRecord,
    evidence_params,
    extraction_cycles,
    observe,
    run_scenario,
)

__all__ = [
    "AMBIGUOUS",
    "DEMO_SCENARIOS",
    "PHASES",
    "STEP_COLUMNS",
    "Accuracy",
    "RunResult",
    "StepRecord",
    "StepTruth",
    "error_phases",
    "evidence_params",
    "extraction_cycles",
    "format_table",
    "observe",
    "run_demo",
    "run_scenario",
    "score",
    "step_truth",
    "write_report",
    "write_run",
]
