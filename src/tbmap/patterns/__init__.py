"""Environmental patterns: atomic elements, relational features, the pattern library."""

from __future__ import annotations

from tbmap.patterns.elements import (
    ATOMIC_LABELS,
    CONCAVE_LABELS,
    CONVEX_LABELS,
    QUADRANTS,
    SIDES,
    WALL_LABELS,
    AtomicElement,
)

__all__ = [
    "ATOMIC_LABELS",
    "CONCAVE_LABELS",
    "CONVEX_LABELS",
    "QUADRANTS",
    "SIDES",
    "WALL_LABELS",
    "AtomicElement",
]
