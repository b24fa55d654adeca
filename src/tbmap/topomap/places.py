"""Places from a sequence of per-step estimates (SPEC section 9).

Consecutive steps with the same estimate form a *run*. Ambiguous steps (estimate
``None``) start no place; a run shorter than ``min_steps`` is too short to be a place;
two runs of the same pattern separated only by ambiguous or too-short runs are one place.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from tbmap.errors import TbmapError

__all__ = ["Place", "find_places", "pattern_type"]


def pattern_type(pattern: str) -> str:
    """Return the type (``L O D T X``) of an oriented pattern name such as ``"T:ESW"``.

    Examples
    --------
    >>> pattern_type("T:ESW"), pattern_type("O")
    ('T', 'O')
    """
    return pattern.split(":", 1)[0]


@dataclass(frozen=True, slots=True)
class Place:
    """A place: a pattern held over a span of steps, where the team stood meanwhile.

    Attributes
    ----------
    pattern : str
        The oriented pattern (``"T:ESW"``), or a type (``"T"``) for type-level maps.
    x_m, y_m : float
        Mean position of the steps that estimated this pattern, world frame, metres.
    start_s, end_s : float
        Time of the place's first and last step, seconds.
    first_step, last_step : int
        Indices of the place's first and last step in the input sequence.
    steps : int
        How many steps estimated this pattern within the span.
    """

    pattern: str
    x_m: float
    y_m: float
    start_s: float
    end_s: float
    first_step: int
    last_step: int
    steps: int

    @property
    def type(self) -> str:
        """The pattern's type: ``L O D T X``."""
        return pattern_type(self.pattern)

    @property
    def orientation(self) -> str:
        """The open sides of an oriented pattern (``"ESW"``), empty for a bare type."""
        _, _, sides = self.pattern.partition(":")
        return sides


def find_places(
    estimates: Sequence[str | None],
    *,
    times_s: ArrayLike,
    positions_m: ArrayLike,
    min_steps: int = 2,
) -> tuple[Place, ...]:
    """Return the places that a sequence of per-step estimates makes.

    Parameters
    ----------
    estimates : sequence of str or None, length T
        Each step's estimate; ``None`` is an ambiguous step.
    times_s : array_like, shape (T,)
        Each step's time, seconds, non-decreasing.
    positions_m : array_like, shape (T, 2)
        Each step's position (the formation's centroid), world frame, metres.
    min_steps : int
        Fewest consecutive equal estimates that make a place (default 2).

    Returns
    -------
    tuple of Place
        In time order; consecutive places have different patterns.

    Examples
    --------
    >>> est = ["O:NS", "O:NS", None, "T:ESW", "O:NS", "O:NS", "T:ESW", "T:ESW"]
    >>> places = find_places(est, times_s=range(8), positions_m=[[0, i] for i in range(8)])
    >>> [(p.pattern, p.first_step, p.last_step, p.steps) for p in places]
    [('O:NS', 0, 5, 4), ('T:ESW', 6, 7, 2)]
    """
    times = np.asarray(times_s, dtype=np.float64)
    positions = np.asarray(positions_m, dtype=np.float64)
    count = len(estimates)
    if times.shape != (count,) or positions.shape != (count, 2):
        msg = (
            f"find_places needs times_s of shape ({count},) and positions_m of shape "
            f"({count}, 2), got {times.shape} and {positions.shape}"
        )
        raise TbmapError(msg)
    if min_steps < 1:
        msg = f"min_steps must be at least 1, got {min_steps}"
        raise TbmapError(msg)
    runs: list[tuple[str, int, int]] = []  # (pattern, first, last) of runs long enough
    start = 0
    for i in range(1, count + 1):
        if i == count or estimates[i] != estimates[start]:
            pattern = estimates[start]
            if pattern is not None and i - start >= min_steps:
                if runs and runs[-1][0] == pattern:
                    runs[-1] = (pattern, runs[-1][1], i - 1)
                else:
                    runs.append((pattern, start, i - 1))
            start = i
    places = []
    for pattern, first, last in runs:
        members = [k for k in range(first, last + 1) if estimates[k] == pattern]
        x, y = positions[members].mean(axis=0)
        places.append(
            Place(
                pattern=pattern,
                x_m=float(x),
                y_m=float(y),
                start_s=float(times[first]),
                end_s=float(times[last]),
                first_step=first,
                last_step=last,
                steps=len(members),
            )
        )
    return tuple(places)


def distance_m(a: Place, b: Place) -> float:
    """Return the distance between two places' positions, metres."""
    return math.hypot(a.x_m - b.x_m, a.y_m - b.y_m)
