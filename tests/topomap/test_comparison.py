"""Found places aligned with the true place sequence (SPEC section 11)."""

from __future__ import annotations

from tbmap.topomap import Place, compare_places


def _p(pattern: str, start: float, end: float) -> Place:
    return Place(pattern, 0.0, 0.0, start, end, 0, 0, 1)


TRUE = [_p("O:NS", 0, 9), _p("T:ESW", 10, 19), _p("O:EW", 20, 29), _p("D:W", 30, 39)]


def test_exact_map_matches_every_place() -> None:
    found = [_p("O:NS", 0, 8), _p("T:ESW", 9, 18), _p("O:EW", 19, 29), _p("D:W", 31, 39)]
    comparison = compare_places(TRUE, found)
    assert comparison.exact
    assert comparison.matches == ((0, 0), (1, 1), (2, 2), (3, 3))


def test_wrong_and_missed_places_are_reported() -> None:
    found = [_p("O:NS", 0, 9), _p("L:ES", 11, 15), _p("O:EW", 20, 29)]
    comparison = compare_places(TRUE, found)
    assert (comparison.correct, comparison.missed, comparison.wrong) == (2, (1, 3), (1,))
    assert not comparison.exact


def test_a_right_pattern_at_the_wrong_time_does_not_match() -> None:
    found = [_p("D:W", 0, 5)]
    assert compare_places(TRUE, found).correct == 0
    assert compare_places(TRUE, found, slack_s=30.0).correct == 1


def test_spurious_extra_place_leaves_the_others_matched() -> None:
    found = [_p("O:NS", 0, 9), _p("X:NESW", 9, 10), _p("T:ESW", 10, 19), _p("O:EW", 20, 29)]
    found.append(_p("D:W", 30, 39))
    comparison = compare_places(TRUE, found)
    assert comparison.correct == 4
    assert comparison.wrong == (1,)
