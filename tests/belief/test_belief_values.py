"""Mass functions as values: validation, JSON, immutability; the one-assignment operations."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tbmap.belief import (
    Frame,
    MassFunction,
    cautious,
    coarsen,
    condition,
    conjunctive,
    conjunctive_weights,
    discount,
    disjunctive,
    from_conjunctive_weights,
    normalize,
    pignistic,
    refine,
    superset_sum,
)
from tbmap.errors import FrameMismatchError, InvalidFrameError, InvalidMassError, TotalConflictError

FRAME = Frame(["a", "b", "c"])


@pytest.mark.parametrize(
    ("masses", "match"),
    [
        ({"a": -0.1, "b": 1.1}, "finite and >= 0"),
        ({"a": float("nan"), "b": 1.0}, "finite and >= 0"),
        ({"a": float("inf")}, "finite and >= 0"),
        ({"a": 0.5}, "sum to 1"),
        ({"z": 1.0}, "not an element"),
        ({8: 1.0}, "not a subset"),
        ({"a": "x"}, "not a number"),
    ],
)
def test_invalid_masses_raise(masses: dict[object, object], match: str) -> None:
    with pytest.raises(InvalidMassError, match=match):
        MassFunction(FRAME, masses)  # type: ignore[arg-type]


def test_keys_naming_one_set_add_up_and_zeros_are_dropped() -> None:
    m = MassFunction(FRAME, {"a": 0.25, ("a",): 0.25, 1: 0.25, FRAME.full: 0.25, "b": 0.0})
    assert dict(m.focal) == {1: 0.75, 7: 0.25}
    assert m[["b"]] == 0.0
    assert len(m) == 2


def test_json_round_trip_and_empty_set() -> None:
    m = MassFunction(FRAME, {0: 0.2, ("a", "c"): 0.8})
    text = m.to_json()
    assert '"set": []' in text
    assert MassFunction.from_json(text) == m
    assert MassFunction.from_dense(FRAME, m.to_dense()) == m


def test_mass_functions_are_immutable() -> None:
    m = MassFunction(FRAME, {"a": 0.6, FRAME.full: 0.4})
    with pytest.raises(AttributeError):
        m._frame = Frame(["x"])  # type: ignore[misc]
    with pytest.raises(TypeError):
        m.focal[1] = 0.5  # type: ignore[index]
    with pytest.raises(ValueError, match="read-only"):
        m.values[0] = 0.5
    with pytest.raises(ValueError, match="read-only"):
        m.masks[0] = 3
    before = dict(m.focal)
    other = MassFunction(FRAME, {"b": 1.0})
    for result in (
        conjunctive(m, other),
        disjunctive(m, other),
        discount(m, 0.3),
        condition(m, ["a"]),
        cautious(m, m),
    ):
        assert isinstance(result, MassFunction)
    assert dict(m.focal) == before
    assert hash(m) == hash(MassFunction(FRAME, before))


def test_rules_need_one_frame() -> None:
    other = MassFunction.vacuous(Frame(["a", "b"]))
    for rule in (conjunctive, disjunctive, cautious):
        with pytest.raises(FrameMismatchError):
            rule(MassFunction.vacuous(FRAME), other)


def test_discount_limits_and_bad_rates() -> None:
    m = MassFunction(FRAME, {0: 0.1, "a": 0.9})
    assert discount(m, 0.0) == m
    assert discount(m, 1.0) == MassFunction.vacuous(FRAME)
    assert discount(m, 0.5)[0] == pytest.approx(0.05)
    for rate in (-0.1, 1.5, float("nan"), True):
        with pytest.raises(InvalidMassError, match="rate"):
            discount(m, rate)


def test_condition_is_tbm_conditioning() -> None:
    m = MassFunction(FRAME, {"a": 0.5, ("b", "c"): 0.3, FRAME.full: 0.2})
    conditioned = condition(m, ["b", "c"])
    assert conditioned[0] == pytest.approx(0.5)
    assert conditioned[["b", "c"]] == pytest.approx(0.5)
    assert condition(m, FRAME.full) == m
    with pytest.raises(TotalConflictError):
        condition(MassFunction(FRAME, {"a": 1.0}), ["b"], normalized=True)
    with pytest.raises(InvalidMassError):
        condition(m, ["z"])


def test_normalize_keeps_precision_near_total_conflict() -> None:
    m = MassFunction(FRAME, {0: 1.0, "a": 3e-21, "b": 1e-21})
    assert 1.0 - m.conflict == 0.0  # 1 - K has lost everything
    n = normalize(m)
    assert n[["a"]] == pytest.approx(0.75, rel=1e-15)
    assert pignistic(m)["b"] == pytest.approx(0.25, rel=1e-15)
    with pytest.raises(TotalConflictError):
        pignistic(MassFunction(FRAME, {0: 1.0}))


OMEGA15 = Frame(
    [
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
)
TYPES = Frame(["L", "O", "D", "T", "X"])
TYPE_OF = {name: name.split(":")[0] for name in OMEGA15}


def test_coarsen_and_refine_between_the_oriented_and_the_type_frames() -> None:
    m = MassFunction(TYPES, {"T": 0.5, ("O", "T"): 0.3, TYPES.full: 0.2})
    fine = refine(m, OMEGA15, TYPE_OF)
    assert fine[OMEGA15.full] == pytest.approx(0.2)
    assert fine[[n for n in OMEGA15 if n.startswith("T:")]] == pytest.approx(0.5)
    assert coarsen(fine, TYPES, TYPE_OF) == m
    oriented = MassFunction(OMEGA15, {"T:NES": 0.6, ("L:NE", "T:NES"): 0.4})
    assert dict(coarsen(oriented, TYPES, TYPE_OF).focal) == {
        TYPES.mask("T"): 0.6,
        TYPES.mask(["L", "T"]): 0.4,
    }


@pytest.mark.parametrize(
    ("mapping", "match"),
    [
        ({**TYPE_OF, "X:NESW": "Z"}, "not an element"),
        ({k: v for k, v in TYPE_OF.items() if k != "X:NESW"}, "missing"),
        ({**TYPE_OF, "extra": "L"}, "unknown"),
        ({k: ("L" if v == "X" else v) for k, v in TYPE_OF.items()}, "without fine elements"),
    ],
)
def test_bad_refinings_raise(mapping: dict[str, str], match: str) -> None:
    with pytest.raises(InvalidFrameError, match=match):
        refine(MassFunction.vacuous(TYPES), OMEGA15, mapping)


def test_weights_round_trip_and_cautious_is_idempotent() -> None:
    rng = np.random.default_rng(3)
    for _ in range(5):
        masks = rng.choice(7, size=3, replace=False)
        values = rng.dirichlet(np.ones(4))
        focal = dict(zip([*masks.tolist(), 7], values.tolist(), strict=True))
        m = MassFunction(FRAME, focal)
        w = conjunctive_weights(m)
        assert from_conjunctive_weights(FRAME, w).max_abs_difference(m) < 1e-12
        assert cautious(m, m).max_abs_difference(m) < 1e-12
    with pytest.raises(InvalidMassError, match="non-dogmatic"):
        conjunctive_weights(MassFunction(FRAME, {"a": 1.0}))


def test_simple_assignments_have_their_weight() -> None:
    # {A: 1 - w, Omega: w} has weight w on A and 1 elsewhere (Smets 1995).
    m = MassFunction(FRAME, {("a", "b"): 0.3, FRAME.full: 0.7})
    expected = np.ones(8)
    expected[FRAME.mask(["a", "b"])] = 0.7
    assert_allclose(conjunctive_weights(m), expected, atol=1e-12)


def test_superset_sum_does_not_change_its_argument() -> None:
    v = np.array([0.1, 0.2, 0.3, 0.4])
    superset_sum(v)
    assert_allclose(v, [0.1, 0.2, 0.3, 0.4])
