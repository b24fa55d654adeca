"""Evidence: one robot's features to a basic belief assignment, and the team's decision.

:func:`assign` is the paper's eq. 2 and 3 with SPEC section 6's strict compatibility;
:func:`decide`, :func:`candidate_types`, :func:`assign_step_two` and the two halves
:func:`joint_decision` and :func:`two_step_decision` let a caller combine assignments its
own way (fusion over a network) and decide after; :func:`decide_joint` and
:func:`decide_two_step` do all of it for a list of observations.
"""

from __future__ import annotations

from tbmap.evidence.assignment import (
    DEFAULT_ETA,
    DEFAULT_ZETA,
    DEFAULT_ZETA_MAX,
    DEFAULT_ZETA_MIN,
    HasElements,
    Observation,
    Quality,
    assign,
    assign_features,
    assign_step_two,
    coarsen_to_types,
    observation_features,
    observed_elements,
    zeta_from_quality,
)
from tbmap.evidence.decision import (
    TIE_TOLERANCE,
    Estimate,
    TeamDecision,
    candidate_types,
    decide,
    decide_joint,
    decide_two_step,
    joint_decision,
    orientation_conflict,
    two_step_decision,
)

__all__ = [
    "DEFAULT_ETA",
    "DEFAULT_ZETA",
    "DEFAULT_ZETA_MAX",
    "DEFAULT_ZETA_MIN",
    "TIE_TOLERANCE",
    "Estimate",
    "HasElements",
    "Observation",
    "Quality",
    "TeamDecision",
    "assign",
    "assign_features",
    "assign_step_two",
    "candidate_types",
    "coarsen_to_types",
    "decide",
    "decide_joint",
    "decide_two_step",
    "joint_decision",
    "observation_features",
    "observed_elements",
    "orientation_conflict",
    "two_step_decision",
    "zeta_from_quality",
]
