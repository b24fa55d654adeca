"""Decision in the TBM: the pignistic transformation and its arg-max."""

from __future__ import annotations

import math

import numpy as np

from tbmap.belief.mass import MassFunction
from tbmap.errors import TotalConflictError

__all__ = ["pignistic"]


def pignistic(m: MassFunction) -> dict[str, float]:
    """Return the pignistic probability BetP over the frame's elements.

    BetP(w) = sum over A containing w of m(A) / |A|, divided by the total non-empty mass.
    The division is by the sum of the non-empty masses, not by 1 - m(empty), so it stays
    exact when the conflict approaches 1 (large teams).

    Raises
    ------
    TotalConflictError
        When all mass is on the empty set.

    References
    ----------
    Smets, P. (2005). Decision making in the TBM: the necessity of the pignistic
    transformation. Int. J. Approx. Reasoning 38.

    Examples
    --------
    >>> from tbmap.belief import Frame
    >>> frame = Frame(["a", "b", "c", "d"])
    >>> m = MassFunction(frame, {"a": .4, "b": .2, ("a", "d"): .1, frame.full: .3})
    >>> {k: round(v, 6) for k, v in pignistic(m).items()}
    {'a': 0.525, 'b': 0.275, 'c': 0.075, 'd': 0.125}
    """
    frame = m.frame
    keep = m.masks != 0
    masks, values = m.masks[keep], m.values[keep]
    total = math.fsum(values.tolist())
    if total <= 0.0:
        msg = "the pignistic probability is undefined: all mass is on the empty set"
        raise TotalConflictError(msg)
    bits = ((masks[:, None] >> np.arange(len(frame), dtype=np.uint64)) & np.uint64(1)).astype(
        np.float64
    )
    share = values / bits.sum(axis=1)
    betp = (share @ bits) / total
    return dict(zip(frame.elements, betp.tolist(), strict=True))
