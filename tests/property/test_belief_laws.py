"""Hypothesis laws of the belief core on random mass functions (frames of 1 to 8 elements)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from tbmap.belief import (
    Frame,
    MassFunction,
    coarsen,
    commonality,
    conjunctive,
    dempster,
    discount,
    disjunctive,
    from_commonality,
    from_implicability,
    implicability,
    pignistic,
    refine,
)
from tbmap.belief import combination as rules

TOL = 1e-12


@st.composite
def frames(draw: st.DrawFn, max_size: int = 8) -> Frame:
    return Frame([f"w{i}" for i in range(draw(st.integers(1, max_size)))])


@st.composite
def masses(draw: st.DrawFn, frame: Frame, empty: bool = True) -> MassFunction:
    lowest = 0 if empty else 1
    sets = draw(st.lists(st.integers(lowest, frame.full), min_size=1, max_size=6))
    weights = draw(st.lists(st.integers(1, 1000), min_size=len(sets), max_size=len(sets)))
    total = sum(weights)
    focal: dict[int, float] = {}
    for s, w in zip(sets, weights, strict=True):
        focal[s] = focal.get(s, 0.0) + w / total
    return MassFunction(frame, focal)


@st.composite
def pairs(draw: st.DrawFn, count: int = 2) -> list[MassFunction]:
    frame = draw(frames())
    return [draw(masses(frame)) for _ in range(count)]


def close(a: MassFunction, b: MassFunction, tol: float = TOL) -> bool:
    return a.max_abs_difference(b) <= tol


@given(pairs())
def test_conjunctive_and_disjunctive_commute(ms: list[MassFunction]) -> None:
    m1, m2 = ms
    assert close(conjunctive(m1, m2), conjunctive(m2, m1))
    assert close(disjunctive(m1, m2), disjunctive(m2, m1))


@given(pairs(3))
def test_conjunctive_and_disjunctive_associate(ms: list[MassFunction]) -> None:
    m1, m2, m3 = ms
    left = conjunctive(conjunctive(m1, m2), m3)
    assert close(left, conjunctive(m1, conjunctive(m2, m3)))
    assert close(left, conjunctive(m1, m2, m3))
    left = disjunctive(disjunctive(m1, m2), m3)
    assert close(left, disjunctive(m1, disjunctive(m2, m3)))
    assert close(left, disjunctive(m1, m2, m3))


@given(st.data())
def test_vacuous_is_neutral_for_conjunctive(data: st.DataObject) -> None:
    frame = data.draw(frames())
    m = data.draw(masses(frame))
    assert close(conjunctive(m, MassFunction.vacuous(frame)), m)
    assert close(disjunctive(m, MassFunction.categorical(frame, 0)), m)


@given(st.data())
def test_transforms_round_trip(data: st.DataObject) -> None:
    frame = data.draw(frames())
    m = data.draw(masses(frame))
    assert close(from_commonality(frame, commonality(m)), m)
    assert close(from_implicability(frame, implicability(m)), m)


@given(pairs())
def test_conjunctive_is_the_inverse_of_the_product_of_commonalities(
    ms: list[MassFunction],
) -> None:
    m1, m2 = ms
    product = commonality(m1) * commonality(m2)
    assert close(conjunctive(m1, m2), from_commonality(m1.frame, product))


@given(pairs())
def test_disjunctive_multiplies_implicabilities(ms: list[MassFunction]) -> None:
    m1, m2 = ms
    product = implicability(m1) * implicability(m2)
    np.testing.assert_allclose(implicability(disjunctive(m1, m2)), product, atol=TOL)


@given(pairs(3))
def test_sparse_and_dense_paths_agree(ms: list[MassFunction]) -> None:
    n = len(ms[0].frame)
    dense = rules._dense_product(n, [(m.masks, m.values) for m in ms])
    if dense is not None:  # refused only when it cannot certify every mass
        sparse = conjunctive(*ms)
        combined = MassFunction._from_arrays(ms[0].frame, *dense)
        assert set(combined.focal) == set(sparse.focal)
        assert close(combined, sparse)


@given(st.data())
def test_pignistic_sums_to_one(data: st.DataObject) -> None:
    frame = data.draw(frames())
    m = data.draw(masses(frame, empty=False))
    betp = pignistic(m)
    assert math.isclose(sum(betp.values()), 1.0, abs_tol=TOL)
    assert all(p >= 0.0 for p in betp.values())


@given(pairs())
def test_dempster_is_normalised(ms: list[MassFunction]) -> None:
    combined = conjunctive(*ms)
    if combined.conflict < 1.0 - 1e-9:
        normalised = dempster(*ms)
        assert normalised.conflict == 0.0
        assert math.isclose(math.fsum(normalised.focal.values()), 1.0, abs_tol=TOL)


@given(st.data())
def test_discount_by_one_is_vacuous(data: st.DataObject) -> None:
    frame = data.draw(frames())
    m = data.draw(masses(frame))
    assert discount(m, 1.0) == MassFunction.vacuous(frame)
    rate = data.draw(st.floats(0.0, 1.0))
    assert math.isclose(math.fsum(discount(m, rate).focal.values()), 1.0, abs_tol=TOL)


@given(st.data())
def test_coarsen_of_refine_is_identity(data: st.DataObject) -> None:
    coarse = data.draw(frames(max_size=4))
    per_element = data.draw(st.lists(st.integers(1, 3), min_size=len(coarse), max_size=len(coarse)))
    fine_names = [f"{c}.{j}" for c, k in zip(coarse, per_element, strict=True) for j in range(k)]
    fine = Frame(fine_names)
    mapping = {name: name.split(".")[0] for name in fine_names}
    m = data.draw(masses(coarse))
    assert close(coarsen(refine(m, fine, mapping), coarse, mapping), m)
