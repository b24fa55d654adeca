"""Atomic elements: the walls and corners a robot detects, labelled by side or quadrant.

Labels (SPEC section 4): a wall by the side its normal points to from the robot
(``W_N W_E W_S W_W``); a convex corner by the quadrant of v1 + v2 (``V_NE V_SE V_SW V_NW``);
a concave corner by the quadrant of -(v1 + v2) (``C_NE C_SE C_SW C_NW``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tbmap.errors import PatternError

__all__ = [
    "ATOMIC_LABELS",
    "CONCAVE_LABELS",
    "CONVEX_LABELS",
    "QUADRANTS",
    "SIDES",
    "WALL_LABELS",
    "AtomicElement",
]

SIDES = ("N", "E", "S", "W")
"""The four sides, clockwise from north."""

QUADRANTS = ("NE", "SE", "SW", "NW")
"""The four quadrants, clockwise from north-east (SPEC writes ``NE ES SW WN`` this way)."""

WALL_LABELS = tuple(f"W_{side}" for side in SIDES)
CONVEX_LABELS = tuple(f"V_{quadrant}" for quadrant in QUADRANTS)
CONCAVE_LABELS = tuple(f"C_{quadrant}" for quadrant in QUADRANTS)
ATOMIC_LABELS = WALL_LABELS + CONVEX_LABELS + CONCAVE_LABELS
"""All twelve oriented atomic labels."""

_KNOWN = frozenset(ATOMIC_LABELS)


@dataclass(frozen=True, slots=True)
class AtomicElement:
    """One detected wall or corner with its label and, when known, its geometry.

    Parameters
    ----------
    label : str
        One of :data:`ATOMIC_LABELS`.
    position_m : tuple of float, optional
        Compass frame, metres, relative to the robot. For a wall, the foot of the
        perpendicular from the robot to the wall's line; for a corner, its vertex.
        ``None`` (a label given as plain text) satisfies every geometric relation.
    length_m : float, optional
        For a wall, its segment's length; for a corner, the shorter leg's.

    Examples
    --------
    >>> AtomicElement("W_E", position_m=(0.7, 0.0)).kind
    'W'
    """

    label: str
    position_m: tuple[float, float] | None = None
    length_m: float | None = None

    def __post_init__(self) -> None:
        if self.label not in _KNOWN:
            msg = f"unknown atomic label {self.label!r}; known: {', '.join(ATOMIC_LABELS)}"
            raise PatternError(msg)
        if self.position_m is not None:
            x, y = (float(v) for v in self.position_m)
            if not (math.isfinite(x) and math.isfinite(y)):
                msg = f"position_m of {self.label} must be finite, got {self.position_m!r}"
                raise PatternError(msg)
            object.__setattr__(self, "position_m", (x, y))
        if self.length_m is not None:
            length = float(self.length_m)
            if not math.isfinite(length) or length < 0.0:
                msg = f"length_m of {self.label} must be finite and >= 0, got {length!r}"
                raise PatternError(msg)
            object.__setattr__(self, "length_m", length)

    @property
    def kind(self) -> str:
        """``W`` (wall), ``V`` (convex corner) or ``C`` (concave corner)."""
        return self.label[0]

    @property
    def direction(self) -> str:
        """The side (walls) or quadrant (corners) of the label."""
        return self.label[2:]
