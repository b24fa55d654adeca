"""Belief-function transforms on dense vectors by the fast Möbius transform.

A dense vector on a frame of n elements has length 2**n and is indexed by subset mask.
Each transform costs O(n 2**n) additions: one pass over the vector per element.

References
----------
Kennes, R. (1992). Computational aspects of the Möbius transformation of graphs.
IEEE Trans. SMC 22(2). Smets, P. (2002). The application of the matrix calculus to belief
functions. Int. J. Approx. Reasoning 31.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tbmap.belief._kernels import transform_rows
from tbmap.belief.frame import Frame
from tbmap.belief.mass import MassFunction
from tbmap.errors import InvalidMassError

__all__ = [
    "belief",
    "commonality",
    "conjunctive_weights",
    "from_commonality",
    "from_conjunctive_weights",
    "from_implicability",
    "implicability",
    "plausibility",
    "subset_sum",
    "superset_sum",
]


def _dense(vector: ArrayLike, name: str) -> tuple[NDArray[np.float64], int]:
    v = np.array(vector, dtype=np.float64, copy=True, order="C")
    size = v.shape[-1] if v.ndim else 0
    n = size.bit_length() - 1
    if v.ndim not in (1, 2) or size < 2 or size != 1 << n:
        msg = f"{name} must have a last axis of length 2**n, got shape {v.shape}"
        raise InvalidMassError(msg)
    return v, n


def superset_sum(
    vector: ArrayLike, *, inverse: bool = False, backend: str = "auto"
) -> NDArray[np.float64]:
    """Return f(A) = sum of vector[B] over all B that contain A (or its Möbius inverse).

    Parameters
    ----------
    vector : array_like, shape (2**n,) or (R, 2**n)
        Values indexed by subset mask; a 2-D input transforms each row. Not modified.
    inverse : bool
        Return the inverse transform (alternating sums) instead.
    backend : {"auto", "numpy", "numba"}
        ``"auto"`` uses the optional numba kernel for long vectors when it is installed.

    Returns
    -------
    ndarray, float64, the shape of ``vector``

    Examples
    --------
    >>> superset_sum([0.0, 0.5, 0.2, 0.3]).tolist()
    [1.0, 0.8, 0.5, 0.3]
    >>> (superset_sum([1.0, 0.8, 0.5, 0.3], inverse=True).round(12) + 0.0).tolist()
    [0.0, 0.5, 0.2, 0.3]
    """
    v, n = _dense(vector, "vector")
    transform_rows(v.reshape(-1, v.shape[-1]), n, superset=True, inverse=inverse, backend=backend)
    return v


def subset_sum(
    vector: ArrayLike, *, inverse: bool = False, backend: str = "auto"
) -> NDArray[np.float64]:
    """Return f(A) = sum of vector[B] over all B contained in A (or its Möbius inverse).

    Parameters and returns as :func:`superset_sum`.

    Examples
    --------
    >>> subset_sum([0.0, 0.5, 0.2, 0.3]).tolist()
    [0.0, 0.5, 0.2, 1.0]
    """
    v, n = _dense(vector, "vector")
    transform_rows(v.reshape(-1, v.shape[-1]), n, superset=False, inverse=inverse, backend=backend)
    return v


def commonality(m: MassFunction) -> NDArray[np.float64]:
    """Return the commonality function q(A) = sum of m(B) over B containing A.

    The conjunctive rule multiplies commonalities: q1∩2 = q1 * q2 (Smets 1990).

    Examples
    --------
    >>> frame = Frame(["a", "b"])
    >>> commonality(MassFunction(frame, {1: 0.5, 3: 0.5})).tolist()
    [1.0, 1.0, 0.5, 0.5]
    """
    return superset_sum(m.to_dense())


def implicability(m: MassFunction) -> NDArray[np.float64]:
    """Return the implicability b(A) = sum of m(B) over B inside A, the empty set included.

    The disjunctive rule multiplies implicabilities: b1∪2 = b1 * b2.
    """
    return subset_sum(m.to_dense())


def belief(m: MassFunction) -> NDArray[np.float64]:
    """Return the belief function bel(A) = b(A) - m(empty), with bel(empty) = 0."""
    b = implicability(m)
    result: NDArray[np.float64] = b - b[0]
    return result


def plausibility(m: MassFunction) -> NDArray[np.float64]:
    """Return the plausibility pl(A) = sum of m(B) over B meeting A, so pl(empty) = 0."""
    b = implicability(m)
    full = b.shape[0] - 1
    result: NDArray[np.float64] = b[full] - b[full ^ np.arange(b.shape[0])]
    return result


def from_commonality(frame: Frame, q: ArrayLike) -> MassFunction:
    """Return the mass function whose commonality function is ``q``.

    Round-off of the inverse transform is cleaned: tiny negative masses (above
    -1e-12 relative to the largest) are taken as zero. Anything larger is an error.
    """
    return _clean(frame, superset_sum(q, inverse=True), "commonality")


def from_implicability(frame: Frame, b: ArrayLike) -> MassFunction:
    """Return the mass function whose implicability function is ``b``."""
    return _clean(frame, subset_sum(b, inverse=True), "implicability")


def _clean(frame: Frame, masses: NDArray[np.float64], source: str) -> MassFunction:
    if masses.shape != (1 << len(frame),):
        msg = f"a {source} vector on {len(frame)} elements has length {1 << len(frame)}"
        raise InvalidMassError(msg)
    scale = float(np.max(np.abs(masses))) if masses.size else 0.0
    if np.any(masses < -1e-12 * max(scale, 1.0)):
        msg = f"the {source} vector is not that of a mass function (negative masses)"
        raise InvalidMassError(msg)
    masses = np.where(masses < 0.0, 0.0, masses)
    total = float(masses.sum())
    if abs(total - 1.0) > 1e-9:
        msg = f"the {source} vector gives masses summing to {total!r}, not 1"
        raise InvalidMassError(msg)
    return MassFunction._from_arrays(
        frame, np.arange(masses.shape[0], dtype=np.uint64), masses / total
    )


def conjunctive_weights(m: MassFunction) -> NDArray[np.float64]:
    """Return the conjunctive weight function w of a non-dogmatic assignment.

    w(A) = product over B ⊇ A of q(B) ** ((-1) ** (|B| - |A| + 1)) for A ≠ Omega, so that
    m is the conjunctive combination of the simple assignments {A: 1 - w(A), Omega: w(A)}
    (a weight above 1 is a "negative" simple assignment). Computed in log space:
    ln w = -(Möbius inverse of ln q).

    Returns
    -------
    ndarray, shape (2**n,), float64
        Indexed by mask; the entry of Omega, which has no weight, is set to 1.

    Raises
    ------
    InvalidMassError
        When m(Omega) = 0 (m is dogmatic): some q(B) is 0 and the weights are undefined.

    References
    ----------
    Smets, P. (1995). The canonical decomposition of a weighted belief. IJCAI.
    Denoeux, T. (2008). Artificial Intelligence 172, 234-264.

    Examples
    --------
    >>> frame = Frame(["a", "b"])
    >>> conjunctive_weights(MassFunction(frame, {"a": 0.6, frame.full: 0.4})).tolist()
    [1.0, 0.4, 1.0, 1.0]
    """
    if m[m.frame.full] <= 0.0:
        msg = "the conjunctive weights are defined only when m(Omega) > 0 (non-dogmatic m)"
        raise InvalidMassError(msg)
    log_w = -superset_sum(np.log(commonality(m)), inverse=True)
    log_w[m.frame.full] = 0.0
    return np.exp(log_w)


def from_conjunctive_weights(frame: Frame, weights: ArrayLike) -> MassFunction:
    """Return the assignment whose conjunctive weight function is ``weights``.

    m = ∩ over A ≠ Omega of {A: 1 - w(A), Omega: w(A)}; its commonality is
    q(C) = product of w(B) over B ≠ Omega with C ⊄ B. The entry of Omega is ignored.
    Round-off of the logarithms is cleaned: masses below 1e-12 of the largest are zero.

    Examples
    --------
    >>> frame = Frame(["a", "b"])
    >>> print(from_conjunctive_weights(frame, [1.0, 0.4, 1.0, 1.0]).format())
    {a}=0.6;{a,b}=0.4
    """
    w = np.array(weights, dtype=np.float64)
    if w.shape != (1 << len(frame),) or not np.all(np.isfinite(w)) or np.any(w <= 0.0):
        msg = f"weights must be {1 << len(frame)} finite positive numbers indexed by mask"
        raise InvalidMassError(msg)
    log_w = np.log(w)
    log_w[frame.full] = 0.0
    q = np.exp(log_w.sum() - superset_sum(log_w))
    masses = superset_sum(q, inverse=True)
    scale = float(np.abs(masses).max())
    if np.any(masses < -1e-9 * scale):
        msg = "the weights do not give a mass function (negative masses)"
        raise InvalidMassError(msg)
    masses = np.where(masses < 1e-12 * scale, 0.0, masses)  # round-off of exp and log
    masses /= masses.sum()
    index = np.flatnonzero(masses)
    return MassFunction._from_arrays(frame, index.astype(np.uint64), masses[index])
