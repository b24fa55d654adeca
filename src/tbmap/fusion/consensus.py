"""Average consensus on log-commonalities: the paper's "local interaction rule" (ref. [16]).

The conjunctive combination of N assignments is the pointwise product of their
commonality functions q_1 ... q_N, i.e. exp of the *sum* of the log-commonalities. Each
robot repeatedly replaces its vector by a Metropolis-weighted average of its own and its
neighbours'; all converge to the team average, and each robot recovers
exp(N * average), then the masses by the inverse Möbius transform.

Exact zeros. Where some robot's q(A) is 0, so is the team's. The averaged vector carries
0 there (any finite value would do) and a separate max-consensus (OR) of zero flags
spreads the fact: it is exact after as many rounds as the graph's diameter, so no
assumption zeta > 0 is needed.

Team size. Either known (each robot is told the size of its connected component), or
estimated by a second consensus run in the same messages: every robot starts as its own
leader with weight 1; a min-consensus on robot ids elects the lowest id, and a robot that
learns of a lower id gives its unit back (its weight drops by 1), so the weights always
sum to the number of current leaders and average to 1/N once one is left.

Lossy links. With ``loss > 0`` the average is kept exactly by flow updating (Jesus,
Baquero and Almeida, 2009) with Metropolis weights: each robot keeps the flow it has sent
to each neighbour, and a received flow overwrites the opposite one, so a lost message
delays the average but never changes it.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Literal, cast

import networkx as nx
import numpy as np
from numpy.typing import NDArray

from tbmap.belief import Frame, MassFunction
from tbmap.errors import MessageError
from tbmap.fusion._dense import (
    closed_adjacency,
    log_commonalities,
    masses_from_log_commonality,
    metropolis_weights,
    neighbourhoods,
    to_mass_function,
)
from tbmap.fusion.messages import (
    ConsensusMessage,
    encode,
    frame_id,
    read_consensus_message,
    read_consensus_round,
)
from tbmap.fusion.result import ErrorTracker, FusionResult

__all__: list[str] = []

logger = logging.getLogger(__name__)

TeamSize = Literal["known", "estimated"]


class _Edges:
    """The directed links, grouped by sender, with their Metropolis weights and reverses."""

    def __init__(self, adjacency: list[list[int]]) -> None:
        degree = np.array([len(a) for a in adjacency], dtype=np.int64)
        self.src = np.repeat(np.arange(len(adjacency)), degree)
        self.dst = np.array([j for a in adjacency for j in a], dtype=np.int64)
        self.ptr = np.concatenate([[0], np.cumsum(degree)])
        pairs = list(zip(self.src.tolist(), self.dst.tolist(), strict=True))
        position = {pair: e for e, pair in enumerate(pairs)}
        self.rev = np.array([position[(j, i)] for i, j in pairs], dtype=np.int64)
        self.weight = 1.0 / (1.0 + np.maximum(degree[self.src], degree[self.dst]))

    def outflow(self, flows: NDArray[np.float64], count: int) -> NDArray[np.float64]:
        total = np.zeros((count, flows.shape[1]))
        np.add.at(total, self.src, flows)
        return total


def run_consensus(
    assignments: Sequence[MassFunction],
    graph: nx.Graph,
    *,
    rounds: int,
    tol: float,
    loss: float,
    rng: np.random.Generator,
    injected: Sequence[tuple[int, int, bytes]],
    tracker: ErrorTracker,
    team_size: TeamSize,
) -> FusionResult:
    """Run average consensus until every robot is within ``tol`` or ``rounds`` have run."""
    count = len(assignments)
    frame = assignments[0].frame
    size = 1 << len(frame)
    estimate = team_size == "estimated"
    columns = size + int(estimate)
    ids = np.arange(count)
    adjacency = neighbourhoods(graph)
    neighbour_sets = [set(a) for a in adjacency]
    degree = [len(a) for a in adjacency]
    weights = metropolis_weights(graph)
    closed = closed_adjacency(graph)
    edges = _Edges(adjacency)
    lossy = loss > 0.0
    key = frame_id(frame)

    logs, zero = log_commonalities(assignments)
    initial = np.hstack([logs, np.ones((count, 1))]) if estimate else logs
    state = initial.copy()
    flows = np.zeros((edges.src.size, columns))
    seen = state[edges.src].copy()  # the latest state each robot got from each neighbour
    leader = ids.copy()
    component_size = np.array([len(tracker.members[c]) for c in tracker.component], float)
    reach = np.eye(count, dtype=bool)
    reach_full = int(component_size.sum())

    def recover() -> NDArray[np.float64]:
        if estimate:
            y = state[:, size]
            team = np.clip(
                np.divide(1.0, y, out=np.full(count, float(count)), where=y > 0), 1, count
            )
        else:
            team = component_size
        return masses_from_log_commonality(state[:, :size], zero, scale=team)

    bytes_sent = np.zeros(count, dtype=np.int64)
    messages_sent = np.zeros(count, dtype=np.int64)
    rejected = np.zeros(count, dtype=np.int64)
    bytes_by_round = [0]
    masses = recover()
    worst = tracker.record(masses)
    spreading = True
    done = 0
    for r in range(1, rounds + 1):
        # A team that is already within tol still talks once (it cannot know without).
        if worst <= tol and (r > 1 or not edges.src.size):
            break
        packed = np.packbits(zero, axis=1)
        senders = [i for i in range(count) if adjacency[i]]
        datas = [
            encode(
                ConsensusMessage(
                    i,
                    r,
                    key,
                    degree[i],
                    int(leader[i]),
                    # msgpack takes any bytes-like value: skip one copy of the vector.
                    cast(bytes, memoryview(state[i])),
                    packed[i].tobytes(),
                    adjacency[i] if lossy else [],
                    flows[edges.ptr[i] : edges.ptr[i + 1]].tobytes() if lossy else b"",
                )
            )
            for i in senders
        ]
        sizes = np.array([len(d) for d in datas], dtype=np.int64)
        bytes_sent[senders] += sizes
        messages_sent[senders] += 1
        round_bytes = int(sizes.sum())
        # Every receiver gets the same bytes: decode and check them once.
        got, got_state, got_zero, got_flows = read_consensus_round(
            datas, frame=frame, count=count, columns=columns
        )
        if len(senders) == count:
            sent_state, sent_zero = got_state, got_zero
            sent_leader = np.array([m.leader for m in got], dtype=np.int64)
        else:  # robots without neighbours send nothing and keep their own state
            sent_state, sent_zero, sent_leader = state.copy(), zero.copy(), leader.copy()
            sent_state[senders] = got_state
            sent_zero[senders] = got_zero
            sent_leader[senders] = [m.leader for m in got]
        sent_flows = got_flows if lossy else flows
        bytes_by_round.append(round_bytes)
        for t, j, data in injected:
            if t == r:
                rejected[j] += 1
                logger.debug(
                    "robot %d rejects a message: %s",
                    j,
                    _why_rejected(data, j, r, frame, count, columns, neighbour_sets[j]),
                )
        was_leader = leader == ids
        if not lossy:
            state = weights.matmul(sent_state)
            if spreading:  # OR and min over neighbours: a round that changes nothing is final
                new_zero, leader = closed.any(sent_zero), closed.min(sent_leader)
                spreading = not np.array_equal(new_zero, zero) or not np.array_equal(
                    leader, sent_leader
                )
                zero = new_zero
            if reach.sum() < reach_full:
                reach = closed.any(reach)
            if estimate:
                state[was_leader & (leader != ids), size] -= 1.0
        else:
            arrived = np.flatnonzero(rng.random(edges.src.size) >= loss)
            back = edges.rev[arrived]
            flows[back] = -sent_flows[arrived]
            seen[back] = sent_state[edges.src[arrived]]
            flows += edges.weight[:, None] * (sent_state[edges.src] - seen)
            np.logical_or.at(zero, edges.dst[arrived], sent_zero[edges.src[arrived]])
            np.minimum.at(leader, edges.dst[arrived], sent_leader[edges.src[arrived]])
            np.logical_or.at(reach, edges.dst[arrived], reach[edges.src[arrived]])
            if estimate:
                initial[was_leader & (leader != ids), size] -= 1.0
            state = initial - edges.outflow(flows, count)
        masses = recover()
        worst = tracker.record(masses)
        done = r
    per_robot = tuple(to_mass_function(frame, row) for row in masses)
    return FusionResult(
        strategy="consensus",
        per_robot=per_robot,
        reference=tracker.reference,
        rounds=done,
        bytes_sent=bytes_sent,
        messages_sent=messages_sent,
        bytes_by_round=np.array(bytes_by_round, dtype=np.int64),
        error_by_round=tracker.errors(),
        heard=tuple(frozenset(np.flatnonzero(row).tolist()) for row in reach),
        rejected=rejected,
    )


def _why_rejected(
    data: bytes, receiver: int, r: int, frame: Frame, count: int, columns: int, neighbours: set[int]
) -> str:
    """Return why an extra message is rejected: it fails its checks, or is a duplicate.

    A robot takes exactly one message per neighbour per round, the first: the round's own.
    """
    try:
        message, *_ = read_consensus_message(data, frame=frame, count=count, columns=columns)
    except MessageError as exc:
        return str(exc)
    if message.sender not in neighbours:
        return f"robot {receiver} got a message from robot {message.sender}, not a neighbour"
    return f"a second message from robot {message.sender} in round {r}"
