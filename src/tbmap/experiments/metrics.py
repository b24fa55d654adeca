"""Scoring of a run's estimates against the ground truth (SPEC section 11).

A team sees a junction before it stands in it, so steps in a corridor cell within
``reach_m`` of a non-corridor cell are *transition* steps: reported apart, not scored.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from tbmap.errors import TbmapError
from tbmap.sim import GridMap
from tbmap.topomap import pattern_type

__all__ = [
    "AMBIGUOUS",
    "Accuracy",
    "StepTruth",
    "score",
    "step_truth",
]

AMBIGUOUS = "ambiguous"
"""How an estimate of ``None`` (a tie at the top of BetP) appears in confusion matrices."""

SCORED, TRANSITION, UNSCORED = "scored", "transition", "none"


@dataclass(frozen=True, slots=True)
class StepTruth:
    """Ground truth of every step of a run, and how each step is scored.

    Attributes
    ----------
    truth : tuple of (str or None)
        Oriented pattern of the cell holding the centroid (``None``: no place there).
    kind : tuple of str
        ``"scored"``, ``"transition"`` (a corridor step within reach of another
        pattern) or ``"none"`` (no ground truth).
    neighbour : tuple of (str or None)
        For transition steps, the pattern of the nearest non-corridor cell.
    """

    truth: tuple[str | None, ...]
    kind: tuple[str, ...]
    neighbour: tuple[str | None, ...]


def step_truth(grid: GridMap, centroids_m: ArrayLike, *, reach_m: float = 1.3) -> StepTruth:
    """Return each step's ground truth and scoring kind from the formation's centroids.

    Parameters
    ----------
    grid : GridMap
        The map.
    centroids_m : array_like, shape (T, 2)
        The formation's centroid at each step, world frame, metres.
    reach_m : float
        A corridor step closer than this to a non-corridor cell (its square) is a
        transition step (default 1.3 m: the sensing range less a minimum segment).

    Examples
    --------
    A corridor between two dead-ends: its middle cell is within reach of both.

    >>> grid = GridMap.from_text("#####\\n#...#\\n#####", cell_m=1.5)
    >>> t = step_truth(grid, [[2.25, 2.25], [3.75, 2.25]])
    >>> t.truth, t.kind, t.neighbour
    (('D:E', 'O:EW'), ('scored', 'transition'), (None, 'D:E'))
    """
    if not reach_m >= 0.0:
        msg = f"reach_m must be >= 0, got {reach_m!r}"
        raise TbmapError(msg)
    centroids = np.asarray(centroids_m, dtype=np.float64).reshape(-1, 2)
    patterns = grid.patterns()
    others = [(cell, name) for cell, name in patterns.items() if pattern_type(name) != "O"]
    centres = np.array([grid.cell_centre(*cell) for cell, _ in others]).reshape(-1, 2)
    cells = grid.cells_at(centroids)
    truth: list[str | None] = []
    kind: list[str] = []
    neighbour: list[str | None] = []
    half = grid.cell_m / 2.0
    for (row, col), point in zip(cells.tolist(), centroids, strict=True):
        name = patterns.get((row, col)) if grid.is_free(row, col) else None
        truth.append(name)
        if name is None:
            kind.append(UNSCORED)
            neighbour.append(None)
            continue
        if pattern_type(name) != "O" or centres.shape[0] == 0:
            kind.append(SCORED)
            neighbour.append(None)
            continue
        gap = np.maximum(np.abs(centres - point) - half, 0.0)
        distance = np.hypot(gap[:, 0], gap[:, 1])
        nearest = int(np.argmin(distance))
        if distance[nearest] < reach_m:
            kind.append(TRANSITION)
            neighbour.append(others[nearest][1])
        else:
            kind.append(SCORED)
            neighbour.append(None)
    return StepTruth(truth=tuple(truth), kind=tuple(kind), neighbour=tuple(neighbour))


@dataclass(frozen=True, slots=True)
class Accuracy:
    """Accuracy of one estimate over a run's scored steps.

    Attributes
    ----------
    accuracy : float
        Correct scored steps / scored steps (NaN when nothing is scored); an ambiguous
        estimate is never correct.
    scored, correct : int
    confusion : dict
        ``confusion[truth][estimate]`` counts, ambiguous estimates under ``"ambiguous"``.
    transition : int
        Transition steps.
    transition_as_corridor, transition_as_neighbour : int
        Transition steps whose estimate was the corridor, or the neighbouring pattern.
    """

    accuracy: float
    scored: int
    correct: int
    confusion: dict[str, dict[str, int]] = field(repr=False)
    transition: int
    transition_as_corridor: int
    transition_as_neighbour: int


def score(
    truth: StepTruth, estimates: Sequence[str | None], *, level: str = "oriented"
) -> Accuracy:
    """Score per-step estimates against the ground truth.

    Parameters
    ----------
    truth : StepTruth
        From :func:`step_truth`.
    estimates : sequence of (str or None)
        One estimate per step: oriented patterns, or types when ``level="type"``.
    level : {"oriented", "type"}
        Compare oriented patterns, or only their types.

    Examples
    --------
    >>> t = StepTruth(("O:NS", "O:NS", "T:ESW"), ("scored", "transition", "scored"),
    ...               (None, "T:ESW", None))
    >>> a = score(t, ["O:NS", "T:ESW", None])
    >>> a.accuracy, a.transition_as_neighbour, a.confusion["T:ESW"]
    (0.5, 1, {'ambiguous': 1})
    """
    if level not in ("oriented", "type"):
        msg = f"level must be 'oriented' or 'type', got {level!r}"
        raise TbmapError(msg)
    if len(estimates) != len(truth.truth):
        msg = f"{len(estimates)} estimates for {len(truth.truth)} steps"
        raise TbmapError(msg)

    def view(name: str | None) -> str | None:
        return None if name is None else (pattern_type(name) if level == "type" else name)

    confusion: dict[str, Counter[str]] = {}
    scored = correct = transition = as_corridor = as_neighbour = 0
    for true, kind, near, estimate in zip(
        truth.truth, truth.kind, truth.neighbour, estimates, strict=True
    ):
        true_v, est_v = view(true), view(estimate)
        if kind == TRANSITION:
            transition += 1
            as_corridor += int(est_v is not None and est_v == true_v)
            as_neighbour += int(est_v is not None and est_v == view(near))
        elif kind == SCORED and true_v is not None:
            scored += 1
            correct += int(est_v == true_v)
            confusion.setdefault(true_v, Counter())[est_v or AMBIGUOUS] += 1
    return Accuracy(
        accuracy=correct / scored if scored else float("nan"),
        scored=scored,
        correct=correct,
        confusion={k: dict(sorted(v.items())) for k, v in sorted(confusion.items())},
        transition=transition,
        transition_as_corridor=as_corridor,
        transition_as_neighbour=as_neighbour,
    )
