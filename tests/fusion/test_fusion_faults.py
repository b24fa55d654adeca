"""Lossy links, split teams, and foreign or malformed messages."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from fusion_helpers import TYPES, graph_of, random_assignments

from tbmap.belief import Frame, MassFunction, conjunctive
from tbmap.fusion import (
    AssignmentMessage,
    ConsensusMessage,
    encode,
    frame_id,
    fuse,
    make_assignment_message,
)
from tbmap.fusion.messages import Assignment


@pytest.mark.parametrize("loss", [0.1, 0.5])
def test_flooding_is_exact_once_every_message_got_through(loss: float) -> None:
    graph = graph_of("random", 20, seed=1)
    masses = random_assignments(20, rng=2)
    expected = conjunctive(*masses)
    lossless = fuse(masses, graph, strategy="flooding")
    result = fuse(masses, graph, strategy="flooding", loss=loss, rng=3)
    assert result.all_heard
    for m in result.per_robot:
        assert m.max_abs_difference(expected) <= 1e-12
    assert result.rounds > nx.diameter(graph)  # retries take rounds ...
    assert result.bytes_sent.sum() > lossless.bytes_sent.sum()  # ... and bytes


def test_broadcast_retries_until_every_neighbour_has_it() -> None:
    masses = random_assignments(10, rng=4)
    result = fuse(masses, nx.complete_graph(10), strategy="broadcast", loss=0.4, rng=5)
    assert result.all_heard
    for m in result.per_robot:
        assert m.max_abs_difference(conjunctive(*masses)) <= 1e-12


def test_a_short_budget_under_loss_says_who_was_not_heard() -> None:
    masses = random_assignments(10, rng=6)
    result = fuse(masses, nx.path_graph(10), strategy="flooding", loss=0.5, rounds=5, rng=7)
    assert not result.all_heard
    for i, heard in enumerate(result.heard):
        assert result.per_robot[i] == conjunctive(*(masses[k] for k in sorted(heard)))


def test_losses_are_seeded() -> None:
    masses = random_assignments(12, rng=8)
    graph = graph_of("random", 12, seed=9)
    a = fuse(masses, graph, strategy="flooding", loss=0.3, rng=10)
    b = fuse(masses, graph, strategy="flooding", loss=0.3, rng=10)
    c = fuse(masses, graph, strategy="flooding", loss=0.3, rng=11)
    assert a.bytes_sent.tolist() == b.bytes_sent.tolist()
    assert a.rounds == b.rounds
    assert (a.bytes_sent.tolist(), a.rounds) != (c.bytes_sent.tolist(), c.rounds)


@pytest.mark.parametrize("team_size", ["known", "estimated"])
@pytest.mark.parametrize("loss", [0.2, 0.5])
def test_consensus_under_loss_stays_within_tolerance(loss: float, team_size: str) -> None:
    graph = graph_of("random", 15, seed=12)
    masses = random_assignments(15, rng=13)
    expected = conjunctive(*masses)
    result = fuse(
        masses, graph, strategy="consensus", loss=loss, rng=14, tol=1e-9, team_size=team_size
    )  # type: ignore[arg-type]
    assert result.max_error <= 1e-9
    for m in result.per_robot:
        assert m.max_abs_difference(expected) <= 1e-9
    lossless = fuse(masses, graph, strategy="consensus", tol=1e-9, team_size=team_size)  # type: ignore[arg-type]
    # On lossy links a message also carries the sender's flow to each neighbour.
    assert result.bytes_by_round[1] > 2 * lossless.bytes_by_round[1]


def _split_team() -> tuple[nx.Graph, list[MassFunction]]:
    graph = nx.union(nx.path_graph(4), nx.cycle_graph(range(4, 9)))
    graph.add_node(9)  # a robot out of everyone's range
    return graph, random_assignments(10, rng=15)


@pytest.mark.parametrize(
    ("strategy", "team_size"),
    [("flooding", "known"), ("consensus", "known"), ("consensus", "estimated")],
)
def test_a_disconnected_team_combines_per_component(strategy: str, team_size: str) -> None:
    graph, masses = _split_team()
    result = fuse(masses, graph, strategy=strategy, team_size=team_size, tol=1e-10)  # type: ignore[arg-type]
    assert not result.all_heard
    for members in ([0, 1, 2, 3], [4, 5, 6, 7, 8], [9]):
        expected = conjunctive(*(masses[i] for i in members))
        for i in members:
            assert result.heard[i] == set(members)
            assert result.per_robot[i].max_abs_difference(expected) <= 1e-9
    # The team's combination is out of reach: the error against it stays large.
    assert result.max_error > 1e-3


def _injections(count: int) -> list[tuple[int, int, bytes]]:
    good = frame_id(TYPES)
    vacuous = [(TYPES.full, 1.0)]
    return [
        (
            1,
            1,
            encode(
                make_assignment_message(
                    0, 1, Frame(list("abcde")), {0: MassFunction.vacuous(Frame(list("abcde")))}
                )
            ),
        ),
        (1, 2, encode(AssignmentMessage(1, 1, good, b"", [Assignment(1, [(1, 0.3), (2, 0.3)])]))),
        (2, 0, encode(AssignmentMessage(count + 3, 2, good, b"", [Assignment(0, vacuous)]))),
        (2, 0, encode(AssignmentMessage(1, 2, good, b"", [Assignment(count + 1, vacuous)]))),
        (
            1,
            3,
            encode(AssignmentMessage(0, 1, good, b"", [Assignment(0, vacuous)])),
        ),  # 0 is no neighbour of 3
        (3, 1, b"\x00\xff garbage"),
        (3, 1, encode(ConsensusMessage(0, 3, good, 1, 0, b"", b"", [], b""))),
    ]


@pytest.mark.parametrize("strategy", ["broadcast", "flooding"])
def test_foreign_and_malformed_messages_are_rejected_and_counted(strategy: str) -> None:
    masses = random_assignments(5, rng=16)
    graph = nx.path_graph(5)
    clean = fuse(masses, graph, strategy=strategy)  # type: ignore[arg-type]
    result = fuse(masses, graph, strategy=strategy, injected=_injections(5))  # type: ignore[arg-type]
    assert result.rejected.tolist() == [2, 3, 1, 1, 0]
    assert result.per_robot == clean.per_robot  # nothing of them was combined
    assert result.heard == clean.heard


def test_consensus_rejects_injected_messages_and_ignores_them() -> None:
    masses = random_assignments(5, rng=17)
    graph = nx.path_graph(5)
    size = 1 << len(TYPES)
    forged = ConsensusMessage(
        1, 2, frame_id(TYPES), 2, 0, np.zeros(size).tobytes(), bytes(4), [], b""
    )
    injected = [
        *_injections(5),
        (2, 0, encode(forged)),  # a second message from neighbour 1 in round 2
    ]
    clean = fuse(masses, graph, strategy="consensus")
    result = fuse(masses, graph, strategy="consensus", injected=injected)
    assert result.rejected.tolist() == [3, 3, 1, 1, 0]
    np.testing.assert_array_equal(result.error_by_round, clean.error_by_round)


def test_replayed_and_early_messages_are_harmless_in_flooding() -> None:
    masses = random_assignments(6, rng=18)
    graph = nx.path_graph(6)
    # Robot 1 "relays" robot 5's true assignment to robot 0 in round 1, far too early,
    # and robot 0's own assignment comes back to it again and again.
    replays = [(1, 0, encode(make_assignment_message(1, 1, TYPES, {5: masses[5], 0: masses[0]})))]
    replays += [
        (r, 0, encode(make_assignment_message(1, r, TYPES, {0: masses[0]}))) for r in (1, 2, 3)
    ]
    result = fuse(masses, graph, strategy="flooding", injected=replays)
    assert result.rejected.sum() == 0
    for m in result.per_robot:
        assert m.max_abs_difference(conjunctive(*masses)) <= 1e-12
    assert 5 in result.heard[0]
