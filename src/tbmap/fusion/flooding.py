"""Broadcast and flooding: robots pass assignments on, each combines what it holds.

One synchronous round: every robot that has something to say makes one radio
transmission (an :class:`~tbmap.fusion.messages.AssignmentMessage`), which each neighbour
receives unless that copy is lost; then every robot takes in what it received.

- ``broadcast``: a robot sends only its own assignment (one hop).
- ``flooding``: a robot also relays every (robot id, assignment) it received and has not
  relayed before; duplicates and reordering are harmless because a robot keeps one
  assignment per robot id.

On lossy links (``loss > 0``) every message also carries the sender's set of held robot
ids, which acknowledges what it got; a robot that received items answers in the next
round, and resends an item (at most every other round) until each neighbour's
acknowledgements show it.
"""

from __future__ import annotations

from collections.abc import Sequence

import networkx as nx
import numpy as np
from numpy.typing import NDArray

from tbmap.belief import MassFunction, conjunctive
from tbmap.errors import MessageError
from tbmap.fusion._dense import LOG_ZERO, log_commonalities, masses_from_log_commonality
from tbmap.fusion.messages import (
    Assignment,
    AssignmentMessage,
    encode,
    frame_id,
    read_assignment_message,
)
from tbmap.fusion.result import ErrorTracker, FusionResult

__all__: list[str] = []

Injected = Sequence[tuple[int, int, bytes]]


def run_flooding(
    assignments: Sequence[MassFunction],
    graph: nx.Graph,
    *,
    relay: bool,
    rounds: int,
    loss: float,
    rng: np.random.Generator,
    injected: Injected,
    tracker: ErrorTracker,
) -> FusionResult:
    """Run broadcast (``relay=False``) or flooding for at most ``rounds`` rounds."""
    count = len(assignments)
    frame = assignments[0].frame
    reliable = loss > 0.0
    adjacency = [sorted(graph.adj[i]) for i in range(count)]
    neighbour_sets = [set(a) for a in adjacency]
    held = np.eye(count, dtype=bool)
    own = np.eye(count, dtype=bool)
    store: list[dict[int, MassFunction]] = [{i: m} for i, m in enumerate(assignments)]
    relayed = np.zeros((count, count), dtype=bool)
    last_sent = np.full((count, count), -10, dtype=np.int64)
    # acked[(i, j)]: the robots whose assignments i knows that neighbour j holds.
    acked = {(i, j): own[j].copy() for i in range(count) for j in graph.adj[i]} if reliable else {}
    owes_ack = np.zeros(count, dtype=bool)
    bytes_sent = np.zeros(count, dtype=np.int64)
    messages_sent = np.zeros(count, dtype=np.int64)
    rejected = np.zeros(count, dtype=np.int64)
    bytes_by_round = [0]
    frame_key = frame_id(frame)
    items_cache: dict[tuple[int, int], tuple[MassFunction, Assignment]] = {}
    checked: dict[tuple[int, tuple[tuple[int, float], ...]], MassFunction] = {}

    tracking = tracker.enabled
    if tracking:
        logs, zero = log_commonalities(assignments)
        team_logs = np.where(zero, LOG_ZERO, logs)  # exp(sum) is 0 wherever one q is 0
        sums = team_logs.copy()
        tracker.record(masses_from_log_commonality(sums))
    else:
        tracker.record(np.zeros((0, 0)))

    done = 0
    for r in range(1, rounds + 1):
        transmissions: list[tuple[int, bytes]] = []
        waiting = False
        for i in range(count):
            if not adjacency[i]:
                continue
            candidates = held[i] if relay else own[i]
            items = candidates & ~relayed[i]
            if reliable:
                confirmed = np.ones(count, dtype=bool)
                for j in adjacency[i]:
                    confirmed &= acked[(i, j)]
                unconfirmed = candidates & relayed[i] & ~confirmed
                waiting |= bool(unconfirmed.any())
                items |= unconfirmed & (r - last_sent[i] >= 2)
            if not (items.any() or (reliable and (owes_ack[i] or r == 1))):
                continue
            chosen = np.flatnonzero(items).tolist()
            known = np.packbits(held[i]).tobytes() if reliable else b""
            message = AssignmentMessage(
                i, r, frame_key, known, [_item(k, store[i][k], items_cache) for k in chosen]
            )
            data = encode(message)
            transmissions.append((i, data))
            bytes_sent[i] += len(data)
            messages_sent[i] += 1
            relayed[i, chosen] = True
            last_sent[i, chosen] = r
        bytes_by_round.append(sum(len(d) for _, d in transmissions))
        # Quiet: nothing sent, no retry pending, nothing injected later on.
        if not transmissions and not waiting and not any(t[0] >= r for t in injected):
            bytes_by_round.pop()
            break
        owes_ack[:] = False
        before = held.copy()
        deliveries: list[tuple[int, bytes]] = []
        for i, data in transmissions:
            arrived = rng.random(len(adjacency[i])) >= loss if reliable else None
            for n, j in enumerate(adjacency[i]):
                if arrived is None or arrived[n]:
                    deliveries.append((j, data))
        deliveries.extend((j, data) for t, j, data in injected if t == r)
        # Within a round, messages arrive in no particular order; results must not care.
        deliveries = [deliveries[k] for k in rng.permutation(len(deliveries))]
        decoded: dict[
            bytes,
            tuple[int, NDArray[np.bool_] | None, dict[int, MassFunction], NDArray[np.int64]],
        ] = {}
        for j, data in deliveries:
            try:
                if data not in decoded:
                    message, items_in = read_assignment_message(
                        data, frame=frame, count=count, checked=checked
                    )
                    ack = (
                        np.unpackbits(np.frombuffer(message.known, np.uint8))[:count].astype(bool)
                        if message.known
                        else None
                    )
                    keys = np.fromiter(items_in, dtype=np.int64, count=len(items_in))
                    decoded[data] = (message.sender, ack, items_in, keys)
                sender, ack, items_in, keys = decoded[data]
                if sender not in neighbour_sets[j]:
                    msg = f"robot {j} got a message from robot {sender}, not a neighbour"
                    raise MessageError(msg)
            except MessageError:
                rejected[j] += 1
                continue
            fresh = keys[~held[j, keys]]
            if fresh.size:
                held[j, fresh] = True
                for k in fresh.tolist():
                    store[j][k] = items_in[k]
            if items_in:
                owes_ack[j] = True
            if ack is not None:
                acked[(j, sender)] |= ack
                acked[(j, sender)][list(items_in)] = True
        if tracking:
            new = held & ~before
            rows = np.flatnonzero(new.any(axis=1))
            if rows.size:
                cols = np.flatnonzero(new.any(axis=0))
                sums[rows] += new[np.ix_(rows, cols)].astype(np.float64) @ team_logs[cols]
            changed = (
                masses_from_log_commonality(sums[rows])
                if rows.size
                else np.zeros((0, sums.shape[1]))
            )
            tracker.record(changed, rows)
        else:
            tracker.record(np.zeros((0, 0)))
        done = r
    per_robot = _combine_held(held, store)
    return FusionResult(
        strategy="flooding" if relay else "broadcast",
        per_robot=per_robot,
        reference=tracker.reference,
        rounds=done,
        bytes_sent=bytes_sent,
        messages_sent=messages_sent,
        bytes_by_round=np.array(bytes_by_round[: done + 1], dtype=np.int64),
        error_by_round=tracker.errors()[: done + 1],
        heard=tuple(frozenset(np.flatnonzero(h).tolist()) for h in held),
        rejected=rejected,
    )


def _combine_held(
    held: NDArray[np.bool_],
    store: list[dict[int, MassFunction]],
) -> tuple[MassFunction, ...]:
    # Robots holding the same robots' assignments share one combination.
    cache: dict[bytes, MassFunction] = {}
    result = []
    for i, row in enumerate(held):
        key = row.tobytes()
        if key not in cache:
            cache[key] = conjunctive(*(store[i][k] for k in np.flatnonzero(row).tolist()))
        result.append(cache[key])
    return tuple(result)


def _item(
    robot: int, m: MassFunction, cache: dict[tuple[int, int], tuple[MassFunction, Assignment]]
) -> Assignment:
    # Relays pass on one decoded object many times: build its wire form once.
    hit = cache.get((robot, id(m)))
    if hit is None or hit[0] is not m:
        hit = (m, Assignment(robot, list(zip(m.masks.tolist(), m.values.tolist(), strict=True))))
        cache[(robot, id(m))] = hit
    return hit[1]
