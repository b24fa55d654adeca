"""Scoring of a run's estimates against the ground truth (SPEC section 11).

A team sees a junction before it stands in it, so steps in a corridor cell within
``reach_m`` of a non-corridor cell are *transition* steps: reported apart, not scored.
A centroid on the boundary between a corridor cell and another cell is in the corridor
(:func:`step_truth`). :func:`error_phases` places each wrong step against the team's
360-degree turn in its cell.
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
    "PHASES",
    "Accuracy",
    "StepTruth",
    "error_phases",
    "score",
    "step_truth",
]

AMBIGUOUS = "ambiguous"
"""How an estimate of ``None`` (a tie at the top of BetP) appears in confusion matrices."""

SCORED, TRANSITION, UNSCORED = "scored", "transition", "none"

PHASES = ("corridor", "before_turn", "turning", "after_turn", "no_turn")
"""When a wrong scored step happened (:func:`error_phases`): in a corridor; in a
junction, L-turn or dead-end cell before the team's 360-degree turn there, during it,
after it; or in such a cell the team crossed without turning."""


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
    cell : tuple of (int, int)
        The (row, col) of the cell each step is scored in (empty when not known).
    """

    truth: tuple[str | None, ...]
    kind: tuple[str, ...]
    neighbour: tuple[str | None, ...]
    cell: tuple[tuple[int, int], ...] = ()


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
    cells = _holding_cells(grid, centroids)
    truth: list[str | None] = []
    kind: list[str] = []
    neighbour: list[str | None] = []
    half = grid.cell_m / 2.0
    for (row, col), point in zip(cells, centroids, strict=True):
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
    return StepTruth(
        truth=tuple(truth), kind=tuple(kind), neighbour=tuple(neighbour), cell=tuple(cells)
    )


BOUNDARY_M = 1e-6
"""A centroid this close to a cell boundary lies on it (steps of 0.15 m from a cell
centre land on a boundary every tenth step)."""


def _holding_cells(grid: GridMap, centroids: np.ndarray) -> list[tuple[int, int]]:
    """The cell holding each centroid; on a boundary between cells, a corridor cell.

    SPEC section 11 scores a step against "the cell that holds the centroid". On the
    boundary of two cells both hold it; ``floor`` would give the cell east or north of
    it, so the step on a junction's west or south edge counted as in the junction and
    the step on its east or north edge as in the corridor. Here the team is in a
    junction, L-turn or dead-end only once past its boundary: of the free cells holding
    the centroid, a corridor cell is preferred (the step then is a transition step), else
    the one ``floor`` gives.
    """
    result: list[tuple[int, int]] = []
    for point, (row, col) in zip(centroids, grid.cells_at(centroids).tolist(), strict=True):
        candidates = [(row, col)]
        for axis in (0, 1):
            ratio = point[axis] / grid.cell_m
            if abs(ratio - round(ratio)) * grid.cell_m <= BOUNDARY_M:
                # the cell on the other side: west (axis 0) or south (axis 1) of it
                candidates += [(r + axis, c - (1 - axis)) for r, c in list(candidates)]
        free = [cell for cell in candidates if grid.is_free(*cell)]
        corridor = [cell for cell in free if (grid.pattern(*cell) or "").startswith("O:")]
        result.append(corridor[0] if corridor else (free[0] if free else (row, col)))
    return result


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


def error_phases(
    truth: StepTruth, estimates: Sequence[str | None], turning: Sequence[bool]
) -> dict[str, int]:
    """Count the wrong scored steps by :data:`PHASES`.

    A *visit* is a run of consecutive steps scored in the same cell; in a non-corridor
    cell, a wrong step is ``"before_turn"``, ``"turning"`` or ``"after_turn"`` of the
    visit's first 360-degree turn, or ``"no_turn"`` when the visit has none.

    Examples
    --------
    >>> t = StepTruth(("O:NS", "L:ES", "L:ES", "L:ES"), ("scored",) * 4, (None,) * 4,
    ...               ((2, 1), (1, 1), (1, 1), (1, 1)))
    >>> error_phases(t, ["O:NS", "O:NS", None, "L:ES"], [False, False, True, False])
    {'corridor': 0, 'before_turn': 1, 'turning': 1, 'after_turn': 0, 'no_turn': 0}
    """
    n = len(truth.truth)
    if len(estimates) != n or len(turning) != n or len(truth.cell) != n:
        msg = (
            f"{len(estimates)} estimates, {len(turning)} turning flags, "
            f"{len(truth.cell)} cells for {n} steps"
        )
        raise TbmapError(msg)
    counts = dict.fromkeys(PHASES, 0)
    start = 0
    while start < n:
        stop = start
        while stop < n and truth.cell[stop] == truth.cell[start]:
            stop += 1
        visit = range(start, stop)
        first_turn = next((i for i in visit if turning[i]), None)
        for i in visit:
            true = truth.truth[i]
            if truth.kind[i] != SCORED or true is None or estimates[i] == true:
                continue
            if pattern_type(true) == "O":
                phase = "corridor"
            elif first_turn is None:
                phase = "no_turn"
            elif turning[i]:
                phase = "turning"
            else:
                phase = "before_turn" if i < first_turn else "after_turn"
            counts[phase] += 1
        start = stop
    return counts
