"""Places from per-step estimates follow SPEC section 9."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tbmap.errors import TbmapError
from tbmap.topomap import find_places


def _places(estimates: list[str | None], min_steps: int = 2) -> list[tuple[str, int, int]]:
    n = len(estimates)
    found = find_places(
        estimates,
        times_s=np.arange(n, dtype=float),
        positions_m=np.column_stack([np.zeros(n), np.arange(n, dtype=float)]),
        min_steps=min_steps,
    )
    return [(p.pattern, p.first_step, p.last_step) for p in found]


def test_consecutive_equal_estimates_form_a_place() -> None:
    assert _places(["O:NS"] * 3 + ["T:ESW"] * 2) == [("O:NS", 0, 2), ("T:ESW", 3, 4)]


def test_ambiguous_steps_start_no_place() -> None:
    assert _places([None, None, "D:S", "D:S", None]) == [("D:S", 2, 3)]


def test_a_run_shorter_than_min_steps_is_no_place() -> None:
    assert _places(["O:NS", "O:NS", "L:ES", "O:NS", "O:NS"]) == [("O:NS", 0, 4)]
    assert _places(["O:NS", "L:ES", "O:NS"], min_steps=1) == [
        ("O:NS", 0, 0),
        ("L:ES", 1, 1),
        ("O:NS", 2, 2),
    ]


def test_runs_of_one_pattern_split_by_ambiguity_are_one_place() -> None:
    assert _places(["X:NESW", "X:NESW", None, "T:NES", "X:NESW", "X:NESW"]) == [("X:NESW", 0, 5)]


def test_place_position_averages_the_steps_that_estimated_it() -> None:
    places = find_places(
        ["O:NS", "O:NS", None, "O:NS", "O:NS"],
        times_s=[0.0, 1.0, 2.0, 3.0, 4.0],
        positions_m=[[0.0, 0.0], [0.0, 1.0], [9.0, 9.0], [0.0, 2.0], [0.0, 3.0]],
    )
    assert len(places) == 1
    place = places[0]
    assert (place.x_m, place.y_m, place.steps) == (0.0, 1.5, 4)
    assert (place.start_s, place.end_s, place.type, place.orientation) == (0.0, 4.0, "O", "NS")


def test_mismatched_lengths_raise() -> None:
    with pytest.raises(TbmapError, match="shape"):
        find_places(["O:NS"], times_s=[0.0, 1.0], positions_m=[[0.0, 0.0]])
    with pytest.raises(TbmapError, match="min_steps"):
        find_places([], times_s=[], positions_m=np.zeros((0, 2)), min_steps=0)


_patterns = st.sampled_from(["O:NS", "O:EW", "T:ESW", "D:S", None])


@given(st.lists(_patterns, max_size=60), st.integers(1, 4))
def test_places_are_ordered_distinct_and_long_enough(
    estimates: list[str | None], min_steps: int
) -> None:
    places = _places(estimates, min_steps)
    for (a, _, last), (b, first, _) in itertools.pairwise(places):
        assert a != b
        assert last < first
    for pattern, first, last in places:
        assert estimates[first] == pattern == estimates[last]
        assert sum(e == pattern for e in estimates[first : last + 1]) >= min_steps
