"""The pattern library: names, derived labels, feature sets, property (1), TOML libraries."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from tbmap.errors import PatternError
from tbmap.patterns import (
    PATTERN_TYPES,
    Pattern,
    PatternLibrary,
    default_library,
    labels_from_open_sides,
    load_library,
    oriented_frame,
    oriented_to_type,
    parse_library,
    type_frame,
    type_from_open_sides,
)

SPEC_NAMES = [
    "O:NS",
    "O:EW",
    "D:N",
    "D:E",
    "D:S",
    "D:W",
    "L:NE",
    "L:ES",
    "L:SW",
    "L:NW",
    "T:NES",
    "T:ESW",
    "T:NSW",
    "T:NEW",
    "X:NESW",
]


def test_oriented_frame_lists_the_15_spec_names_in_spec_order() -> None:
    assert oriented_frame().elements == tuple(SPEC_NAMES)


def test_type_frame_is_l_o_d_t_x_in_the_papers_order() -> None:
    assert type_frame().elements == ("L", "O", "D", "T", "X") == PATTERN_TYPES


def test_oriented_to_type_maps_every_name_to_its_prefix() -> None:
    mapping = oriented_to_type()
    assert list(mapping) == SPEC_NAMES
    assert all(mapping[name] == name.split(":")[0] for name in SPEC_NAMES)


@pytest.mark.parametrize(
    ("name", "labels"),
    [
        ("O:NS", {"W_E", "W_W"}),
        ("D:S", {"V_NE", "V_NW"}),
        ("L:ES", {"V_NW", "C_SE"}),
        ("T:ESW", {"W_N", "C_SE", "C_SW"}),
        ("X:NESW", {"C_NE", "C_SE", "C_SW", "C_NW"}),
    ],
)
def test_derived_labels_match_the_spec_examples(name: str, labels: set[str]) -> None:
    assert labels_from_open_sides(name.split(":")[1]) == labels
    assert default_library().labels(name) == tuple(
        sorted(labels, key=default_library().labels(name).index)
    )


def test_every_pattern_has_the_type_of_its_open_sides() -> None:
    for pattern in default_library().patterns:
        assert pattern.type_name == type_from_open_sides(pattern.name.split(":")[1])


def test_oriented_feature_sets_are_the_labels_and_every_pair() -> None:
    library = default_library()
    for pattern in library.patterns:
        n = len(pattern.labels)
        assert len(library.features(pattern.name)) == n + n * (n - 1) // 2
    assert library.features("O:NS") == {"W_E", "W_W", "W_E+W_W"}


def test_type_feature_sets_keep_kinds_and_rotation_free_relations() -> None:
    library = default_library()
    expected = {
        "L": {"V", "C", "V+C:opposite"},
        "O": {"W", "W+W:opposite"},
        "D": {"V", "V+V:adjacent"},
        "T": {"W", "C", "C+C:adjacent", "W+C:away"},
        "X": {"C", "C+C:adjacent", "C+C:opposite"},
    }
    assert dict(library.feature_sets("type")) == expected


@pytest.mark.parametrize("frame", ["oriented", "type"])
def test_property_1_holds_in_both_frames(frame: str) -> None:
    sets = default_library().feature_sets(frame)  # type: ignore[arg-type]
    for p, fp in sets.items():
        for q, fq in sets.items():
            if p != q:
                assert not fp <= fq, f"F({p}) inside F({q})"
    default_library().validate()


@pytest.mark.parametrize(
    ("features", "frame", "expected"),
    [
        (["W"], "type", ("O", "T")),
        (["V"], "type", ("L", "D")),
        (["C"], "type", ("L", "T", "X")),
        (["C", "C+C:adjacent"], "type", ("T", "X")),
        (["W_W"], "oriented", ("O:NS", "T:NES")),
        ([], "type", PATTERN_TYPES),
    ],
)
def test_compatible_patterns_hold_all_features(
    features: list[str], frame: str, expected: tuple[str, ...]
) -> None:
    assert default_library().compatible(features, frame=frame) == expected  # type: ignore[arg-type]


def test_validate_names_the_pair_breaking_property_1() -> None:
    library = PatternLibrary(
        (
            Pattern("wide", "O", frozenset({"W_E", "W_W"})),
            Pattern("half", "H", frozenset({"W_E"})),
        )
    )
    with pytest.raises(PatternError, match=r"oriented frame: F\(half\) is inside F\(wide\)"):
        library.validate()


def test_validate_checks_the_type_frame_too() -> None:
    # Distinct oriented label sets, but both types reduce to {W}: equal in the type frame.
    library = PatternLibrary(
        (Pattern("a", "A", frozenset({"W_E"})), Pattern("b", "B", frozenset({"W_N"})))
    )
    with pytest.raises(PatternError, match=r"type frame: F\(A\) equals F\(B\)"):
        library.validate()


def test_patterns_of_one_type_must_agree_on_type_level_features() -> None:
    with pytest.raises(PatternError, match="different type-level features"):
        PatternLibrary(
            (
                Pattern("o1", "O", frozenset({"W_E", "W_W"})),
                Pattern("o2", "O", frozenset({"W_E", "V_NE"})),
            )
        )


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Pattern("p", "P", frozenset({"W_Q"})), "unknown atomic labels W_Q"),
        (lambda: Pattern("p", "P", frozenset()), "at least one atomic label"),
        (lambda: Pattern("p q", "P", frozenset({"W_N"})), "not a valid frame element name"),
        (lambda: PatternLibrary(()), "at least one pattern"),
        (
            lambda: PatternLibrary(
                (Pattern("p", "P", frozenset({"W_N"})), Pattern("p", "P", frozenset({"W_S"})))
            ),
            "defined twice",
        ),
        (
            lambda: PatternLibrary((Pattern("p", "P", frozenset({"W_N"})),), ("Q",)),
            "misses the types P",
        ),
    ],
)
def test_malformed_patterns_and_libraries_are_rejected(make: object, match: str) -> None:
    with pytest.raises(PatternError, match=match):
        make()  # type: ignore[operator]


def test_patterns_and_libraries_are_immutable() -> None:
    pattern = default_library().patterns[0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        pattern.name = "other"  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        default_library().types = ()  # type: ignore[misc]


USER_LIBRARY = """
types = ["O", "T"]

[[pattern]]
name = "corridor"
type = "O"
labels = ["W_E", "W_W"]

[[pattern]]
name = "tee"
type = "T"
labels = ["W_W", "C_NE", "C_SE"]
"""


def test_a_user_library_loads_from_toml(tmp_path: Path) -> None:
    path = tmp_path / "lib.toml"
    path.write_text(USER_LIBRARY, encoding="utf-8")
    library = load_library(path)
    assert library.frame("oriented").elements == ("corridor", "tee")
    assert library.frame("type").elements == ("O", "T")
    assert library.compatible(["W_W"]) == ("corridor", "tee")


def test_a_user_library_may_extend_the_default() -> None:
    text = (
        'include_default = true\n[[pattern]]\nname = "niche"\ntype = "N"\n'
        'labels = ["W_N", "V_SE"]\n'
    )
    library = parse_library(text)
    assert library.frame("oriented").elements[:15] == tuple(SPEC_NAMES)
    assert library.types == (*PATTERN_TYPES, "N")
    assert library.compatible(["W+V:away"], frame="type") == ("N",)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("[[pattern]\n", "malformed TOML"),
        ("colour = 1\n", "unknown keys colour"),
        ('[[pattern]]\nname = "a"\ntype = "A"\n', "missing labels"),
        ('[[pattern]]\nname = "a"\ntype = "A"\nlabels = ["W_X"]\n', "unknown atomic labels W_X"),
        ('[[pattern]]\nname = "a"\ntype = "A"\nlabels = "W_N"\n', "list of atomic labels"),
        (
            '[[pattern]]\nname = "a"\ntype = "A"\nlabels = ["W_N", "W_S"]\n'
            '[[pattern]]\nname = "b"\ntype = "B"\nlabels = ["W_N"]\n',
            r"property \(1\) fails in the oriented frame: F\(b\) is inside F\(a\)",
        ),
    ],
)
def test_malformed_toml_libraries_fail_on_load_with_the_source(text: str, match: str) -> None:
    with pytest.raises(PatternError, match=match) as info:
        parse_library(text, source="mine.toml")
    assert str(info.value).startswith("mine.toml: ")
