"""One robot's assignment: eq. 2 and 3 exactly, vacuous cases, zeta and quality."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest
from numpy.testing import assert_allclose

from tbmap.belief import MassFunction
from tbmap.errors import EvidenceError, FrameMismatchError, PatternError
from tbmap.evidence import (
    assign,
    assign_features,
    assign_step_two,
    coarsen_to_types,
    observed_elements,
    zeta_from_quality,
)
from tbmap.patterns import AtomicElement, Pattern, PatternLibrary, oriented_frame, type_frame


def masses(m: MassFunction) -> dict[tuple[str, ...], float]:
    return {m.frame.names(k): v for k, v in m.focal.items()}


def test_eq_3_spreads_the_rest_over_a_minus_one_pattern_by_similarity() -> None:
    # A concave corner: A = {L, T, X}, similarities 1/3, 1/4, 1/3 (|F| = 3, 4, 3).
    m = assign(["C_SE"], frame="type", eta=0.6, zeta=0.1)
    total = 1 / 3 + 1 / 4 + 1 / 3
    chi = {
        ("T", "X"): (total - 1 / 3) / (2 * total),
        ("L", "X"): (total - 1 / 4) / (2 * total),
        ("L", "T"): (total - 1 / 3) / (2 * total),
    }
    expected = {("L", "T", "X"): 0.6, ("L", "O", "D", "T", "X"): 0.1}
    expected |= {b: 0.3 * c for b, c in chi.items()}
    got = masses(m)
    assert set(got) == set(expected)
    assert_allclose([got[k] for k in expected], list(expected.values()), rtol=1e-12)


def test_eq_3_in_the_oriented_frame_weights_by_feature_coverage() -> None:
    # C_SE: A = {L:ES, T:NES, T:ESW, X:NESW}, alphas 1/3, 1/6, 1/6, 1/10.
    m = assign(["C_SE"], eta=0.6, zeta=0.1)
    alphas = {"L:ES": 1 / 3, "T:NES": 1 / 6, "T:ESW": 1 / 6, "X:NESW": 1 / 10}
    total = sum(alphas.values())
    for left_out, alpha in alphas.items():
        b = tuple(name for name in oriented_frame() if name in alphas and name != left_out)
        assert_allclose(m[b], 0.3 * (total - alpha) / (3 * total), rtol=1e-12)
    assert_allclose(m[tuple(alphas)], 0.6)
    assert_allclose(m[oriented_frame().full], 0.1)


@pytest.mark.parametrize(("labels", "size"), [(["W_W"], 2), (["W_W", "W_E"], 1)])
def test_without_a_b_j_of_two_or_more_patterns_a_takes_the_rest(
    labels: list[str], size: int
) -> None:
    m = assign(labels, eta=0.6, zeta=0.1)
    (a,) = (k for k in m.focal if k != oriented_frame().full)
    assert bin(a).count("1") == size
    assert_allclose(m[a], 0.9)


def test_masses_on_the_same_set_add() -> None:
    # Every pattern of this library holds W_E, so A is Omega: m(Omega) = eta + zeta.
    library = PatternLibrary(
        (
            Pattern("a", "A", frozenset({"W_E", "W_W"})),
            Pattern("b", "B", frozenset({"W_E", "C_SE"})),
            Pattern("c", "C", frozenset({"W_E", "V_NW"})),
        )
    )
    m = assign(["W_E"], eta=0.6, zeta=0.1, library=library)
    assert_allclose(m[("a", "b", "c")], 0.7)
    for pair in (("a", "b"), ("a", "c"), ("b", "c")):
        assert_allclose(m[pair], 0.1)


@pytest.mark.parametrize("frame", ["oriented", "type"])
def test_no_features_give_the_vacuous_assignment(frame: str) -> None:
    m = assign([], frame=frame)  # type: ignore[arg-type]
    assert m == MassFunction.vacuous(m.frame)


def test_features_no_pattern_holds_give_the_vacuous_assignment() -> None:
    m = assign(["W_N", "V_NE"])  # a wall and a convex corner no pattern has together
    assert m == MassFunction.vacuous(oriented_frame())


def test_every_form_of_observation_gives_the_same_assignment() -> None:
    @dataclass(frozen=True)
    class Extraction:
        elements: tuple[AtomicElement, ...]
        quality: float

    expected = assign(["W_W", "C_SE"])
    elements = (AtomicElement("W_W"), AtomicElement("C_SE"))
    for observation in (
        "W_W C_SE",
        "W_W,C_SE",
        ("C_SE", "W_W"),
        elements,
        Extraction(elements, 0.3),
        iter(["W_W", "C_SE"]),
    ):
        assert assign(observation) == expected  # type: ignore[arg-type]


def test_observed_elements_rejects_what_is_not_an_observation() -> None:
    with pytest.raises(EvidenceError, match="an observation is"):
        observed_elements(42)  # type: ignore[arg-type]


def test_zeta_follows_quality_between_zeta_min_and_zeta_max() -> None:
    assert zeta_from_quality(1.0) == pytest.approx(0.02)
    assert zeta_from_quality(0.0) == pytest.approx(0.2)
    assert zeta_from_quality(0.25, zeta_min=0.0, zeta_max=0.4) == pytest.approx(0.3)
    m = assign(["W_W"], frame="type", zeta=0.3, quality=1.0)  # quality overrides zeta
    assert_allclose(m[type_frame().full], 0.02)
    assert_allclose(m[("O", "T")], 0.98)


def test_quality_auto_takes_the_extractions_own_quality() -> None:
    @dataclass(frozen=True)
    class Extraction:
        elements: tuple[AtomicElement, ...]
        quality: float

    m = assign(Extraction((AtomicElement("W_W"),), 0.5), frame="type", quality="auto")
    assert_allclose(m[type_frame().full], 0.11)
    with pytest.raises(EvidenceError, match=r"needs an observation with a \.quality"):
        assign(["W_W"], quality="auto")


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"eta": -0.1}, "eta must be in"),
        ({"zeta": -0.01}, "zeta must be in"),
        ({"eta": 0.7, "zeta": 0.4}, "eta [+] zeta must not exceed 1"),
        ({"eta": math.nan}, "eta must be in"),
        ({"zeta": True}, "zeta must be a number"),
        ({"quality": 1.5}, "quality must be in"),
        ({"quality": 0.5, "zeta_min": 0.3, "zeta_max": 0.2}, "must not exceed zeta_max"),
        ({"quality": 0.5, "eta": 0.9, "zeta_max": 0.2}, "eta [+] zeta_max must not exceed 1"),
    ],
)
def test_invalid_eta_zeta_or_quality_raise_a_value_error(
    params: dict[str, object], match: str
) -> None:
    with pytest.raises(EvidenceError, match=match) as info:
        assign(["W_W"], **params)  # type: ignore[arg-type]
    assert isinstance(info.value, ValueError)


def test_eta_plus_zeta_equal_to_one_is_allowed() -> None:
    m = assign(["C_SE"], frame="type", eta=0.9, zeta=0.1)
    assert_allclose(m[("L", "T", "X")], 0.9)
    assert len(m) == 2


def test_unknown_labels_and_frames_raise_pattern_error() -> None:
    with pytest.raises(PatternError, match="unknown atomic label 'W_Q'"):
        assign(["W_Q"])
    with pytest.raises(PatternError, match="frame must be"):
        assign(["W_N"], frame="both")  # type: ignore[arg-type]


def test_step_two_assigns_on_a_frame_of_the_candidates_orientations_only() -> None:
    m = assign_step_two("W_W", ["O", "T"])
    universe = ("O:NS", "O:EW", "T:NES", "T:ESW", "T:NSW", "T:NEW")
    assert m.frame.elements == universe
    assert masses(m) == pytest.approx({("O:NS", "T:NES"): 0.9, universe: 0.1})
    # The candidates' order does not matter: the library's order is kept.
    assert assign_step_two("W_W", ["T", "O"]) == m
    assert masses(assign_step_two("W_W", ["O"])) == pytest.approx(
        {("O:NS",): 0.9, ("O:NS", "O:EW"): 0.1}
    )
    assert masses(assign_step_two("", ["D"])) == {("D:N", "D:E", "D:S", "D:W"): 1.0}
    # A feature none of the candidates' orientations holds: vacuous on step 2's frame.
    assert masses(assign_step_two("V_NE", ["O"])) == {("O:NS", "O:EW"): 1.0}


def test_step_two_needs_known_candidates() -> None:
    with pytest.raises(EvidenceError, match="at least one candidate"):
        assign_step_two("W_W", [])
    with pytest.raises(PatternError, match="'Q' is not a type"):
        assign_step_two("W_W", ["Q"])
    with pytest.raises(PatternError, match="'OT' is not a type"):
        assign_step_two("W_W", "OT")  # one string is one type name
    assert assign_step_two("W_W", "O") == assign_step_two("W_W", ["O"])


def test_among_restricts_the_frame_and_rejects_strangers() -> None:
    m = assign_features({"W"}, frame="type", among=["D", "O"])
    assert m.frame.elements == ("O", "D")
    assert masses(m) == pytest.approx({("O",): 0.9, ("O", "D"): 0.1})
    with pytest.raises(EvidenceError, match="not in the type frame"):
        assign_features({"W"}, frame="type", among=["Q"])


def test_coarsening_moves_each_set_to_its_types() -> None:
    m = assign(["C_SE"])
    coarse = coarsen_to_types(m)
    assert coarse.frame == type_frame()
    without_l = m[("T:NES", "T:ESW", "X:NESW")]
    assert without_l > 0
    without_x = m[("L:ES", "T:NES", "T:ESW")]
    assert_allclose(coarse[("T", "X")], without_l)
    assert_allclose(coarse[("L", "T")], without_x)
    assert_allclose(coarse[("L", "T", "X")], 0.9 - without_l - without_x)
    assert_allclose(coarse[type_frame().full], 0.1)
    with pytest.raises(FrameMismatchError):
        coarsen_to_types(assign(["C_SE"], frame="type"))
    step_two = coarsen_to_types(assign_step_two("W_W", ["O", "T"]))
    assert masses(step_two) == pytest.approx({("O", "T"): 1.0})


def test_assignments_are_immutable_values() -> None:
    m = assign(["W_W"])
    with pytest.raises(AttributeError):
        m.frame = type_frame()  # type: ignore[misc]
