"""Fusion results do not depend on the order messages arrive in, nor on robot labels."""

from __future__ import annotations

import networkx as nx
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tbmap.belief import Frame, MassFunction, conjunctive
from tbmap.fusion import fuse

FRAME = Frame(["L", "O", "D", "T", "X"])


@st.composite
def assignments(draw: st.DrawFn, count: int) -> list[MassFunction]:
    result = []
    for _ in range(count):
        masks = draw(st.lists(st.integers(1, FRAME.full), min_size=1, max_size=4, unique=True))
        weights = draw(st.lists(st.floats(0.05, 1.0), min_size=len(masks), max_size=len(masks)))
        total = sum(weights)
        result.append(
            MassFunction(FRAME, {k: w / total for k, w in zip(masks, weights, strict=True)})
        )
    return result


@st.composite
def teams(draw: st.DrawFn) -> tuple[nx.Graph, list[MassFunction]]:
    count = draw(st.integers(2, 8))
    tree = nx.random_labeled_tree(count, seed=draw(st.integers(0, 2**16)))
    extra = draw(
        st.lists(st.tuples(st.integers(0, count - 1), st.integers(0, count - 1)), max_size=6)
    )
    tree.add_edges_from((u, v) for u, v in extra if u != v)
    return tree, draw(assignments(count))


@given(teams(), st.integers(0, 2**32 - 1), st.integers(0, 2**32 - 1))
def test_flooding_does_not_depend_on_the_order_of_arrival(
    team: tuple[nx.Graph, list[MassFunction]], seed_a: int, seed_b: int
) -> None:
    graph, masses = team
    # The seed shuffles the order in which each round's messages are taken in.
    a = fuse(masses, graph, strategy="flooding", rng=seed_a)
    b = fuse(masses, graph, strategy="flooding", rng=seed_b)
    assert a.per_robot == b.per_robot
    assert a.bytes_sent.tolist() == b.bytes_sent.tolist()
    for m in a.per_robot:
        assert m.max_abs_difference(conjunctive(*masses)) <= 1e-12


@given(teams(), st.sampled_from(["broadcast", "flooding", "consensus"]), st.randoms())
def test_relabelling_the_robots_permutes_the_results(
    team: tuple[nx.Graph, list[MassFunction]], strategy: str, random: object
) -> None:
    graph, masses = team
    count = len(masses)
    order = list(range(count))
    random.shuffle(order)  # type: ignore[attr-defined]
    # Robot i becomes robot order[i]: same links, same assignment, new id and new turn.
    relabelled = nx.relabel_nodes(graph, dict(enumerate(order)))
    moved = [masses[0]] * count
    for i, k in enumerate(order):
        moved[k] = masses[i]
    a = fuse(masses, graph, strategy=strategy, tol=1e-11)  # type: ignore[arg-type]
    b = fuse(moved, relabelled, strategy=strategy, tol=1e-11)  # type: ignore[arg-type]
    for i, k in enumerate(order):
        assert a.per_robot[i].max_abs_difference(b.per_robot[k]) <= 1e-9
        assert {order[j] for j in a.heard[i]} == set(b.heard[k])
    assert np.isclose(a.bytes_sent.sum(), b.bytes_sent.sum(), rtol=0.05)


@given(teams(), st.floats(0.05, 0.6), st.integers(0, 2**32 - 1), st.integers(0, 2**32 - 1))
def test_lossy_flooding_ends_where_lossless_flooding_does(
    team: tuple[nx.Graph, list[MassFunction]], loss: float, seed_a: int, seed_b: int
) -> None:
    graph, masses = team
    # Which copies are lost, and in which order the rest arrive, changes the rounds and
    # the bytes, never the result once everything got through.
    a = fuse(masses, graph, strategy="flooding", loss=loss, rng=seed_a)
    b = fuse(masses, graph, strategy="flooding", loss=loss, rng=seed_b)
    assert a.all_heard
    assert b.all_heard
    assert a.per_robot == b.per_robot == fuse(masses, graph, strategy="flooding").per_robot


@settings(max_examples=30)
@given(
    teams(),
    st.floats(0.05, 0.7),
    st.integers(0, 2**32 - 1),
    st.sampled_from(["known", "estimated"]),
)
def test_lossy_consensus_still_reaches_the_team_combination(
    team: tuple[nx.Graph, list[MassFunction]], loss: float, seed: int, team_size: str
) -> None:
    graph, masses = team
    result = fuse(
        masses, graph, strategy="consensus", loss=loss, rng=seed, tol=1e-9, team_size=team_size
    )  # type: ignore[arg-type]
    expected = conjunctive(*masses)
    assert result.max_error <= 1e-9  # the stopping rule, on the robots' dense masses
    # Each robot's MassFunction is rebuilt from its dense masses (round-off negatives
    # clamped, renormalised), which may move a mass by up to about the tolerance again.
    for m in result.per_robot:
        assert m.max_abs_difference(expected) <= 2e-9
