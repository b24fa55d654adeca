"""Relational features from observed elements: labels, pairs, the corridor-width rule."""

from __future__ import annotations

import pytest

from tbmap.errors import PatternError
from tbmap.patterns import AtomicElement, pair_feature, relational_features


def test_every_label_and_every_pair_is_a_feature() -> None:
    assert relational_features(["W_N", "C_SE", "C_SW"]) == {
        "W_N",
        "C_SE",
        "C_SW",
        "W_N+C_SE",
        "W_N+C_SW",
        "C_SE+C_SW",
    }


def test_repeated_labels_count_once_and_make_no_pair() -> None:
    assert relational_features(["W_E", "W_E"]) == {"W_E"}


@pytest.mark.parametrize(
    ("a", "b", "relation"),
    [
        ("W_N", "W_S", "W+W:opposite"),
        ("W_N", "W_E", "W+W:adjacent"),
        ("C_NE", "C_SE", "C+C:adjacent"),
        ("C_NE", "C_SW", "C+C:opposite"),
        ("W_N", "C_NE", "W+C:touching"),
        ("C_SE", "W_N", "W+C:away"),
        ("V_NW", "C_SE", "V+C:opposite"),
    ],
)
def test_type_level_pairs_keep_only_the_rotation_free_relation(
    a: str, b: str, relation: str
) -> None:
    assert pair_feature(a, b, frame="type") == relation
    assert relational_features([a, b], frame="type") == {a[0], b[0], relation}


def test_opposite_walls_closer_than_min_width_form_no_pair_and_give_no_feature() -> None:
    narrow = [AtomicElement("W_E", (0.25, 0.0)), AtomicElement("W_W", (-0.25, 0.3))]
    assert relational_features(narrow) == frozenset()
    with_corner = [*narrow, AtomicElement("C_SE", (0.5, -0.5))]
    assert relational_features(with_corner) == {"C_SE"}
    assert relational_features(narrow, min_width_m=0.4) == {"W_E", "W_W", "W_E+W_W"}
    wide = [AtomicElement("W_N", (0.0, 0.7)), AtomicElement("W_S", (0.5, -0.7))]
    assert "W_N+W_S" in relational_features(wide)
    assert relational_features(wide, frame="type") == {"W", "W+W:opposite"}


def test_walls_without_position_satisfy_every_relation() -> None:
    partial = [AtomicElement("W_E", (0.1, 0.0)), AtomicElement("W_W")]
    assert "W_E+W_W" in relational_features(partial)


def test_one_far_enough_pair_of_elements_is_enough() -> None:
    walls = [
        AtomicElement("W_E", (0.1, 0.0)),
        AtomicElement("W_E", (0.9, 0.0)),
        AtomicElement("W_W", (-0.1, 0.0)),
    ]
    assert relational_features(walls) == {"W_E", "W_W", "W_E+W_W"}


def test_the_width_rule_only_concerns_opposite_walls() -> None:
    close = [AtomicElement("W_N", (0.0, 0.1)), AtomicElement("C_SE", (0.1, -0.1))]
    assert "W_N+C_SE" in relational_features(close)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: relational_features(["W_Q"]), "unknown atomic label 'W_Q'"),
        (lambda: relational_features(["W_N"], frame="both"), "frame must be"),  # type: ignore[arg-type]
        (lambda: relational_features(["W_N"], min_width_m=-1.0), "min_width_m"),
        (lambda: relational_features([3]), "AtomicElement or a label"),  # type: ignore[list-item]
        (lambda: pair_feature("W_N", "W_N"), "two distinct labels"),
    ],
)
def test_bad_input_raises_pattern_error(call: object, match: str) -> None:
    with pytest.raises(PatternError, match=match):
        call()  # type: ignore[operator]
