"""The paper's Fig. 6 corridor run end to end: evidence, fusion over the radio, decision."""

from __future__ import annotations

import networkx as nx
import pytest

from tbmap.belief import MassFunction
from tbmap.evidence import (
    assign,
    assign_step_two,
    candidate_types,
    decide_joint,
    decide_two_step,
    joint_decision,
    two_step_decision,
)
from tbmap.fusion import evidence_step_two, fuse, fuse_two_step

# Paper Fig. 6: what robot 1 and robot 2 see along scenario 1 (SPEC section 10).
FIG6 = [
    ("start to t1, corridor", ["W_W", "W_E"], "O:NS"),
    ("t2, T-junction", ["W_N C_SW", "W_N C_SE"], "T:ESW"),
    ("t2 to t3, corridor", ["W_W", "W_E"], "O:NS"),
    ("after t3, dead-end", ["V_NE", "V_NW"], "D:S"),
]


def _step_two(observations: list[str]):  # type: ignore[no-untyped-def]
    def build(robot: int, combined: MassFunction) -> MassFunction | None:
        candidates = candidate_types(combined)
        return assign_step_two(observations[robot], candidates) if candidates else None

    return build


@pytest.mark.parametrize(
    ("strategy", "loss"), [("broadcast", 0.0), ("flooding", 0.3), ("consensus", 0.0)]
)
@pytest.mark.parametrize(("when", "observations", "expected"), FIG6, ids=[c[0] for c in FIG6])
def test_fig6_two_step_over_the_network_decides_like_the_centralised_team(
    when: str, observations: list[str], expected: str, strategy: str, loss: float
) -> None:
    types = [assign(o, frame="type") for o in observations]
    result = fuse_two_step(
        types,
        evidence_step_two(observations),
        nx.complete_graph(2),
        strategy=strategy,
        loss=loss,
        rng=1,
    )  # type: ignore[arg-type]
    centralised = decide_two_step(observations)
    for robot in range(2):
        decision = two_step_decision(result.first.per_robot[robot], result.per_robot[robot])
        assert decision.oriented_estimate == centralised.oriented_estimate == expected
        assert decision.candidates == centralised.candidates
        assert decision.conflict == pytest.approx(centralised.conflict, abs=1e-9)
    assert result.total_bytes > 0


@pytest.mark.parametrize(("when", "observations", "expected"), FIG6, ids=[c[0] for c in FIG6])
def test_fig6_joint_over_the_network_agrees_and_costs_more_under_consensus(
    when: str, observations: list[str], expected: str
) -> None:
    graph = nx.complete_graph(2)
    oriented = [assign(o, frame="oriented") for o in observations]
    joint = fuse(oriented, graph, strategy="consensus")
    two_step = fuse_two_step(
        [assign(o, frame="type") for o in observations],
        _step_two(observations),
        graph,
        strategy="consensus",
    )
    for robot in range(2):
        assert joint_decision(joint.per_robot[robot]).oriented_estimate == expected
    assert decide_joint(observations).oriented_estimate == expected
    # Dense vectors of 2**15 subsets against 2**5 then 2**|candidates' orientations|.
    assert two_step.total_bytes * 50 < joint.bytes_sent.sum()


def test_a_hand_written_step_two_gives_what_evidence_step_two_gives() -> None:
    observations = ["W_N C_SW", "W_N C_SE", "W_N"]
    types = [assign(o, frame="type") for o in observations]
    graph = nx.path_graph(3)
    mine = fuse_two_step(types, _step_two(observations), graph, strategy="flooding")
    theirs = fuse_two_step(types, evidence_step_two(observations), graph, strategy="flooding")
    assert mine.per_robot == theirs.per_robot
    assert mine.bytes_sent.tolist() == theirs.bytes_sent.tolist()


def test_total_conflict_in_step_one_leaves_step_two_out() -> None:
    # Two robots, two dogmatic and contradictory type assignments: no candidate remains.
    types = [
        MassFunction.categorical(assign("W_N", frame="type").frame, ["L"]),
        MassFunction.categorical(assign("W_N", frame="type").frame, ["X"]),
    ]
    result = fuse_two_step(types, evidence_step_two(["V_NE", "C_SE"]), nx.complete_graph(2))
    assert result.per_robot == (None, None)
    assert result.second == ()
    decision = two_step_decision(result.first.per_robot[0], result.per_robot[0])
    assert decision.oriented_estimate is None
