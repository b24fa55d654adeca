"""The two-step procedure's messages (type frame, then the candidates' orientations)."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from fusion_helpers import TYPES

from tbmap.belief import Frame, MassFunction, conjunctive, pignistic
from tbmap.errors import NetworkError
from tbmap.fusion import fuse, fuse_two_step

# Walls of the corridor and T-junction orientations (SPEC section 5).
WALLS = {
    "O:NS": {"W", "E"},
    "O:EW": {"N", "S"},
    "T:NES": {"W"},
    "T:ESW": {"N"},
    "T:NSW": {"E"},
    "T:NEW": {"S"},
}
ORIENTED = Frame(list(WALLS))


def _type_assignment() -> MassFunction:
    return MassFunction(TYPES, {("O", "T"): 0.9, TYPES.full: 0.1})


def _step_two(sides: list[str]):  # type: ignore[no-untyped-def]
    """Robot i saw the wall on ``sides[i]``: its assignment on the candidates' orientations."""

    def build(robot: int, combined: MassFunction) -> MassFunction:
        best = max(combined.focal, key=lambda k: combined.focal[k] if k else -1.0)
        types = set(combined.frame.names(best))
        frame = Frame([name for name in WALLS if name.split(":")[0] in types])
        fits = [name for name in frame if sides[robot] in WALLS[name]]
        return MassFunction(frame, {tuple(fits): 0.9, frame.full: 0.1})

    return build


def test_the_corridor_is_told_from_the_t_junction_by_orientation() -> None:
    # Paper, Fig. 6 before t1: each robot sees one wall (west, east); the type frame
    # leaves {O, T}; the orientations conflict for every T, so the corridor wins.
    result = fuse_two_step([_type_assignment()] * 2, _step_two(["W", "E"]), nx.complete_graph(2))
    combined_types = result.first.per_robot[0]
    assert combined_types[("O", "T")] == pytest.approx(0.99)
    assert result.per_robot[0].frame == ORIENTED
    betp = pignistic(result.per_robot[0])
    assert max(betp, key=betp.__getitem__) == "O:NS"
    assert result.per_robot[0] == result.per_robot[1]
    assert (
        result.bytes_sent.tolist()
        == (result.first.bytes_sent + result.second[0].bytes_sent).tolist()
    )


def test_two_step_consensus_sends_far_fewer_bytes_than_the_joint_frame() -> None:
    count = 4
    graph = nx.star_graph(count - 1)
    sides = ["W", "E"] * (count // 2)
    two_step = fuse_two_step(
        [_type_assignment()] * count, _step_two(sides), graph, strategy="consensus"
    )
    joint_frame = Frame(
        [
            *("O:NS", "O:EW", "D:N", "D:E", "D:S", "D:W", "L:NE", "L:ES"),
            *("L:SW", "L:NW", "T:NES", "T:ESW", "T:NSW", "T:NEW", "X:NESW"),
        ]
    )
    joint = [
        MassFunction(
            joint_frame,
            {("O:NS", "T:NES") if s == "W" else ("O:NS", "T:NSW"): 0.9, joint_frame.full: 0.1},
        )
        for s in sides
    ]
    direct = fuse(joint, graph, strategy="consensus")
    assert two_step.total_bytes * 100 < direct.bytes_sent.sum()
    # Both decide the corridor.
    for m in (two_step.per_robot[0], direct.per_robot[0]):
        betp = pignistic(m)
        assert max(betp, key=betp.__getitem__) == "O:NS"


def test_step_two_is_exactly_the_fusion_of_the_step_two_assignments() -> None:
    build = _step_two(["W", "E", "W"])
    result = fuse_two_step([_type_assignment()] * 3, build, nx.path_graph(3), strategy="flooding")
    own = [build(i, result.first.per_robot[i]) for i in range(3)]
    for m in result.per_robot:
        assert m.max_abs_difference(conjunctive(*own)) <= 1e-12
    assert result.rounds == result.first.rounds + result.second[0].rounds


def test_robots_on_different_candidates_fuse_step_two_apart() -> None:
    # Two teams out of range of each other: one sees walls, the other a dead-end's corner.
    graph = nx.union(nx.complete_graph(2), nx.complete_graph(range(2, 4)))
    corner = MassFunction(TYPES, {("L", "D"): 0.9, TYPES.full: 0.1})

    def build(robot: int, combined: MassFunction) -> MassFunction:
        best = max((k for k in combined.focal if k), key=combined.focal.__getitem__)
        frame = Frame([f"{t}:?" for t in combined.frame.names(best)])
        return MassFunction.vacuous(frame)

    result = fuse_two_step([_type_assignment()] * 2 + [corner] * 2, build, graph)
    assert result.groups == ((0, 1), (2, 3))
    assert result.per_robot[0].frame.elements == ("O:?", "T:?")
    assert result.per_robot[3].frame.elements == ("L:?", "D:?")
    assert np.all(result.bytes_sent > result.first.bytes_sent)


def test_step_two_must_return_a_mass_function_or_none() -> None:
    with pytest.raises(NetworkError, match="step_two"):
        fuse_two_step([_type_assignment()] * 2, lambda i, m: "O:NS", nx.complete_graph(2))  # type: ignore[arg-type,return-value]


def test_a_robot_without_candidates_sits_step_two_out() -> None:
    build = _step_two(["W", "E", "W"])
    result = fuse_two_step(
        [_type_assignment()] * 3,
        lambda i, m: None if i == 1 else build(i, m),
        nx.complete_graph(3),
    )
    assert result.per_robot[1] is None
    assert result.groups == ((0, 2),)
    assert result.bytes_sent[1] == result.first.bytes_sent[1]
    assert result.per_robot[0] == result.per_robot[2]
