"""Moving assignments between frames: coarsening and vacuous refinement.

A *refining* maps every element of a fine frame to one element of a coarse frame (the
15 oriented patterns to the 5 pattern types, say); every coarse element is the image of
at least one fine element. Both functions take that map, fine element -> coarse element.

References
----------
Shafer, G. (1976). A Mathematical Theory of Evidence, ch. 6. Smets, P. (1993). Belief
functions: the disjunctive rule of combination and the generalized Bayesian theorem
(vacuous extension and refinement).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from tbmap.belief.frame import Frame
from tbmap.belief.mass import MassFunction
from tbmap.errors import FrameMismatchError, InvalidFrameError

__all__ = ["coarsen", "refine"]


def _coarse_bits(fine: Frame, coarse: Frame, mapping: Mapping[str, str]) -> list[int]:
    """Return, for each fine element in order, the bit of its coarse image."""
    if not isinstance(mapping, Mapping):
        msg = "mapping must be a mapping from fine element names to coarse element names"
        raise InvalidFrameError(msg)
    missing = [name for name in fine if name not in mapping]
    extra = [name for name in mapping if name not in fine]
    if missing or extra:
        msg = f"mapping must cover the fine frame exactly: missing {missing}, unknown {extra}"
        raise InvalidFrameError(msg)
    bits = []
    for name in fine:
        target = mapping[name]
        if not isinstance(target, str) or target not in coarse:
            msg = f"mapping sends {name!r} to {target!r}, not an element of {list(coarse)}"
            raise InvalidFrameError(msg)
        bits.append(1 << coarse.index(target))
    unused = [name for i, name in enumerate(coarse) if not any(b >> i & 1 for b in bits)]
    if unused:
        msg = f"mapping leaves coarse elements without fine elements: {unused}"
        raise InvalidFrameError(msg)
    return bits


def _image(masks: np.ndarray, bits: list[int]) -> np.ndarray:
    """Return, for each mask, the OR of bits[i] over its set bits i."""
    image = np.zeros_like(masks)
    one = np.uint64(1)
    for i, bit in enumerate(bits):
        image |= ((masks >> np.uint64(i)) & one) * np.uint64(bit)
    return image


def coarsen(m: MassFunction, coarse_frame: Frame, mapping: Mapping[str, str]) -> MassFunction:
    """Return m carried to the coarse frame: each focal set to the set of its images.

    Parameters
    ----------
    m : MassFunction
        On the fine frame.
    coarse_frame : Frame
    mapping : mapping of str to str
        Fine element -> coarse element, for every fine element; onto the coarse frame.

    Raises
    ------
    InvalidFrameError
        When ``mapping`` is not a map of the fine frame onto ``coarse_frame``.

    Examples
    --------
    >>> fine = Frame(["L:NE", "L:SW", "O:NS"])
    >>> coarse = Frame(["L", "O"])
    >>> mapping = {"L:NE": "L", "L:SW": "L", "O:NS": "O"}
    >>> m = MassFunction(fine, {"L:NE": .5, ("L:SW", "O:NS"): .3, fine.full: .2})
    >>> print(coarsen(m, coarse, mapping).format())
    {L}=0.5;{L,O}=0.5
    """
    bits = _coarse_bits(m.frame, coarse_frame, mapping)
    image = _image(m.masks, bits)
    unique, inverse = np.unique(image, return_inverse=True)
    summed = np.bincount(inverse.ravel(), weights=m.values, minlength=unique.size).astype(
        np.float64
    )
    return MassFunction._from_arrays(coarse_frame, unique.astype(np.uint64), summed)


def refine(m: MassFunction, fine_frame: Frame, mapping: Mapping[str, str]) -> MassFunction:
    """Return the vacuous refinement of m: each coarse element to all its fine elements.

    Each focal set A of m becomes the set of fine elements whose image is in A, with the
    same mass: the least committed assignment on the fine frame whose coarsening is m,
    so ``coarsen(refine(m, fine, mapping), m.frame, mapping) == m``.

    Parameters
    ----------
    m : MassFunction
        On the coarse frame.
    fine_frame : Frame
    mapping : mapping of str to str
        Fine element -> coarse element, as for :func:`coarsen`.

    Raises
    ------
    InvalidFrameError
        When ``mapping`` is not a map of ``fine_frame`` onto m's frame.

    Examples
    --------
    >>> fine = Frame(["L:NE", "L:SW", "O:NS"])
    >>> coarse = Frame(["L", "O"])
    >>> mapping = {"L:NE": "L", "L:SW": "L", "O:NS": "O"}
    >>> print(refine(MassFunction(coarse, {"L": .7, coarse.full: .3}), fine, mapping).format())
    {L:NE,L:SW}=0.7;{L:NE,L:SW,O:NS}=0.3
    """
    if not isinstance(fine_frame, Frame):
        msg = f"fine_frame must be a Frame, got {type(fine_frame).__name__}"
        raise FrameMismatchError(msg)
    bits = _coarse_bits(fine_frame, m.frame, mapping)
    # The fine elements of each coarse element, as masks.
    members = [0] * len(m.frame)
    for i, bit in enumerate(bits):
        members[bit.bit_length() - 1] |= 1 << i
    masks = _image(m.masks, members)
    return MassFunction._from_arrays(fine_frame, masks, m.values.copy())
