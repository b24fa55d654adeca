"""The belief core: frames, mass functions, combination rules, transforms and decision.

Subsets are integer bitmasks over a :class:`Frame` of up to 64 elements; a
:class:`MassFunction` stores its focal sets sparsely. This stage imports no other.
"""

from __future__ import annotations

from tbmap.belief.combination import conjunctive
from tbmap.belief.decision import pignistic
from tbmap.belief.frame import Frame, Subset
from tbmap.belief.mass import MassFunction
from tbmap.belief.transforms import (
    belief,
    commonality,
    from_commonality,
    from_implicability,
    implicability,
    plausibility,
    subset_sum,
    superset_sum,
)

__all__ = [
    "Frame",
    "MassFunction",
    "Subset",
    "belief",
    "commonality",
    "conjunctive",
    "from_commonality",
    "from_implicability",
    "implicability",
    "pignistic",
    "plausibility",
    "subset_sum",
    "superset_sum",
]
