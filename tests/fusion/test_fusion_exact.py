"""Broadcast on a complete graph and flooding after diameter rounds are exact."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from fusion_helpers import TYPES, graph_of, random_assignments

from tbmap.belief import Frame, MassFunction, conjunctive
from tbmap.errors import FrameMismatchError, NetworkError
from tbmap.fusion import fuse

ORIENTED = Frame(
    [
        *("O:NS", "O:EW", "D:N", "D:E", "D:S", "D:W", "L:NE", "L:ES"),
        *("L:SW", "L:NW", "T:NES", "T:ESW", "T:NSW", "T:NEW", "X:NESW"),
    ]
)

CASES = [
    ("complete", 2),
    ("complete", 17),
    ("complete", 50),
    ("ring", 3),
    ("ring", 20),
    ("ring", 50),
    ("line", 2),
    ("line", 20),
    ("line", 50),
    ("random", 10),
    ("random", 30),
    ("random", 50),
]


def _assert_all_equal(result_masses: tuple[MassFunction, ...], expected: MassFunction) -> None:
    for m in result_masses:
        assert m.max_abs_difference(expected) <= 1e-12


@pytest.mark.parametrize("count", [2, 9, 50])
def test_broadcast_on_a_complete_graph_equals_the_centralised_combination(count: int) -> None:
    masses = random_assignments(count, rng=count)
    result = fuse(masses, nx.complete_graph(count), strategy="broadcast")
    _assert_all_equal(result.per_robot, conjunctive(*masses))
    assert result.rounds == 1
    assert result.all_heard
    assert result.error_by_round[1].max() <= 1e-12
    assert np.all(result.messages_sent == 1)


@pytest.mark.parametrize(("kind", "count"), CASES)
def test_flooding_is_exact_after_diameter_rounds(kind: str, count: int) -> None:
    graph = graph_of(kind, count, seed=count)
    masses = random_assignments(count, rng=count + 1)
    expected = conjunctive(*masses)
    diameter = nx.diameter(graph)
    result = fuse(masses, graph, strategy="flooding", rounds=diameter)
    _assert_all_equal(result.per_robot, expected)
    assert result.all_heard
    assert result.error_by_round[diameter].max() <= 1e-12
    if diameter > 1:  # not before: some robot still misses someone
        early = fuse(masses, graph, strategy="flooding", rounds=diameter - 1)
        assert not early.all_heard


def test_flooding_relays_each_assignment_once_per_robot() -> None:
    masses = random_assignments(12, rng=3)
    result = fuse(masses, nx.path_graph(12), strategy="flooding")
    # Every robot relays all 12 assignments exactly once, in as many messages as rounds
    # in which it had something new.
    assert result.rounds == 12  # diameter 11, then the ends pass on what they got last
    assert result.error_by_round[11].max() <= 1e-12
    assert result.bytes_by_round.sum() == result.bytes_sent.sum()


def test_flooding_on_the_oriented_frame_is_exact() -> None:
    masses = random_assignments(20, ORIENTED, rng=4, focal=6)
    graph = graph_of("random", 20, seed=5)
    result = fuse(masses, graph, strategy="flooding")
    _assert_all_equal(result.per_robot, conjunctive(*masses))


def test_broadcast_beyond_one_hop_hears_only_neighbours() -> None:
    masses = random_assignments(5, rng=6)
    result = fuse(masses, nx.path_graph(5), strategy="broadcast")
    assert result.heard[0] == {0, 1}
    assert result.heard[2] == {1, 2, 3}
    assert result.per_robot[2] == conjunctive(*masses[1:4])
    assert not result.all_heard


def test_a_single_robot_keeps_its_own_assignment() -> None:
    (m,) = random_assignments(1)
    for strategy in ("broadcast", "flooding", "consensus"):
        result = fuse([m], nx.empty_graph(1), strategy=strategy)  # type: ignore[arg-type]
        assert result.per_robot[0].isclose(m)
        assert result.rounds == 0
        assert result.bytes_sent.tolist() == [0]


def test_bad_arguments_are_clear_errors() -> None:
    masses = random_assignments(3)
    graph = nx.path_graph(3)
    with pytest.raises(NetworkError, match="strategy"):
        fuse(masses, graph, strategy="gossip")  # type: ignore[arg-type]
    with pytest.raises(NetworkError, match="loss"):
        fuse(masses, graph, loss=1.0)
    with pytest.raises(NetworkError, match="rounds"):
        fuse(masses, graph, rounds=-1)
    with pytest.raises(NetworkError, match="tol"):
        fuse(masses, graph, tol=float("nan"))
    with pytest.raises(NetworkError, match="team_size"):
        fuse(masses, graph, team_size="guessed")  # type: ignore[arg-type]
    with pytest.raises(NetworkError, match="nodes"):
        fuse(masses, nx.path_graph(4))
    with pytest.raises(FrameMismatchError):
        fuse([*masses[:2], MassFunction.vacuous(ORIENTED)], graph)
    big = Frame([f"e{i}" for i in range(21)])
    with pytest.raises(NetworkError, match="at most 20"):
        fuse([MassFunction.vacuous(big)] * 2, nx.complete_graph(2))
    with pytest.raises(TypeError, match="sequence"):
        fuse(masses[0], graph)  # type: ignore[arg-type]
    assert TYPES.full == 31


def test_a_result_is_immutable_and_reports_rounds_and_bytes_to_a_tolerance() -> None:
    masses = random_assignments(6, rng=7)
    result = fuse(masses, nx.path_graph(6), strategy="flooding")
    with pytest.raises(AttributeError):
        result.rounds = 0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        result.bytes_sent[0] = 0
    with pytest.raises(ValueError, match="read-only"):
        result.error_by_round[0, 0] = 0.0
    assert result.rounds_to(1e-12) == 5
    assert result.bytes_to(1e-12) == result.bytes_by_round[:6].sum()
    assert result.rounds_to(-1.0) is None
    assert result.bytes_to(-1.0) is None
    assert result.bytes_by_round[0] == 0


def test_untracked_fusion_gives_the_same_combinations_without_errors() -> None:
    assignments = random_assignments(6, TYPES, rng=5)
    graph = nx.cycle_graph(6)
    for strategy in ("broadcast", "flooding"):
        tracked = fuse(assignments, graph, strategy=strategy)
        bare = fuse(assignments, graph, strategy=strategy, track_error=False)
        assert bare.rounds == tracked.rounds
        assert np.array_equal(bare.bytes_sent, tracked.bytes_sent)
        assert all(a == b for a, b in zip(bare.per_robot, tracked.per_robot, strict=True))
        assert np.isnan(bare.error_by_round).all()
        assert bare.error_by_round.shape == tracked.error_by_round.shape
