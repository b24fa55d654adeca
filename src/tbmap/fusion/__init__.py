"""Fusion across the team: broadcast, flooding and consensus over a lossy radio graph.

Each robot holds one basic belief assignment; :func:`fuse` simulates the messages by which
the team combines them with the TBM conjunctive rule (paper section IV-D, eq. 4), counts
every encoded byte, and measures each robot's error against the centralised combination
round by round. :func:`fuse_two_step` runs the paper's two-step procedure (section IV-E):
the type frame first, then the orientations of the candidate types only.
"""

from __future__ import annotations

from tbmap.fusion.messages import (
    AssignmentMessage,
    ConsensusMessage,
    encode,
    frame_id,
    make_assignment_message,
    read_assignment_message,
    read_consensus_message,
)
from tbmap.fusion.network import (
    check_graph,
    communication_graph,
    complete_graph,
    disk_graph,
    random_geometric_graph,
)
from tbmap.fusion.result import FusionResult
from tbmap.fusion.strategies import MAX_ELEMENTS, STRATEGIES, Strategy, fuse
from tbmap.fusion.twostep import StepTwo, TwoStepResult, evidence_step_two, fuse_two_step

__all__ = [
    "MAX_ELEMENTS",
    "STRATEGIES",
    "AssignmentMessage",
    "ConsensusMessage",
    "FusionResult",
    "StepTwo",
    "Strategy",
    "TwoStepResult",
    "check_graph",
    "communication_graph",
    "complete_graph",
    "disk_graph",
    "encode",
    "evidence_step_two",
    "frame_id",
    "fuse",
    "fuse_two_step",
    "make_assignment_message",
    "random_geometric_graph",
    "read_assignment_message",
    "read_consensus_message",
]
