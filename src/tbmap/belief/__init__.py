"""The belief core: frames, mass functions, combination rules, transforms and decision.

Subsets are integer bitmasks over a :class:`Frame` of up to 64 elements; a
:class:`MassFunction` stores its focal sets sparsely. This stage imports no other.
"""

from __future__ import annotations

from tbmap.belief.combination import cautious, conjunctive, dempster, disjunctive, normalize
from tbmap.belief.decision import pignistic
from tbmap.belief.frame import Frame, Subset
from tbmap.belief.mass import MassFunction
from tbmap.belief.operations import condition, discount
from tbmap.belief.refinement import coarsen, refine
from tbmap.belief.transforms import (
    belief,
    commonality,
    conjunctive_weights,
    from_commonality,
    from_conjunctive_weights,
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
    "cautious",
    "coarsen",
    "commonality",
    "condition",
    "conjunctive",
    "conjunctive_weights",
    "dempster",
    "discount",
    "disjunctive",
    "from_commonality",
    "from_conjunctive_weights",
    "from_implicability",
    "implicability",
    "normalize",
    "pignistic",
    "plausibility",
    "refine",
    "subset_sum",
    "superset_sum",
]
