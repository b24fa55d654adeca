"""Scoring follows SPEC section 11: junction steps scored, corridor steps near them not."""

from __future__ import annotations

import math

import pytest

from tbmap.errors import TbmapError
from tbmap.experiments import StepTruth, error_phases, score, step_truth
from tbmap.sim import GridMap

# A corridor running south into a T-junction (row 4, col 3), the team in the stem.
GRID = GridMap.from_text(
    """
#######
###.###
###.###
###.###
#.....#
#######
""",
    cell_m=1.5,
)


def test_junction_cells_are_scored_against_their_pattern() -> None:
    x, y = GRID.cell_centre(4, 3)
    truth = step_truth(GRID, [[x, y]])
    assert truth.truth == ("T:NEW",)
    assert truth.kind == ("scored",)


def test_corridor_steps_within_reach_of_a_junction_are_transitions() -> None:
    x, _ = GRID.cell_centre(3, 3)
    # the junction cell's north edge is at y = 1.5 * 2 = 3.0 m
    near = [x, 3.0 + 1.29]
    far = [x, 3.0 + 1.31]
    truth = step_truth(GRID, [near, far], reach_m=1.3)
    assert truth.kind == ("transition", "scored")
    assert truth.neighbour == (GRID.pattern(4, 3), None)
    assert truth.truth == ("O:NS", "O:NS")


def test_steps_outside_free_cells_have_no_truth() -> None:
    truth = step_truth(GRID, [[0.1, 0.1]])
    assert truth.truth == (None,)
    assert truth.kind == ("none",)


def test_score_counts_ambiguous_as_wrong_and_reports_transitions() -> None:
    truth = StepTruth(
        truth=("O:NS", "O:NS", "T:ESW", "T:ESW", None),
        kind=("scored", "transition", "scored", "scored", "none"),
        neighbour=(None, "T:ESW", None, None, None),
    )
    oriented = score(truth, ["O:NS", "T:ESW", "T:ESW", None, "D:N"])
    assert (oriented.scored, oriented.correct) == (3, 2)
    assert oriented.accuracy == pytest.approx(2 / 3)
    assert oriented.confusion == {"O:NS": {"O:NS": 1}, "T:ESW": {"T:ESW": 1, "ambiguous": 1}}
    assert (oriented.transition, oriented.transition_as_neighbour) == (1, 1)
    types = score(truth, ["O", "O", "T", "T", None], level="type")
    assert types.accuracy == 1.0
    assert types.transition_as_corridor == 1


def test_nothing_scored_gives_nan_and_bad_input_raises() -> None:
    empty = StepTruth((None,), ("none",), (None,))
    assert math.isnan(score(empty, [None]).accuracy)
    with pytest.raises(TbmapError, match="estimates"):
        score(empty, [])
    with pytest.raises(TbmapError, match="level"):
        score(empty, [None], level="bogus")
    with pytest.raises(TbmapError, match="reach_m"):
        step_truth(GRID, [[1.0, 1.0]], reach_m=-1.0)


def test_a_centroid_on_a_junction_boundary_is_in_the_corridor() -> None:
    x, _ = GRID.cell_centre(3, 3)
    # the T (x 4.5-6.0, y 1.5-3.0): its north edge from the stem, its west edge from
    # the west arm, its east edge from the east arm. floor() alone would put the first
    # two in the T and the third in the arm; on every edge the team has not entered it
    points = [[x, 3.0], [x, 3.0 - 1e-3], [4.5, 2.25], [4.5 + 1e-3, 2.25], [6.0, 2.25]]
    truth = step_truth(GRID, points)
    assert truth.truth == ("O:NS", "T:NEW", "O:EW", "T:NEW", "O:EW")
    assert truth.kind == ("transition", "scored", "transition", "scored", "transition")
    assert truth.cell == ((3, 3), (4, 3), (4, 2), (4, 3), (4, 4))
    # between two corridor cells the boundary changes nothing
    assert step_truth(GRID, [[x, 4.5]]).truth == ("O:NS",)


def test_error_phases_of_a_turn_in_a_junction() -> None:
    x, y = GRID.cell_centre(4, 3)
    sx, sy = GRID.cell_centre(2, 3)
    points = [[sx, sy], [x, y + 0.6], [x, y + 0.5], [x, y + 0.5], [x, y], [x, y], [sx, sy]]
    truth = step_truth(GRID, points)
    estimates = ["O:EW", "O:NS", None, "T:NEW", "O:NS", "T:NEW", "O:NS"]
    turning = [False, False, True, True, False, False, False]
    # the corridor steps are all transitions here (the stem is within reach of both ends)
    assert error_phases(truth, estimates, turning) == {
        "corridor": 0,
        "before_turn": 1,
        "turning": 1,
        "after_turn": 1,
        "no_turn": 0,
    }
    # a visit without a turn
    assert error_phases(truth, estimates, [False] * 7)["no_turn"] == 3
    wrong_corridor = StepTruth(("O:NS",), ("scored",), (None,), ((2, 3),))
    assert error_phases(wrong_corridor, ["O:EW"], [False])["corridor"] == 1
    with pytest.raises(TbmapError, match="cells for"):
        error_phases(StepTruth(("O:NS",), ("scored",), (None,)), ["O:NS"], [False])
