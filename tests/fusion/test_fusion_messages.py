"""Messages: exact round trips, sizes that count, and every kind of bad message rejected."""

from __future__ import annotations

from hashlib import blake2b

import msgspec
import numpy as np
import pytest
from fusion_helpers import TYPES, random_assignments

from tbmap.belief import Frame, MassFunction
from tbmap.errors import MessageError
from tbmap.fusion import (
    AssignmentMessage,
    ConsensusMessage,
    encode,
    frame_id,
    make_assignment_message,
    read_assignment_message,
    read_consensus_message,
)
from tbmap.fusion.messages import Assignment


def test_frame_id_is_stable_across_runs_and_order_sensitive() -> None:
    # A fixed value: robots built from different sessions must agree on it.
    assert frame_id(TYPES) == frame_id(Frame(["L", "O", "D", "T", "X"]))
    assert (
        frame_id(TYPES)
        == 0x6E6DA81C
        == int(blake2b(b"L\x1fO\x1fD\x1fT\x1fX", digest_size=4).hexdigest(), 16)
    )
    assert frame_id(TYPES) != frame_id(Frame(["O", "L", "D", "T", "X"]))


def test_assignment_message_round_trips_exactly() -> None:
    masses = random_assignments(3, rng=1)
    message = make_assignment_message(2, 7, TYPES, dict(enumerate(masses)))
    data = encode(message)
    decoded, items = read_assignment_message(data, frame=TYPES, count=3)
    assert decoded == message
    assert items == dict(enumerate(masses))  # bit-exact floats
    assert len(data) == len(msgspec.msgpack.encode(message))


def _raw(sender: int, frame: int, robot: int, focal: list[tuple[int, float]]) -> bytes:
    return encode(AssignmentMessage(sender, 1, frame, b"", [Assignment(robot, focal)]))


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (_raw(0, frame_id(Frame(["a", "b"])), 0, [(1, 1.0)]), "foreign frame"),
        (_raw(0, frame_id(TYPES), 0, [(1, 0.5), (2, 0.4)]), "sum to 1"),
        (_raw(5, frame_id(TYPES), 0, [(1, 1.0)]), "unknown robot 5"),
        (_raw(0, frame_id(TYPES), 9, [(1, 1.0)]), "unknown robot 9"),
        (_raw(0, frame_id(TYPES), 0, [(1, 0.5), (1, 0.5)]), "twice"),
        (_raw(0, frame_id(TYPES), 0, [(32, 1.0)]), "outside the frame"),
        (_raw(0, frame_id(TYPES), 0, [(1, 1.5), (2, -0.5)]), "finite and positive"),
        (_raw(0, frame_id(TYPES), 0, [(1, float("nan"))]), "finite and positive"),
        (b"\x93\x01\x02", "malformed"),
        (b"", "malformed"),
        (encode(make_assignment_message(0, 1, TYPES, {}))[:-1], "malformed"),
        (msgspec.msgpack.encode(["A", -1, 0, 0, b"", []]), "malformed"),
        (encode(AssignmentMessage(0, 1, frame_id(TYPES), b"\x00" * 3, [])), "bitmap"),
    ],
)
def test_bad_assignment_messages_are_rejected(data: bytes, match: str) -> None:
    with pytest.raises(MessageError, match=match):
        read_assignment_message(data, frame=TYPES, count=4)


def test_a_consensus_message_is_not_an_assignment_message() -> None:
    data = encode(ConsensusMessage(0, 1, frame_id(TYPES), 1, 0, b"", b"", [], b""))
    with pytest.raises(MessageError, match="malformed"):
        read_assignment_message(data, frame=TYPES, count=2)


def _consensus(
    state: np.ndarray,
    *,
    zero: bytes = b"\x00" * 4,
    flows: bytes = b"",
    neighbours: list[int] | None = None,
) -> bytes:
    return encode(
        ConsensusMessage(
            1, 3, frame_id(TYPES), 2, 0, state.tobytes(), zero, neighbours or [], flows
        )
    )


def test_consensus_message_round_trips_exactly() -> None:
    state = np.random.default_rng(0).normal(size=32)
    zero = np.zeros(32, dtype=bool)
    zero[[3, 31]] = True
    flows = np.arange(64.0)
    data = _consensus(
        state, zero=np.packbits(zero).tobytes(), flows=flows.tobytes(), neighbours=[0, 2]
    )
    message, got_state, got_zero, got_flows = read_consensus_message(
        data, frame=TYPES, count=3, columns=32
    )
    assert (message.sender, message.seq) == (1, 3)
    np.testing.assert_array_equal(got_state, state)
    np.testing.assert_array_equal(got_zero, zero)
    np.testing.assert_array_equal(got_flows, flows.reshape(2, 32))


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (_consensus(np.zeros(31)), "state of 248 bytes"),
        (_consensus(np.zeros(32), zero=b"\x00"), "zero flags"),
        (_consensus(np.full(32, np.inf)), "finite"),
        (_consensus(np.zeros(32), flows=b"\x00" * 8, neighbours=[0]), "flows of 8 bytes"),
        (_consensus(np.zeros(32), neighbours=[7]), "unknown or repeated"),
        (
            encode(ConsensusMessage(9, 3, frame_id(TYPES), 2, 0, bytes(256), bytes(4), [], b"")),
            "unknown robot 9",
        ),
        (
            encode(ConsensusMessage(1, 3, 12345, 2, 0, bytes(256), bytes(4), [], b"")),
            "foreign frame",
        ),
        (b"\xc1", "malformed"),
    ],
)
def test_bad_consensus_messages_are_rejected(data: bytes, match: str) -> None:
    with pytest.raises(MessageError, match=match):
        read_consensus_message(data, frame=TYPES, count=3, columns=32)


def test_reading_rejects_what_is_not_bytes() -> None:
    with pytest.raises(MessageError, match="bytes"):
        read_assignment_message("text", frame=TYPES, count=2)  # type: ignore[arg-type]


def test_message_size_grows_with_focal_sets() -> None:
    small = encode(make_assignment_message(0, 1, TYPES, {0: MassFunction.vacuous(TYPES)}))
    big = encode(make_assignment_message(0, 1, TYPES, {0: random_assignments(1, focal=8)[0]}))
    assert len(big) > len(small)
