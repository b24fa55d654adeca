"""One entry point for the three ways a team combines its assignments over a radio graph."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import networkx as nx
import numpy as np

from tbmap.belief import MassFunction
from tbmap.belief.mass import check_same_frame
from tbmap.errors import NetworkError
from tbmap.fusion.consensus import TeamSize, run_consensus
from tbmap.fusion.flooding import run_flooding
from tbmap.fusion.network import check_graph
from tbmap.fusion.result import ErrorTracker, FusionResult

__all__ = ["MAX_ELEMENTS", "STRATEGIES", "Strategy", "fuse"]

Strategy = Literal["broadcast", "flooding", "consensus"]
STRATEGIES: tuple[Strategy, ...] = ("broadcast", "flooding", "consensus")

_CONSENSUS_ROUNDS = 20_000

MAX_ELEMENTS = 20
"""Largest frame :func:`fuse` takes: consensus states and error tracking are dense."""


def fuse(
    assignments: Sequence[MassFunction],
    graph: nx.Graph,
    *,
    strategy: Strategy = "broadcast",
    rounds: int | None = None,
    tol: float = 1e-9,
    loss: float = 0.0,
    rng: np.random.Generator | int | None = None,
    team_size: TeamSize = "known",
    injected: Sequence[tuple[int, int, bytes]] = (),
    track_error: bool = True,
) -> FusionResult:
    """Combine each robot's assignment with the team's over the communication ``graph``.

    Robot ``i`` is node ``i`` of ``graph`` and holds ``assignments[i]``. Rounds are
    synchronous: in each, a robot makes at most one radio transmission, heard by each
    neighbour unless that copy is lost (independently, with probability ``loss``).

    Parameters
    ----------
    assignments : sequence of MassFunction, length N
        One per robot, all on one frame.
    graph : networkx.Graph
        Undirected, nodes exactly ``0 .. N-1`` (see :mod:`tbmap.fusion.network`).
    strategy : {"broadcast", "flooding", "consensus"}
        ``broadcast``: one hop, each robot combines its neighbours' assignments with its
        own (the paper's simple approach; exact on a complete graph). ``flooding``:
        relay (robot id, assignment) pairs not relayed before; exact after diameter
        rounds. ``consensus``: average consensus on log-commonalities (the paper's local
        interaction rule, ref. [16]); see :mod:`tbmap.fusion.consensus`.
    rounds : int, optional
        Round budget. Default: until nothing is left to send for broadcast and flooding
        (N + 1 rounds at most without loss, 50 N + 100 with loss); 20,000 for consensus.
    tol : float
        Consensus stops once every robot's masses are within ``tol`` of its connected
        component's conjunctive combination (the simulator knows it; a team in the field
        would run the number of rounds this measures).
    loss : float in [0, 1)
        Per-message loss probability.
    rng : numpy Generator, int or None
        Source of the losses.
    team_size : {"known", "estimated"}
        Consensus only: whether each robot knows the size of its connected component or
        estimates it by a second consensus in the same messages.
    injected : sequence of (round, receiver, bytes)
        Extra messages delivered to ``receiver`` in ``round`` (tests of foreign or
        malformed traffic); they are checked like any message. Broadcast and flooding
        take in a valid one from a neighbour (a duplicate or an early relay is
        harmless); consensus takes one message per neighbour per round, the round's
        own, and rejects every extra one.

    Returns
    -------
    FusionResult
        Per robot: combined assignment, bytes sent, rejected messages, whom it heard;
        and the error of every robot against the centralised combination per round.

    Raises
    ------
    NetworkError
        When the graph's nodes are not ``0 .. N-1``, an argument is out of range, or the
        frame has more than :data:`MAX_ELEMENTS` elements.
    FrameMismatchError
        When the assignments are not on one frame.

    Examples
    --------
    >>> from tbmap.belief import Frame, conjunctive
    >>> frame = Frame(["L", "O", "D", "T", "X"])
    >>> walls = [MassFunction(frame, {("O", "T"): 0.9, frame.full: 0.1})] * 3
    >>> result = fuse(walls, nx.path_graph(3), strategy="flooding")
    >>> result.rounds, result.all_heard, result.per_robot[0].isclose(conjunctive(*walls))
    (3, True, True)
    >>> result.error_by_round.max(axis=1).round(4).tolist()
    [0.099, 0.009, 0.0, 0.0]
    """
    if isinstance(assignments, MassFunction):
        msg = "assignments must be a sequence of MassFunction, one per robot"
        raise TypeError(msg)
    assignments = list(assignments)
    frame = check_same_frame(assignments)
    if len(frame) > MAX_ELEMENTS:
        msg = (
            f"fuse tracks every robot on dense vectors of 2**n subsets: frames of at most "
            f"{MAX_ELEMENTS} elements, got {len(frame)}"
        )
        raise NetworkError(msg)
    count = len(assignments)
    graph = check_graph(graph, count)
    if strategy not in STRATEGIES:
        msg = f"strategy must be one of {', '.join(STRATEGIES)}, got {strategy!r}"
        raise NetworkError(msg)
    if not (isinstance(loss, int | float) and 0.0 <= loss < 1.0):
        msg = f"loss must be a probability in [0, 1), got {loss!r}"
        raise NetworkError(msg)
    if not (math.isfinite(tol) and tol >= 0.0):
        msg = f"tol must be finite and >= 0, got {tol!r}"
        raise NetworkError(msg)
    if team_size not in ("known", "estimated"):
        msg = f"team_size must be 'known' or 'estimated', got {team_size!r}"
        raise NetworkError(msg)
    if rounds is not None and (
        isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 0
    ):
        msg = f"rounds must be a non-negative int, got {rounds!r}"
        raise NetworkError(msg)
    rng = np.random.default_rng(rng)
    tracker = ErrorTracker(assignments, graph, enabled=track_error or strategy == "consensus")
    if strategy == "consensus":
        return run_consensus(
            assignments,
            graph,
            rounds=_CONSENSUS_ROUNDS if rounds is None else rounds,
            tol=tol,
            loss=float(loss),
            rng=rng,
            injected=injected,
            tracker=tracker,
            team_size=team_size,
        )
    if rounds is None:
        rounds = count + 1 if loss == 0.0 else 50 * count + 100
    return run_flooding(
        assignments,
        graph,
        relay=strategy == "flooding",
        rounds=rounds,
        loss=float(loss),
        rng=rng,
        injected=injected,
        tracker=tracker,
    )
