"""Relational features: single atomic labels and pairs of them, in either frame.

A relational feature is a string (SPEC section 4 and 5, paper section IV-A):

- oriented frame: an atomic label (``"W_E"``) or a pair of distinct labels joined by ``+``
  in :data:`~tbmap.patterns.ATOMIC_LABELS` order (``"W_E+W_W"``);
- type frame: a label without its side (``"W"``, ``"V"``, ``"C"``) or a pair of kinds with
  their rotation-free relation (``"C+C:adjacent"``, ``"W+C:away"``). Two sides or two
  quadrants are ``adjacent`` or ``opposite``; a side and a quadrant are ``touching`` (the
  side bounds the quadrant) or ``away``. Kinds are ordered ``W``, ``V``, ``C``.

Two opposite walls form a pair only when they are at least ``min_width_m`` apart; walls
without a position (labels given as plain strings) satisfy every relation.
"""

from __future__ import annotations

from collections.abc import Iterable
from itertools import combinations
from typing import Literal

from tbmap.errors import PatternError
from tbmap.patterns.elements import ATOMIC_LABELS, SIDES, AtomicElement

__all__ = [
    "DEFAULT_MIN_WIDTH_M",
    "FRAMES",
    "KINDS",
    "FrameName",
    "check_frame_name",
    "feature_sort_key",
    "pair_feature",
    "relational_features",
]

FrameName = Literal["oriented", "type"]
"""The two frames of discernment: 15 oriented patterns, or the 5 pattern types."""

FRAMES: tuple[FrameName, ...] = ("oriented", "type")

KINDS = ("W", "V", "C")
"""Kinds of atomic element: wall, convex corner, concave corner (type-frame labels)."""

DEFAULT_MIN_WIDTH_M = 0.6
"""Two opposite walls closer than this (metres) form no pair (SPEC section 4)."""

_LABEL_ORDER = {label: i for i, label in enumerate(ATOMIC_LABELS)}
_KIND_ORDER = {kind: i for i, kind in enumerate(KINDS)}


def check_frame_name(frame: str) -> FrameName:
    """Return ``frame`` if it names a frame (``"oriented"`` or ``"type"``); raise otherwise."""
    if frame == "oriented":
        return "oriented"
    if frame == "type":
        return "type"
    msg = f"frame must be 'oriented' or 'type', got {frame!r}"
    raise PatternError(msg)


def _relation(a: str, b: str) -> str:
    """Rotation-free relation of two directions (sides like ``N``, quadrants like ``NE``)."""
    if len(a) == 1 and len(b) == 1:
        gap = abs(SIDES.index(a) - SIDES.index(b))
        return "opposite" if gap == 2 else "adjacent"
    if len(a) == 2 and len(b) == 2:
        return "adjacent" if set(a) & set(b) else "opposite"
    side, quadrant = (a, b) if len(a) == 1 else (b, a)
    return "touching" if side in quadrant else "away"


def pair_feature(a: str, b: str, *, frame: FrameName = "oriented") -> str:
    """Return the pair feature of two distinct atomic labels in ``frame``.

    Examples
    --------
    >>> pair_feature("W_W", "W_E")
    'W_E+W_W'
    >>> pair_feature("C_SE", "W_N", frame="type")
    'W+C:away'
    >>> pair_feature("V_NW", "C_SE", frame="type")
    'V+C:opposite'
    """
    for label in (a, b):
        if label not in _LABEL_ORDER:
            msg = f"unknown atomic label {label!r}; known: {', '.join(ATOMIC_LABELS)}"
            raise PatternError(msg)
    if a == b:
        msg = f"a pair feature needs two distinct labels, got {a!r} twice"
        raise PatternError(msg)
    first, second = sorted((a, b), key=_LABEL_ORDER.__getitem__)
    if check_frame_name(frame) == "oriented":
        return f"{first}+{second}"
    return f"{first[0]}+{second[0]}:{_relation(first[2:], second[2:])}"


def _element(item: AtomicElement | str) -> AtomicElement:
    if isinstance(item, AtomicElement):
        return item
    if isinstance(item, str):
        return AtomicElement(item)
    msg = f"an observed element is an AtomicElement or a label string, got {item!r}"
    raise PatternError(msg)


def _opposite_walls(a: AtomicElement, b: AtomicElement) -> bool:
    return a.kind == "W" and b.kind == "W" and _relation(a.direction, b.direction) == "opposite"


def _far_enough(a: AtomicElement, b: AtomicElement, min_width_m: float) -> bool:
    """Whether two elements may form a pair: opposite walls need ``min_width_m``."""
    if not _opposite_walls(a, b) or a.position_m is None or b.position_m is None:
        return True
    axis = 0 if a.direction in ("E", "W") else 1  # E/W walls are apart along x
    return abs(a.position_m[axis] - b.position_m[axis]) >= min_width_m


def _meaningless(element: AtomicElement, others: list[AtomicElement], width: float) -> bool:
    """A wall too close to an opposite wall, and far enough from none (paper Fig. 8)."""
    opposite = [o for o in others if _opposite_walls(element, o)]
    return any(not _far_enough(element, o, width) for o in opposite) and not any(
        _far_enough(element, o, width) for o in opposite
    )


def relational_features(
    elements: Iterable[AtomicElement | str],
    *,
    frame: FrameName = "oriented",
    min_width_m: float = DEFAULT_MIN_WIDTH_M,
) -> frozenset[str]:
    """Return the relational features of observed atomic elements in ``frame``.

    Every label is a feature; every pair of distinct labels is one too when the geometric
    relations hold for at least one pair of elements carrying them. The only geometric
    relation checked is the corridor width: two opposite walls form a pair only when
    their distance across (along x for ``W_E``/``W_W``, y for ``W_N``/``W_S``, from
    ``position_m``) is at least ``min_width_m``. A wall that is closer than that to an
    opposite wall and far enough from none is a meaningless detection (two "parallel
    segments which do not respect the minimum distance", paper section V, Fig. 8) and
    gives no feature at all. An element without a position, or a plain label string,
    satisfies every relation. Repeated labels count once.

    Parameters
    ----------
    elements : iterable of AtomicElement or str
        What a robot detected, labels in the compass frame.
    frame : {"oriented", "type"}
        Oriented features keep the sides; type features keep only kinds and relations.
    min_width_m : float
        Minimum distance between two opposite walls for them to form a pair, metres.

    Raises
    ------
    PatternError
        On an unknown label, an unknown frame or a negative ``min_width_m``.

    Examples
    --------
    >>> sorted(relational_features(["W_W", "W_E"]))
    ['W_E', 'W_E+W_W', 'W_W']
    >>> sorted(relational_features(["C_SE", "C_SW"], frame="type"))
    ['C', 'C+C:adjacent']
    >>> narrow = [AtomicElement("W_E", (0.2, 0.0)), AtomicElement("W_W", (-0.2, 0.0))]
    >>> sorted(relational_features(narrow))
    []
    """
    frame = check_frame_name(frame)
    width = float(min_width_m)
    if not width >= 0.0:
        msg = f"min_width_m must be >= 0, got {min_width_m!r}"
        raise PatternError(msg)
    given = [_element(item) for item in elements]
    observed = [
        e for i, e in enumerate(given) if not _meaningless(e, given[:i] + given[i + 1 :], width)
    ]
    features: set[str] = set()
    for element in observed:
        features.add(element.label if frame == "oriented" else element.kind)
    for a, b in combinations(observed, 2):
        if a.label != b.label and _far_enough(a, b, width):
            features.add(pair_feature(a.label, b.label, frame=frame))
    return frozenset(features)


def feature_sort_key(feature: str) -> tuple[int, int, int, str]:
    """Sort features: single labels before pairs, then in label (or kind) order."""
    head, _, rest = feature.partition("+")
    order = _LABEL_ORDER if "_" in head else _KIND_ORDER
    first = order.get(head, len(order))
    if not rest:
        return (0, first, 0, "")
    second_name, _, relation = rest.partition(":")
    return (1, first, order.get(second_name, len(order)), relation)
