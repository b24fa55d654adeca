"""Combination rules: the TBM conjunctive rule (paper eq. 4) and its relatives.

References
----------
Smets, P. (1990). The combination of evidence in the transferable belief model.
IEEE Trans. PAMI 12(5). Smets, P. and Kennes, R. (1994). The transferable belief model.
Artificial Intelligence 66.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tbmap.belief.mass import MassFunction, check_same_frame
from tbmap.belief.transforms import superset_sum

__all__ = ["conjunctive"]

# Above this many elements the dense path (2**n floats) is never taken.
_MAX_DENSE_ELEMENTS = 24


def _pairwise(
    a_masks: NDArray[np.uint64],
    a_values: NDArray[np.float64],
    b_masks: NDArray[np.uint64],
    b_values: NDArray[np.float64],
    operation: np.ufunc,
) -> tuple[NDArray[np.uint64], NDArray[np.float64]]:
    """Combine two sparse assignments: every pair of focal sets, masses multiplied."""
    sets = operation.outer(a_masks, b_masks).ravel()
    products = np.multiply.outer(a_values, b_values).ravel()
    unique, inverse = np.unique(sets, return_inverse=True)
    summed = np.bincount(inverse.ravel(), weights=products, minlength=unique.size)
    return unique.astype(np.uint64), summed.astype(np.float64)


def _dense_cost(n: int, count: int) -> int:
    """Rough cost of the dense path for ``count`` assignments on ``n`` elements."""
    return (count + 1) * n * (1 << n)


def conjunctive(*masses: MassFunction) -> MassFunction:
    """Return the TBM (unnormalised) conjunctive combination of one or more assignments.

    m(A) = sum over B1 ∩ ... ∩ BR = A of m1(B1) ... mR(BR) (paper eq. 4). The empty set
    keeps the conflict. The algorithm is chosen by size: sparse pairwise intersection of
    focal sets while that is cheap, else the product of commonality functions through the
    fast Möbius transform (one transform per operand and one inverse for the whole team).

    Raises
    ------
    FrameMismatchError
        When the assignments are not on one frame.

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
    n = len(frame)
    if n <= _MAX_DENSE_ELEMENTS and _sparse_cost(masses) > _dense_cost(n, len(masses)):
        return _conjunctive_dense(masses)
    masks, values = masses[0].masks, masses[0].values
    for m in masses[1:]:
        masks, values = _pairwise(masks, values, m.masks, m.values, np.bitwise_and)
    return MassFunction._from_arrays(frame, masks, values)


def _sparse_cost(masses: tuple[MassFunction, ...]) -> int:
    # The sparse path's intermediate result can grow to min(k1 * k2 * ..., 2**n) sets.
    full = 1 << len(masses[0].frame)
    current, cost = len(masses[0]), 0
    for m in masses[1:]:
        pairs = current * len(m)
        cost += pairs * max(1, pairs.bit_length())  # np.unique sorts
        current = min(pairs, full)
    return cost


def _conjunctive_dense(masses: tuple[MassFunction, ...]) -> MassFunction:
    frame = masses[0].frame
    dense = np.zeros((len(masses), 1 << len(frame)))
    for row, m in enumerate(masses):
        dense[row, m.masks.astype(np.int64)] = m.values
    q = superset_sum(dense).prod(axis=0)
    result = superset_sum(q, inverse=True)
    np.maximum(result, 0.0, out=result)  # round-off of the inverse transform
    nonzero = np.flatnonzero(result)
    return MassFunction._from_arrays(frame, nonzero.astype(np.uint64), result[nonzero])
