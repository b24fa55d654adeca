"""Environmental patterns: atomic elements, relational features, the pattern library.

The oriented frame holds the 15 oriented patterns of SPEC section 1, the type frame the
five types ``L O D T X``. Each pattern's atomic labels follow from its open sides (SPEC
section 5), its feature set F from its labels; property (1) of the paper holds in both
frames (:meth:`PatternLibrary.validate`).
"""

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
from tbmap.patterns.features import (
    DEFAULT_MIN_WIDTH_M,
    FRAMES,
    KINDS,
    FrameName,
    check_frame_name,
    feature_sort_key,
    pair_feature,
    relational_features,
)
from tbmap.patterns.library import (
    ORIENTED_TYPE_ORDER,
    PATTERN_TYPES,
    Pattern,
    PatternLibrary,
    default_library,
    labels_from_open_sides,
    load_library,
    oriented_frame,
    oriented_to_type,
    parse_library,
    type_frame,
    type_from_open_sides,
)

__all__ = [
    "ATOMIC_LABELS",
    "CONCAVE_LABELS",
    "CONVEX_LABELS",
    "DEFAULT_MIN_WIDTH_M",
    "FRAMES",
    "KINDS",
    "ORIENTED_TYPE_ORDER",
    "PATTERN_TYPES",
    "QUADRANTS",
    "SIDES",
    "WALL_LABELS",
    "AtomicElement",
    "FrameName",
    "Pattern",
    "PatternLibrary",
    "check_frame_name",
    "default_library",
    "feature_sort_key",
    "labels_from_open_sides",
    "load_library",
    "oriented_frame",
    "oriented_to_type",
    "pair_feature",
    "parse_library",
    "relational_features",
    "type_frame",
    "type_from_open_sides",
]
