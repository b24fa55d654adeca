"""Theorem 1 of the paper as a Hypothesis property.

For every oriented pattern (and every type) and every way of spreading its feature set F
over N robots — each sees a subset, together they see all of F — the conjunctive
combination of their assignments (eq. 2-4):

- with zeta = 0 has that pattern as its only non-empty focal set;
- with zeta > 0 still has it as the pignistic arg-max.
"""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from tbmap.belief import MassFunction, conjunctive
from tbmap.evidence import assign_features, decide
from tbmap.patterns import FrameName, default_library

LIBRARY = default_library()
ELEMENTS = [
    (frame, name)
    for frame in ("oriented", "type")
    for name in LIBRARY.frame(frame)  # type: ignore[arg-type]
]


@st.composite
def spreads(draw: st.DrawFn) -> tuple[FrameName, str, list[frozenset[str]]]:
    """A pattern and its features spread over 1-5 robots, every feature seen by someone."""
    frame, name = draw(st.sampled_from(ELEMENTS))
    features = sorted(LIBRARY.features(name, frame=frame))  # type: ignore[arg-type]
    n = draw(st.integers(min_value=1, max_value=5))
    seen: list[set[str]] = [set() for _ in range(n)]
    for feature in features:
        owners = draw(st.sets(st.integers(0, n - 1), min_size=1))
        for owner in owners:
            seen[owner].add(feature)
    return frame, name, [frozenset(s) for s in seen]  # type: ignore[return-value]


def combine(frame: FrameName, seen: list[frozenset[str]], eta: float, zeta: float) -> MassFunction:
    return conjunctive(*(assign_features(s, frame=frame, eta=eta, zeta=zeta) for s in seen))


@given(spreads(), st.floats(min_value=0.0, max_value=1.0))
def test_with_zeta_0_the_only_non_empty_focal_set_is_the_pattern(
    case: tuple[FrameName, str, list[frozenset[str]]], eta: float
) -> None:
    frame, name, seen = case
    m = combine(frame, seen, eta, 0.0)
    target = m.frame.mask(name)
    assert [k for k in m.focal if k != 0] == [target]


@given(
    spreads(),
    st.floats(min_value=1e-3, max_value=0.95),
    st.floats(min_value=0.0, max_value=1.0),
)
def test_with_zeta_positive_the_pattern_is_the_pignistic_arg_max(
    case: tuple[FrameName, str, list[frozenset[str]]], zeta: float, share: float
) -> None:
    frame, name, seen = case
    eta = share * (1.0 - zeta)
    estimate = decide(combine(frame, seen, eta, zeta))
    assert estimate.pattern == name, estimate.pignistic
