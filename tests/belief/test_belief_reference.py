"""The fast paths against brute-force and exact references, and the numerics of teams."""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from fractions import Fraction

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tbmap.belief import (
    Frame,
    MassFunction,
    belief,
    commonality,
    conjunctive,
    dempster,
    disjunctive,
    implicability,
    pignistic,
    plausibility,
)
from tbmap.belief import combination as rules
from tbmap.belief._kernels import numba_installed, set_numba

Exact = dict[int, Fraction]


@pytest.fixture(params=["numpy", "numba"])
def belief_kernels(request: pytest.FixtureRequest) -> Iterator[str]:
    """Run a test with the numpy code paths, then with the numba kernels."""
    if request.param == "numba" and not numba_installed():
        pytest.skip("numba, the optional accelerator, is not installed")
    previous = set_numba(request.param == "numba")
    yield request.param
    set_numba(previous)


def random_mass(frame: Frame, focal: int, rng: np.random.Generator) -> MassFunction:
    """A mass function with ``focal`` distinct focal sets (the empty set allowed)."""
    size = 1 << len(frame)
    masks = rng.choice(size, size=min(focal, size), replace=False)
    weights = rng.dirichlet(np.ones(masks.size))
    return MassFunction(frame, dict(zip(masks.tolist(), weights.tolist(), strict=True)))


def brute_force(masses: list[MassFunction], operation: str) -> np.ndarray:
    """Combine by looping over every tuple of subsets of the frame (not only focal sets)."""
    size = 1 << len(masses[0].frame)
    result = np.zeros(size)
    for sets in itertools.product(range(size), repeat=len(masses)):
        product = 1.0
        for m, s in zip(masses, sets, strict=True):
            product *= m[s]
        if product:
            combined = sets[0]
            for s in sets[1:]:
                combined = combined & s if operation == "and" else combined | s
            result[combined] += product
    return result


def exact_conjunctive(masses: list[MassFunction]) -> Exact:
    """The conjunctive combination in exact rational arithmetic (floats read exactly)."""
    current: Exact = {k: Fraction(v) for k, v in masses[0].focal.items()}
    for m in masses[1:]:
        nxt: Exact = {}
        for a, va in current.items():
            for b, vb in m.focal.items():
                nxt[a & b] = nxt.get(a & b, Fraction(0)) + va * Fraction(vb)
        current = nxt
    return {k: v for k, v in current.items() if v}


@pytest.mark.parametrize("n", [1, 2, 3, 4])
@pytest.mark.usefixtures("belief_kernels")
def test_rules_match_brute_force_over_all_pairs_of_subsets(n: int) -> None:
    rng = np.random.default_rng(n)
    frame = Frame([f"e{i}" for i in range(n)])
    for _ in range(5):
        ms = [random_mass(frame, int(rng.integers(1, 1 << n)) + 1, rng) for _ in range(2)]
        assert_allclose(conjunctive(*ms).to_dense(), brute_force(ms, "and"), atol=1e-14)
        assert_allclose(disjunctive(*ms).to_dense(), brute_force(ms, "or"), atol=1e-14)
        three = [*ms, random_mass(frame, 3, rng)]
        assert_allclose(conjunctive(*three).to_dense(), brute_force(three, "and"), atol=1e-14)


@pytest.mark.parametrize("n", [1, 3, 5])
def test_transforms_match_their_definitions(n: int) -> None:
    rng = np.random.default_rng(10 + n)
    frame = Frame([f"e{i}" for i in range(n)])
    m = random_mass(frame, 6, rng)
    size = 1 << n
    q = [sum(m[b] for b in range(size) if b & a == a) for a in range(size)]
    b = [sum(m[c] for c in range(size) if c & a == c) for a in range(size)]
    bel = [sum(m[c] for c in range(1, size) if c & a == c) for a in range(size)]
    pl = [sum(m[c] for c in range(size) if c & a) for a in range(size)]
    assert_allclose(commonality(m), q, atol=1e-14)
    assert_allclose(implicability(m), b, atol=1e-14)
    assert_allclose(belief(m), bel, atol=1e-14)
    assert_allclose(plausibility(m), pl, atol=1e-14)


def _operands(ms: list[MassFunction]) -> list[tuple[np.ndarray, np.ndarray]]:
    return [(m.masks, m.values) for m in ms]


def _sparse(ms: list[MassFunction]) -> MassFunction:
    n = len(ms[0].frame)
    current = (ms[0].masks, ms[0].values)
    for m in ms[1:]:
        current = rules._pairwise(n, current, (m.masks, m.values), np.bitwise_and)
    return MassFunction._from_arrays(ms[0].frame, *current)


@pytest.mark.parametrize(("n", "count", "focal"), [(3, 2, 5), (6, 2, 40), (8, 3, 30), (10, 5, 8)])
@pytest.mark.usefixtures("belief_kernels")
def test_sparse_and_dense_paths_agree(n: int, count: int, focal: int) -> None:
    rng = np.random.default_rng(100 * n + count)
    frame = Frame([f"e{i}" for i in range(n)])
    ms = [random_mass(frame, focal, rng) for _ in range(count)]
    sparse = _sparse(ms)
    assert conjunctive(*ms).max_abs_difference(sparse) < 1e-12
    dense = rules._dense_product(n, _operands(ms))
    assert dense is not None, "the dense path refused a well-conditioned case"
    dense_m = MassFunction._from_arrays(frame, *dense)
    assert set(dense_m.focal) == set(sparse.focal)  # exact support: no rounding noise
    for k, v in sparse.focal.items():
        assert dense_m[k] == pytest.approx(v, rel=1e-9, abs=1e-15)


@pytest.mark.usefixtures("belief_kernels")
def test_conjunctive_takes_the_dense_path_when_it_is_cheaper() -> None:
    rng = np.random.default_rng(5)
    frame = Frame([f"e{i}" for i in range(8)])
    ms = [random_mass(frame, 200, rng) for _ in range(2)]
    assert rules._prefer_dense(8, 200, 200, 1)
    auto = conjunctive(*ms)
    assert set(auto.focal) == set(_sparse(ms).focal)
    assert auto.max_abs_difference(_sparse(ms)) < 1e-14
    assert not rules._prefer_dense(15, 8, 8, 1)


@pytest.mark.usefixtures("belief_kernels")
def test_team_of_100_near_total_conflict_keeps_betp_exact() -> None:
    # Conflict 1 - 1e-20: 1 - K is 0.0 in floating point, so dividing by it fails;
    # the sum of the non-empty masses does not.
    frame = Frame(["a", "b", "c"])
    rng = np.random.default_rng(7)
    team = []
    for _ in range(100):
        p = float(rng.uniform(0.55, 0.7))
        team.append(MassFunction(frame, {"a": p, "b": 0.99 - p, frame.full: 0.01}))
    exact = exact_conjunctive(team)
    nonempty = sum(v for k, v in exact.items() if k)
    assert 1e-23 < nonempty < 1e-18  # the case the issue asks for
    combined = conjunctive(*team)
    assert combined.conflict == pytest.approx(1.0)
    for k, v in exact.items():
        if k:
            assert combined[k] == pytest.approx(float(v), rel=1e-12, abs=0)
    betp = pignistic(combined)
    exact_betp = {
        name: sum(v / k.bit_count() for k, v in exact.items() if k >> i & 1) / nonempty
        for i, name in enumerate(frame)
    }
    for name in frame:
        assert betp[name] == pytest.approx(float(exact_betp[name]), rel=1e-12, abs=0)
    normalised = dempster(*team)
    assert betp["b"] < 1e-20  # tiny, and still right to 12 digits
    assert normalised[["b"]] == pytest.approx(float(exact[2] / nonempty), rel=1e-12, abs=0)


@pytest.mark.usefixtures("belief_kernels")
def test_the_dense_path_refuses_when_it_would_lose_a_tiny_mass() -> None:
    # m(a) = 1e-25 under m(a, b) ~ 1: the inverse transform gets m(a) as q(a) - q(a, b),
    # a difference of two numbers near 1, so it cannot know m(a) to any precision.
    frame = Frame(["a", "b", "c"])
    m1 = MassFunction(frame, {"a": 1e-25, ("a", "b"): 1.0})
    m2 = MassFunction(frame, {("a", "b"): 0.5, frame.full: 0.5})
    assert rules._dense_product(3, _operands([m1, m2])) is None
    exact = exact_conjunctive([m1, m2])
    combined = conjunctive(m1, m2)
    assert combined[["a"]] == pytest.approx(float(exact[1]), rel=1e-15, abs=0)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.usefixtures("belief_kernels")
def test_whatever_the_dense_path_returns_is_certified(seed: int) -> None:
    # Masses spread over many orders of magnitude; the dense path either refuses or
    # returns the exact support with every mass within 1e-6 of the exact value.
    rng = np.random.default_rng(seed)
    frame = Frame([f"e{i}" for i in range(5)])
    team = []
    for _ in range(int(rng.integers(2, 5))):
        masks = rng.choice(32, size=int(rng.integers(2, 12)), replace=False)
        weights = 10.0 ** rng.uniform(-30, 0, size=masks.size)
        weights /= weights.sum()
        team.append(MassFunction(frame, dict(zip(masks.tolist(), weights.tolist(), strict=True))))
    exact = exact_conjunctive(team)
    dense = rules._dense_product(5, _operands(team))
    if dense is not None:
        result = MassFunction._from_arrays(frame, *dense)
        assert set(result.focal) == set(exact)
        for k, v in exact.items():
            assert result[k] == pytest.approx(float(v), rel=1e-6 if k else 0, abs=0 if k else 1e-10)
    auto = conjunctive(*team)
    assert set(auto.focal) == set(exact)
    for k, v in exact.items():
        assert auto[k] == pytest.approx(float(v), rel=1e-6 if k else 0, abs=1e-10 if not k else 0)
