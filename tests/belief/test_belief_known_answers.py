"""Known answers from the literature (each test cites where its numbers come from)."""

from __future__ import annotations

import pytest
from numpy.testing import assert_allclose

from tbmap.belief import (
    Frame,
    MassFunction,
    cautious,
    conjunctive,
    dempster,
    discount,
    disjunctive,
    pignistic,
)
from tbmap.errors import TotalConflictError

ABCD = Frame(["a", "b", "c", "d"])


def _as_dict(m: MassFunction) -> dict[str, float]:
    return {m.frame.format(k): v for k, v in m.focal.items()}


def _assert_masses(m: MassFunction, expected: dict[str, float]) -> None:
    got = _as_dict(m)
    assert set(got) == set(expected), (got, expected)
    assert_allclose([got[k] for k in expected], list(expected.values()), rtol=0, atol=1e-12)


@pytest.fixture
def abcd() -> tuple[MassFunction, MassFunction]:
    # The four-element example of issue 2 (a textbook case of the TBM rules; every
    # number below can be checked by hand: e.g. m(a) = .4*.3 + .1*.3 = .15).
    m1 = MassFunction(ABCD, {"a": 0.4, "b": 0.2, ("a", "d"): 0.1, ABCD.full: 0.3})
    m2 = MassFunction(ABCD, {"b": 0.5, "c": 0.2, ("a", "c"): 0.3})
    return m1, m2


def test_abcd_conjunctive(abcd: tuple[MassFunction, MassFunction]) -> None:
    expected = {"{}": 0.45, "{a}": 0.15, "{b}": 0.25, "{c}": 0.06, "{a,c}": 0.09}
    _assert_masses(conjunctive(*abcd), expected)


def test_abcd_dempster_divides_the_non_empty_masses_by_055(
    abcd: tuple[MassFunction, MassFunction],
) -> None:
    expected = {"{a}": 0.15, "{b}": 0.25, "{c}": 0.06, "{a,c}": 0.09}
    _assert_masses(dempster(*abcd), {k: v / 0.55 for k, v in expected.items()})


def test_abcd_disjunctive(abcd: tuple[MassFunction, MassFunction]) -> None:
    expected = {
        "{a,b}": 0.2,
        "{a,c}": 0.2,
        "{b}": 0.1,
        "{b,c}": 0.04,
        "{a,b,c}": 0.06,
        "{a,b,d}": 0.05,
        "{a,c,d}": 0.05,
        "{a,b,c,d}": 0.3,
    }
    _assert_masses(disjunctive(*abcd), expected)


def test_abcd_pignistic(abcd: tuple[MassFunction, MassFunction]) -> None:
    # BetP(a) = .4 + .1/2 + .3/4 = .525 (Smets 2005, the pignistic transformation).
    betp = pignistic(abcd[0])
    assert_allclose([betp[x] for x in "abcd"], [0.525, 0.275, 0.075, 0.125], atol=1e-12)


TWO = Frame(["C1", "C2"])


def _two(values: list[float]) -> MassFunction:
    """A mass function on {C1, C2} from [m(empty), m(C1), m(C2), m(Omega)]."""
    return MassFunction(TWO, dict(enumerate(values)))


def test_two_class_example() -> None:
    # Issue 2's two-class example, masses listed as [empty, C1, C2, Omega]; checked by
    # hand: m12(empty) = .3*.4 + .7*.5 = .47, m12(C1) = .3*.5 + .3*.1 = .18.
    m1, m2, m3 = _two([0, 0.3, 0.7, 0]), _two([0, 0.5, 0.4, 0.1]), _two([0.1, 0.2, 0.7, 0])
    assert_allclose(conjunctive(m1, m2).to_dense(), [0.47, 0.18, 0.35, 0], atol=1e-12)
    assert_allclose(conjunctive(m1, m2, m3).to_dense(), [0.719, 0.036, 0.245, 0], atol=1e-12)
    assert_allclose(disjunctive(m1, m2).to_dense(), [0, 0.15, 0.28, 0.57], atol=1e-12)


def test_cautious_rule_denoeux_2008() -> None:
    # Denoeux, T. (2008). Conjunctive and disjunctive combination of belief functions
    # induced by nondistinct bodies of evidence. Artificial Intelligence 172, 234-264.
    frame = Frame(["a", "b", "c"])
    m1 = MassFunction(frame, {("a", "b"): 0.3, ("b", "c"): 0.5, frame.full: 0.2})
    m2 = MassFunction(frame, {"b": 0.3, ("b", "c"): 0.4, frame.full: 0.3})
    expected = {"{b}": 0.6, "{a,b}": 0.12, "{b,c}": 0.2, "{a,b,c}": 0.08}
    _assert_masses(cautious(m1, m2), expected)


def test_discounting_mercier_2006() -> None:
    # Mercier, D., Denoeux, T., Masson, M.-H. (2006). Refined sensor tuning in the belief
    # function framework using contextual discounting. IPMU (classical discounting).
    frame = Frame(["a", "r", "x"])
    m = MassFunction(frame, {"a": 0.5, "r": 0.5})
    _assert_masses(discount(m, 0.4), {"{a}": 0.3, "{r}": 0.3, "{a,r,x}": 0.4})


def test_zadeh_example() -> None:
    # Zadeh, L. A. (1986). A simple view of the Dempster-Shafer theory of evidence and
    # its implication for the rule of combination. AI Magazine 7(2).
    frame = Frame(["M", "C", "T"])
    m1 = MassFunction(frame, {"M": 0.99, "T": 0.01})
    m2 = MassFunction(frame, {"C": 0.99, "T": 0.01})
    _assert_masses(conjunctive(m1, m2), {"{}": 0.9999, "{T}": 0.0001})
    _assert_masses(dempster(m1, m2), {"{T}": 1.0})


def test_dempster_raises_at_total_conflict() -> None:
    frame = Frame(["a", "b"])
    with pytest.raises(TotalConflictError, match="total conflict"):
        dempster(MassFunction.categorical(frame, "a"), MassFunction.categorical(frame, "b"))
