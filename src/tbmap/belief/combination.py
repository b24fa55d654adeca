"""Combination rules: the TBM conjunctive rule (paper eq. 4) and its relatives.

All rules are n-ary and need their operands on one frame. The conjunctive rule (and the
disjunctive one, its De Morgan dual) picks its algorithm by size:

* *sparse*: every pair of focal sets is intersected, masses multiplied, equal sets summed
  (plain Python for a few pairs, numpy otherwise, and the optional numba kernel for
  teams). Only products and sums of positive numbers, so every mass keeps its relative
  precision however small it is (a team of 100 robots near total conflict included).
* *dense*: the product of the operands' commonality functions, computed by the fast
  Möbius transform (one batched transform for a group of operands, one inverse). Its
  inverse transform takes alternating sums, so a mass much smaller than the commonality
  of its set could lose relative precision and exact zeros come out as rounding noise.
  The dense path therefore also counts, exactly, the ways each set arises (the same
  transform on 0/1 indicators, whole numbers below 2**52), which gives the exact support,
  and bounds the rounding error of every mass (a rigorous, loose bound). When some focal
  mass is not certified to a relative 1e-6 and an absolute 1e-10, the sparse path is
  used instead.

Normalisation (Dempster's rule, conditioning) divides by the sum of the non-empty
masses, never by 1 - m(empty), so it stays exact when the conflict approaches 1.

References
----------
Smets, P. (1990). The combination of evidence in the transferable belief model.
IEEE Trans. PAMI 12(5). Smets, P. and Kennes, R. (1994). The transferable belief model.
Artificial Intelligence 66. Denoeux, T. (2008). Conjunctive and disjunctive combination of
belief functions induced by nondistinct bodies of evidence. Artificial Intelligence 172.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from tbmap.belief._kernels import numba_available, sparse_steps
from tbmap.belief.frame import Frame
from tbmap.belief.mass import MassFunction, check_same_frame
from tbmap.belief.transforms import conjunctive_weights, from_conjunctive_weights, superset_sum
from tbmap.errors import TotalConflictError

__all__ = ["cautious", "conjunctive", "dempster", "disjunctive", "normalize"]

Masks = NDArray[np.uint64]
Values = NDArray[np.float64]
Operand = tuple[Masks, Values]

# Above this many elements the dense path (2**n floats a row) is never taken.
_MAX_DENSE_ELEMENTS = 22
# Up to this many elements, equal sets are summed by np.bincount into a dense
# accumulator (no sort); beyond it by np.unique.
_MAX_BINCOUNT_ELEMENTS = 22
# The dense path certifies each non-empty mass to this relative precision, and every
# mass, the conflict included, to the absolute one.
_CERTIFIED_RELATIVE = 1e-6
_CERTIFIED_ABSOLUTE = 1e-10
# Counts of chains stay exact whole numbers in float64 below this.
_EXACT_COUNT = float(2**52)
# Rough costs, in seconds, measured on the development machine: one pair of focal sets
# on the sparse path, one element of one row per pass of the fast Möbius transform.
_SPARSE_PAIR_S = 6e-9
_DENSE_ELEMENT_S = 1.0e-9
_DENSE_OVERHEAD_S = 2e-4
_COMPILED_PAIR_S = 3e-9
_UNIT_ROUNDOFF = 2.0**-53
# Up to this many pairs of focal sets a step runs in plain Python.
_PYTHON_PAIRS = 256


def _aggregate(n: int, sets: NDArray[np.uint64] | NDArray[np.int64], products: Values) -> Operand:
    """Sum the products of equal sets; return sorted unique sets and positive sums."""
    if n <= _MAX_BINCOUNT_ELEMENTS and (1 << n) <= 16 * sets.size:
        summed = np.bincount(sets, weights=products, minlength=1 << n).astype(np.float64)
        nonzero = np.flatnonzero(summed)
        return nonzero.astype(np.uint64), summed[nonzero]
    unique, inverse = np.unique(sets, return_inverse=True)
    sums = np.bincount(inverse.ravel(), weights=products, minlength=unique.size)
    return unique.astype(np.uint64), sums.astype(np.float64)


def _pairwise(n: int, a: Operand, b: Operand, operation: np.ufunc) -> Operand:
    """Combine two sparse assignments: every pair of focal sets, masses multiplied."""
    sets: NDArray[np.uint64] | NDArray[np.int64]
    if n < 63:  # signed masks index np.bincount without a conversion
        sets = operation.outer(a[0].view(np.int64), b[0].view(np.int64)).ravel()
    else:
        sets = operation.outer(a[0], b[0]).ravel()
    products = np.multiply.outer(a[1], b[1]).ravel()
    return _aggregate(n, sets, products)


def _prefer_dense(n: int, current: int, rest_sizes: int, rest_count: int) -> bool:
    """Whether the dense path is cheaper for the current result and the operands left.

    ``rest_sizes`` is the total number of focal sets of the ``rest_count`` operands left.
    """
    if n > _MAX_DENSE_ELEMENTS:
        return False
    # The sparse result grows at most to 2**n sets; assume it stays at its current size.
    sparse = current * rest_sizes * _SPARSE_PAIR_S
    # Forward transforms of masses and indicators, two inverses, one bound transform.
    rows = 2 * (rest_count + 1) + 3
    dense = _DENSE_OVERHEAD_S + rows * max(n, 4) * (1 << n) * _DENSE_ELEMENT_S
    return sparse > dense


def _dense_group(n: int, group: Sequence[Operand]) -> Operand | None:
    """Return the certified dense conjunctive combination of ``group``, or None."""
    size = 1 << n
    forward = np.zeros((2 * len(group), size))
    for row, (masks, values) in enumerate(group):
        index = masks.astype(np.intp)
        forward[2 * row, index] = values
        forward[2 * row + 1, index] = 1.0
    forward = superset_sum(forward)
    products = np.stack([forward[0::2].prod(axis=0), forward[1::2].prod(axis=0)])
    bound = superset_sum(products[0])  # S(A): sum of q(B) over B ⊇ A
    masses, counts = superset_sum(products, inverse=True)
    support = counts > 0.5  # whole numbers: at least one chain of focal sets gives A
    # Rounding: each q(B) is off by at most R (n + 16) u relatively (sums of positives
    # through n passes or a 16-term product, R factors); the inverse adds at most
    # (n + 16) u of each intermediate, all of them at most q(B) for B ⊇ A.
    gamma = (len(group) + 1) * (n + 16 + 1) * _UNIT_ROUNDOFF
    error = gamma * bound
    if np.any(error > _CERTIFIED_ABSOLUTE, where=support) or np.any(
        error[1:] > _CERTIFIED_RELATIVE * masses[1:], where=support[1:]
    ):
        return None
    masses[0] = max(masses[0], 0.0)  # the conflict, certified absolutely
    index = np.flatnonzero(support)
    values = masses[index]
    keep = values > 0.0
    return index[keep].astype(np.uint64), values[keep]


def _dense_product(n: int, operands: Sequence[Operand]) -> Operand | None:
    """Combine ``operands`` densely, in groups whose chain counts stay exact."""
    current = operands[0]
    rest = list(operands[1:])
    while rest:
        group, count = [current], float(len(current[0]))
        while rest and count * len(rest[0][0]) <= _EXACT_COUNT:
            count *= len(rest[0][0])
            group.append(rest.pop(0))
        if len(group) == 1:  # cannot happen below 2**22 sets a row, kept for safety
            return None
        result = _dense_group(n, group)
        if result is None:
            return None
        current = result
    return current


def _pairwise_small(
    current: Mapping[int, float], other: Iterable[tuple[int, float]]
) -> dict[int, float]:
    """The sparse step in plain Python: cheaper than numpy's call overhead for few pairs."""
    out: defaultdict[int, float] = defaultdict(float)
    pairs = list(other)
    for a, va in current.items():
        for b, vb in pairs:
            out[a & b] += va * vb
    return out


def _to_arrays(current: dict[int, float]) -> Operand:
    keys = sorted(current)
    masks = np.fromiter(keys, dtype=np.uint64, count=len(keys))
    values = np.fromiter((current[k] for k in keys), dtype=np.float64, count=len(keys))
    return masks, values


def _intersections(frame: Frame, operands: Sequence[Operand]) -> Operand | dict[int, float]:
    """The conjunctive combination of sparse operands, path chosen by size.

    Returns sorted unique masks and their masses, or a dict when the result is small.
    """
    n = len(frame)
    if numba_available() and n <= 22 and len(operands) > 2:  # for one pair numpy is as fast
        return _intersections_compiled(n, operands)
    current: Operand | None = operands[0]
    small: dict[int, float] | None = None  # the current result, while it is small
    size = len(operands[0][0])
    dense_failed = False
    rest_sizes = sum(len(op[0]) for op in operands[1:])
    for i in range(1, len(operands)):
        step = len(operands[i][0])
        if size * step <= _PYTHON_PAIRS:
            if small is None:
                assert current is not None
                small = dict(zip(current[0].tolist(), current[1].tolist(), strict=True))
            other = zip(operands[i][0].tolist(), operands[i][1].tolist(), strict=True)
            small = _pairwise_small(small, other)
            current, size = None, len(small)
        else:
            if current is None:
                assert small is not None
                current, small = _to_arrays(small), None
            if not dense_failed and _prefer_dense(n, size, rest_sizes, len(operands) - i):
                result = _dense_product(n, [current, *operands[i:]])
                if result is not None:
                    return result
                dense_failed = True
            current = _pairwise(n, current, operands[i], np.bitwise_and)
            size = len(current[0])
        rest_sizes -= step
    if current is None:
        assert small is not None
        return small
    return current


def _intersections_compiled(n: int, operands: Sequence[Operand]) -> Operand:
    """As :func:`_intersections`, the sparse steps in the numba kernel."""
    count = len(operands)
    unlimited = np.full(count, np.iinfo(np.int64).max, dtype=np.int64)
    limits = unlimited.copy()
    if n <= _MAX_DENSE_ELEMENTS:
        # A step whose pairs cost more than its share of the dense path for the rest
        # stops the kernel, and the dense path is tried.
        for i in range(1, count):
            rest = count - i
            dense = (
                _DENSE_OVERHEAD_S + (2 * (rest + 1) + 3) * max(n, 4) * (1 << n) * _DENSE_ELEMENT_S
            )
            limits[i] = int(dense / _COMPILED_PAIR_S / rest)
    steps = sparse_steps(list(operands), n, limits)
    assert steps is not None
    masks, values, done = steps
    if done == count:
        return masks, values
    rest_operands: list[Operand] = [(masks, values), *operands[done:]]
    result = _dense_product(n, rest_operands)
    if result is not None:
        return result
    steps = sparse_steps(rest_operands, n, unlimited[: len(rest_operands)])
    assert steps is not None
    return steps[0], steps[1]


def _build(frame: Frame, result: Operand | dict[int, float], flip: int = 0) -> MassFunction:
    """The mass function of a result of :func:`_intersections`, masks XOR ``flip``."""
    if isinstance(result, dict):
        if flip:
            result = {k ^ flip: v for k, v in result.items()}
        return MassFunction._trusted(frame, {k: result[k] for k in sorted(result) if result[k] > 0})
    masks, values = result
    return MassFunction._from_arrays(frame, masks ^ np.uint64(flip) if flip else masks, values)


def _operands(masses: Sequence[MassFunction]) -> list[Operand]:
    return [(m.masks, m.values) for m in masses]


def conjunctive(*masses: MassFunction) -> MassFunction:
    """Return the TBM (unnormalised) conjunctive combination of one or more assignments.

    m(A) = sum over B1 ∩ ... ∩ BR = A of m1(B1) ... mR(BR) (paper eq. 4). The empty set
    keeps the conflict. The algorithm is chosen by size: sparse pairwise intersection of
    focal sets while that is cheap, else the product of commonality functions through the
    fast Möbius transform (one transform per operand and one inverse for the whole team),
    certified as the module's docstring says.

    Raises
    ------
    FrameMismatchError
        When the assignments are not on one frame.

    References
    ----------
    Smets, P. (1990). The combination of evidence in the transferable belief model.

    Examples
    --------
    >>> from tbmap.belief import Frame
    >>> frame = Frame(["a", "b", "c", "d"])
    >>> m1 = MassFunction(frame, {"a": .4, "b": .2, ("a", "d"): .1, frame.full: .3})
    >>> m2 = MassFunction(frame, {"b": .5, "c": .2, ("a", "c"): .3})
    >>> print(conjunctive(m1, m2).format())
    {}=0.45;{a}=0.15;{b}=0.25;{c}=0.06;{a,c}=0.09
    """
    frame = check_same_frame(masses)
    if len(masses) == 1:
        return masses[0]
    # Small steps straight on the focal dicts: no conversion for the common tiny case.
    small: Mapping[int, float] = masses[0].focal
    i = 1
    # With the compiled kernel, plain Python only for a single small pair.
    python = len(masses) == 2 or not numba_available() or len(frame) > 22
    while python and i < len(masses) and len(small) * len(masses[i]) <= _PYTHON_PAIRS:
        small = _pairwise_small(small, masses[i].focal.items())
        i += 1
    if i == len(masses):
        return _build(frame, dict(small))
    first = _to_arrays(dict(small)) if i > 1 else (masses[0].masks, masses[0].values)
    return _build(frame, _intersections(frame, [first, *_operands(masses[i:])]))


def disjunctive(*masses: MassFunction) -> MassFunction:
    """Return the disjunctive combination: m(A) = sum over B1 ∪ ... ∪ BR = A of the products.

    Computed as the De Morgan dual of :func:`conjunctive` (complement every focal set,
    intersect, complement back), so it shares its choice of algorithm and its numerics.
    Its implicability function is the product of the operands' implicabilities.

    Raises
    ------
    FrameMismatchError
        When the assignments are not on one frame.

    References
    ----------
    Smets, P. (1993). Belief functions: the disjunctive rule of combination and the
    generalized Bayesian theorem. Int. J. Approx. Reasoning 9.

    Examples
    --------
    >>> from tbmap.belief import Frame
    >>> frame = Frame(["C1", "C2"])
    >>> m1 = MassFunction(frame, {"C1": .3, "C2": .7})
    >>> m2 = MassFunction(frame, {"C1": .5, "C2": .4, frame.full: .1})
    >>> print(disjunctive(m1, m2).format())
    {C1}=0.15;{C2}=0.28;{C1,C2}=0.57
    """
    frame = check_same_frame(masses)
    if len(masses) == 1:
        return masses[0]
    full = np.uint64(frame.full)
    operands = [(m.masks ^ full, m.values) for m in masses]
    return _build(frame, _intersections(frame, operands), frame.full)


def normalize(m: MassFunction) -> MassFunction:
    """Return m with the empty set's mass removed and the rest rescaled to sum to 1.

    The divisor is the sum of the non-empty masses (not 1 - m(empty)), so the result is
    exact even when the conflict is 1 - 1e-20.

    Raises
    ------
    TotalConflictError
        When all mass is on the empty set.

    Examples
    --------
    >>> from tbmap.belief import Frame
    >>> frame = Frame(["a", "b"])
    >>> print(normalize(MassFunction(frame, {0: .5, "a": .25, "b": .25})).format())
    {a}=0.5;{b}=0.5
    """
    if m.conflict == 0.0:
        return m
    keep = m.masks != 0
    values = m.values[keep]
    total = math.fsum(values.tolist())
    if total <= 0.0:
        msg = "total conflict: all mass is on the empty set, normalisation is undefined"
        raise TotalConflictError(msg)
    return MassFunction._from_arrays(m.frame, m.masks[keep], values / total)


def dempster(*masses: MassFunction) -> MassFunction:
    """Return Dempster's (normalised) combination: the conjunctive one, then normalised.

    Raises
    ------
    FrameMismatchError
        When the assignments are not on one frame.
    TotalConflictError
        When the conflict is 1: no pair of focal sets intersects.

    References
    ----------
    Shafer, G. (1976). A Mathematical Theory of Evidence. Princeton University Press.

    Examples
    --------
    >>> from tbmap.belief import Frame
    >>> frame = Frame(["M", "C", "T"])
    >>> m1 = MassFunction(frame, {"M": .99, "T": .01})
    >>> m2 = MassFunction(frame, {"C": .99, "T": .01})
    >>> print(dempster(m1, m2).format())
    {T}=1
    """
    combined = conjunctive(*masses)
    try:
        return normalize(combined)
    except TotalConflictError as exc:
        msg = "Dempster's rule is undefined: the assignments are in total conflict (K = 1)"
        raise TotalConflictError(msg) from exc


def cautious(*masses: MassFunction) -> MassFunction:
    """Return Denoeux's cautious conjunctive combination: the minimum of the weights.

    The cautious rule is idempotent (``cautious(m, m) == m``), so it suits sources that
    may share evidence. It combines the conjunctive weight functions by their minimum and
    returns the assignment with that weight function (see
    :func:`~tbmap.belief.transforms.conjunctive_weights`). Dense: 2**n entries.

    Raises
    ------
    FrameMismatchError
        When the assignments are not on one frame.
    InvalidMassError
        When an operand is dogmatic (m(Omega) = 0): its weights are undefined.

    References
    ----------
    Denoeux, T. (2008). Conjunctive and disjunctive combination of belief functions
    induced by nondistinct bodies of evidence. Artificial Intelligence 172, 234-264.

    Examples
    --------
    >>> from tbmap.belief import Frame
    >>> frame = Frame(["a", "b", "c"])
    >>> m1 = MassFunction(frame, {("a", "b"): .3, ("b", "c"): .5, frame.full: .2})
    >>> m2 = MassFunction(frame, {"b": .3, ("b", "c"): .4, frame.full: .3})
    >>> print(cautious(m1, m2).format())
    {b}=0.6;{a,b}=0.12;{b,c}=0.2;{a,b,c}=0.08
    """
    frame = check_same_frame(masses)
    if len(masses) == 1:
        return masses[0]
    weights = np.min(np.stack([conjunctive_weights(m) for m in masses]), axis=0)
    return from_conjunctive_weights(frame, weights)
