"""Duplicated, delayed and reordered messages over Zenoh on loopback change no decision.

A fault-injecting Zenoh peer in the test process (:class:`FaultyRelay`) hears every robot
message on ``tbmap/<team>/bba/*`` and publishes it again, on the same key and with the same
bytes, twice, held back and shuffled (seeded) with the messages around it, so each robot
receives every message several times and out of order, some copies steps late. The
relay cannot suppress the robots' direct publications, so it does not drop any; losses
are covered by the robots' own resending (tested with a lossy bus in tests/net/).

Bounded: the team has a wall-time budget, the robots are killed and the relay's session
closed in ``finally``; endpoints are tcp/127.0.0.1 on free ports; multicast scouting is off.
"""

from __future__ import annotations

import hashlib
import json
import queue
import random
import threading
import time
from pathlib import Path
from typing import Any

import zenoh
from net_helpers import BUDGET_S, KEY, SCENARIO, SEED, estimates, reference, reference_estimates

from tbmap.net.team import free_ports, launch_team
from tbmap.net.zenoh_transport import key_expression

TEAM = "faults"


class FaultyRelay:
    """A Zenoh peer that republishes each distinct robot message ``copies`` times, late
    and out of order.

    Captured messages go to a buffer; when it holds ``batch`` copies, or its oldest has
    waited ``hold_s``, it is shuffled and published, except that each copy is kept back
    for a later batch with probability ``keep_back`` (delayed across steps). Each
    distinct message (by its bytes) is relayed once: the robots' resends and answers,
    and anything that comes back to the relay, are not multiplied again.
    """

    def __init__(
        self,
        endpoint: str,
        *,
        seed: int,
        copies: int = 2,
        batch: int = 6,
        hold_s: float = 0.04,
        keep_back: float = 0.25,
    ) -> None:
        config = zenoh.Config()
        config.insert_json5("mode", json.dumps("peer"))
        config.insert_json5("listen/endpoints", json.dumps([endpoint]))
        config.insert_json5("connect/endpoints", "[]")
        config.insert_json5("scouting/multicast/enabled", "false")
        self._rng = random.Random(seed)
        self._copies = copies
        self._batch = batch
        self._hold_s = hold_s
        self._keep_back = keep_back
        self._captured: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
        self._stop = threading.Event()
        self.distinct = 0
        self.published = 0
        self.out_of_order = 0
        self.errors: list[BaseException] = []
        self._session: Any = zenoh.open(config)
        try:
            captured = self._captured

            def on_sample(sample: Any) -> None:
                captured.put((str(sample.key_expr), sample.payload.to_bytes()))

            self._subscriber = self._session.declare_subscriber(
                key_expression(TEAM, "*"), on_sample
            )
            self._thread = threading.Thread(target=self._run, daemon=True)
            self._thread.start()
        except BaseException:
            self._session.close()
            raise

    def _run(self) -> None:
        try:
            self._relay()
        except BaseException as exc:  # reported by the test, never lost in the thread
            self.errors.append(exc)

    def _relay(self) -> None:
        seen: set[bytes] = set()
        buffer: list[tuple[int, str, bytes]] = []  # (capture order, key, bytes)
        oldest = 0.0
        order = 0
        while not self._stop.is_set():
            try:
                key, data = self._captured.get(timeout=0.01)
            except queue.Empty:
                pass
            else:
                digest = hashlib.sha256(data).digest()
                if digest not in seen:
                    seen.add(digest)
                    self.distinct += 1
                    if not buffer:
                        oldest = time.monotonic()
                    buffer += [(order, key, data)] * self._copies
                    order += 1
            if buffer and (len(buffer) >= self._batch or time.monotonic() - oldest >= self._hold_s):
                self._rng.shuffle(buffer)
                kept = []
                last = -1
                for copy in buffer:
                    if self._rng.random() < self._keep_back:
                        kept.append(copy)
                        continue
                    index, key, data = copy
                    self.out_of_order += index < last
                    last = max(last, index)
                    self._session.put(key, data, allowed_destination=zenoh.Locality.REMOTE)
                    self.published += 1
                buffer = kept
                oldest = time.monotonic()

    def close(self) -> None:
        """Stop relaying and close the session."""
        self._stop.set()
        self._thread.join(timeout=10.0)
        self._session.close()


def test_duplicated_and_reordered_messages_change_no_decision(tmp_path: Path) -> None:
    # The relay listens first and both robots connect to it from their start (as well as
    # to each other), so it hears and repeats their messages during the whole run.
    endpoint = f"tcp/127.0.0.1:{free_ports(1)[0]}"
    relay = FaultyRelay(endpoint, seed=SEED)
    team = None
    try:
        team = launch_team(
            SCENARIO,
            robots=2,
            out_dir=tmp_path,
            key=KEY,
            team=TEAM,
            seed=SEED,
            # Paced, so the relay's late copies arrive while the robots still run.
            extra_args=[
                "--pace",
                "0.05",
                "--step-timeout",
                "10",
                "--join-timeout",
                "60",
                "--connect",
                endpoint,
            ],
        )
        deadline = time.monotonic() + BUDGET_S
        codes = [p.wait(timeout=max(deadline - time.monotonic(), 0.1)) for p in team.processes]
    finally:
        if team is not None:
            team.kill()
        relay.close()
    logs = [(d / "log.txt").read_text(errors="replace") for d in team.out_dirs]
    assert codes == [0, 0], logs
    assert not relay.errors, relay.errors
    steps = len(reference().records)
    # The relay heard most robot messages (maybe not the first ones, sent before it was
    # subscribed) and repeated them out of order.
    assert relay.distinct >= 3 * steps
    assert relay.published >= relay.distinct
    assert relay.out_of_order > 0
    expected = reference_estimates()
    for k in range(2):
        got = estimates(team.out_dirs[k] / "steps.csv")
        for column, values in expected.items():
            assert got[column] == values, (k, column)  # nothing combined twice
        assert got["missing"] == [""] * steps
        summary = json.loads((team.out_dirs[k] / "summary.json").read_text())
        assert summary["steps"] == steps
        assert summary["steps_with_missing"] == 0
        rejected = summary["rejected"]
        # The copies were seen and counted as duplicates instead of being combined (a
        # robot's own messages relayed back to it come once first, then as duplicates;
        # one delayed past the staleness window would be stale, equally harmless).
        assert rejected.get("duplicate", 0) >= steps, rejected
        assert set(rejected) <= {"duplicate", "stale"}, rejected
