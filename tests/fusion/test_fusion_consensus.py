"""Consensus on log-commonalities converges to the centralised combination."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from fusion_helpers import TYPES, graph_of, random_assignments

from tbmap.belief import MassFunction, conjunctive
from tbmap.fusion import fuse
from tbmap.fusion._dense import log_commonalities

CASES = [("complete", 2), ("complete", 50), ("ring", 5), ("ring", 20), ("line", 2),
         ("line", 15), ("random", 10), ("random", 50)]  # fmt: skip


def _round_bound(graph: nx.Graph, masses: list[MassFunction], tol: float) -> int:
    """Rounds after which the Metropolis iteration is provably within ``tol``.

    The average's error shrinks by the second largest eigenvalue modulus (slem) of the
    weights each round; a robot's log-commonality error is N times it, its commonality
    error at most that, and a mass sums 2**n commonalities.
    """
    count = len(masses)
    degree = np.array([d for _, d in sorted(graph.degree)])
    weights = np.zeros((count, count))
    for i, j in graph.edges():
        weights[i, j] = weights[j, i] = 1.0 / (1 + max(degree[i], degree[j]))
    weights[np.diag_indices(count)] = 1.0 - weights.sum(axis=1)
    moduli = np.sort(np.abs(np.linalg.eigvalsh(weights)))
    slem = moduli[-2] if count > 1 else 0.0
    logs, _ = log_commonalities(masses)
    spread = float(np.linalg.norm(logs - logs.mean(axis=0), axis=0).max())
    scale = (1 << len(masses[0].frame)) * count * spread
    if slem <= 1e-12 or scale <= tol:
        return nx.diameter(graph)
    return max(nx.diameter(graph), math.ceil(math.log(tol / scale) / math.log(slem)))


@pytest.mark.parametrize("dogmatic", [False, True], ids=["zeta>0", "dogmatic"])
@pytest.mark.parametrize(("kind", "count"), CASES)
def test_consensus_converges_to_the_centralised_combination(
    kind: str, count: int, dogmatic: bool
) -> None:
    graph = graph_of(kind, count, seed=count)
    masses = random_assignments(count, rng=count + 2, dogmatic=dogmatic)
    expected = conjunctive(*masses)
    result = fuse(masses, graph, strategy="consensus", tol=1e-9)
    measured = result.rounds_to(1e-9)
    assert measured is not None
    assert measured == result.rounds
    assert measured <= _round_bound(graph, masses, 1e-9)
    for m in result.per_robot:
        assert m.max_abs_difference(expected) <= 1e-9
    assert result.error_by_round[0].max() > 1e-3  # there was something to agree on


def test_consensus_is_one_round_on_a_complete_graph() -> None:
    masses = random_assignments(8, rng=1)
    result = fuse(masses, nx.complete_graph(8), strategy="consensus", tol=1e-12)
    assert result.rounds == 1
    assert result.max_error <= 1e-12


def test_zero_commonalities_are_exact_not_approximated() -> None:
    # {L} and {O} alone: every non-empty set has commonality 0 in the combination.
    robots = [MassFunction.categorical(TYPES, ["L"]), MassFunction.categorical(TYPES, ["O"])]
    robots += [MassFunction.vacuous(TYPES)] * 6
    result = fuse(robots, nx.path_graph(8), strategy="consensus", tol=1e-12)
    for m in result.per_robot:
        assert m.conflict == pytest.approx(1.0, abs=1e-12)
    # A robot at the far end learns of the zeros only once the flags reached it.
    assert result.rounds >= 7


def test_estimated_team_size_converges_too() -> None:
    graph = graph_of("random", 25, seed=3)
    masses = random_assignments(25, rng=4)
    known = fuse(masses, graph, strategy="consensus", tol=1e-9)
    estimated = fuse(masses, graph, strategy="consensus", tol=1e-9, team_size="estimated")
    assert estimated.max_error <= 1e-9
    # The estimate costs rounds and a few bytes a message, never precision.
    assert estimated.rounds >= known.rounds
    assert estimated.bytes_sent.sum() > known.bytes_sent.sum()


def test_a_round_limit_stops_consensus_early() -> None:
    masses = random_assignments(20, rng=5)
    result = fuse(masses, nx.path_graph(20), strategy="consensus", rounds=10, tol=0.0)
    assert result.rounds == 10
    assert result.error_by_round.shape == (11, 20)
    assert result.max_error > 1e-9


def test_consensus_error_falls_geometrically() -> None:
    masses = random_assignments(15, rng=6)
    result = fuse(masses, nx.cycle_graph(15), strategy="consensus", tol=1e-10)
    worst = result.error_by_round.max(axis=1)
    tail = worst[len(worst) // 2 :]
    assert np.all(np.diff(np.log(tail)) < 0.05)  # no stalls, no blow-ups
    assert worst[-1] < 1e-3 * worst[len(worst) // 4]
