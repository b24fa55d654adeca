"""Operations on one assignment: discounting and conditioning."""

from __future__ import annotations

import numpy as np

from tbmap.belief.combination import conjunctive, normalize
from tbmap.belief.frame import Subset
from tbmap.belief.mass import MassFunction
from tbmap.errors import InvalidMassError

__all__ = ["condition", "discount"]


def discount(m: MassFunction, rate: float) -> MassFunction:
    """Return m discounted by ``rate``: every mass times (1 - rate), ``rate`` added to Omega.

    A source trusted with reliability 1 - rate (the paper's zeta trick). ``rate = 0``
    returns m, ``rate = 1`` the vacuous assignment. The conflict is discounted like any
    other mass.

    Parameters
    ----------
    m : MassFunction
    rate : float
        The discount rate, in [0, 1].

    Raises
    ------
    InvalidMassError
        When ``rate`` is not a number in [0, 1].

    References
    ----------
    Shafer, G. (1976), ch. 11; Mercier, D., Denoeux, T. and Masson, M.-H. (2006).
    Refined sensor tuning in the belief function framework using contextual discounting.
    IPMU.

    Examples
    --------
    >>> from tbmap.belief import Frame
    >>> frame = Frame(["a", "r", "x"])
    >>> print(discount(MassFunction(frame, {"a": .5, "r": .5}), 0.4).format())
    {a}=0.3;{r}=0.3;{a,r,x}=0.4
    """
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not 0.0 <= rate <= 1.0:
        msg = f"rate must be a number in [0, 1], got {rate!r}"
        raise InvalidMassError(msg)
    if rate == 0.0:
        return m
    full = m.frame.full
    focal = {mask: (1.0 - rate) * value for mask, value in m.focal.items()}
    focal[full] = focal.get(full, 0.0) + rate
    masks = np.fromiter(focal, dtype=np.uint64, count=len(focal))
    values = np.fromiter(focal.values(), dtype=np.float64, count=len(focal))
    return MassFunction._from_arrays(m.frame, masks, values)


def condition(m: MassFunction, subset: Subset, *, normalized: bool = False) -> MassFunction:
    """Return m conditioned on ``subset``: every focal set intersected with it.

    The TBM's unnormalised conditioning m[A](B) = sum over C ∩ A = B of m(C): the
    conjunctive combination with the categorical assignment on A. The mass of the focal
    sets that miss A goes to the empty set, unless ``normalized`` asks for Dempster's
    conditioning (normalised by the sum of the non-empty masses).

    Raises
    ------
    InvalidMassError
        When ``subset`` is not a subset of the frame.
    TotalConflictError
        When ``normalized`` and no focal set meets ``subset``.

    References
    ----------
    Smets, P. and Kennes, R. (1994). The transferable belief model. Artificial
    Intelligence 66 (section 3.3, Dempster's rule of conditioning).

    Examples
    --------
    >>> from tbmap.belief import Frame
    >>> frame = Frame(["a", "b", "c"])
    >>> m = MassFunction(frame, {"a": .5, ("b", "c"): .3, frame.full: .2})
    >>> print(condition(m, ["b"]).format())
    {}=0.5;{b}=0.5
    >>> print(condition(m, ["a", "b"], normalized=True).format())
    {a}=0.5;{b}=0.3;{a,b}=0.2
    """
    try:
        mask = m.frame.mask(subset)
    except ValueError as exc:
        msg = f"cannot condition on {subset!r}: {exc}"
        raise InvalidMassError(msg) from exc
    result = conjunctive(m, MassFunction.categorical(m.frame, mask))
    return normalize(result) if normalized else result
