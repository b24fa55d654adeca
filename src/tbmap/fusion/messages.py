"""What robots send each other, encoded with msgpack (msgspec), and the checks on receipt.

Two kinds of message, both compact msgpack arrays (no field names on the wire):

- :class:`AssignmentMessage` (broadcast and flooding): the sender, a sequence number, the
  frame id, optionally the set of robots whose assignments the sender holds (an
  acknowledgement used on lossy links), and (robot id, focal sets as (mask, mass) pairs)
  items;
- :class:`ConsensusMessage` (consensus): the sender's current log-commonality vector as
  dense float64 bytes, its zero flags as packed bits, its degree (for the Metropolis
  weights), its leader guess and weight for the estimate of the team size, and on lossy
  links its edge flows.

Every message's encoded length is what :func:`~tbmap.fusion.fuse` counts as bytes sent.
Decoding never trusts the bytes: anything malformed or foreign raises
:class:`~tbmap.errors.MessageError`, and fusion counts it as rejected.
"""

from __future__ import annotations

import functools
import hashlib
import math
from collections.abc import Mapping, Sequence
from typing import Annotated, TypeVar

import msgspec
import numpy as np
from numpy.typing import NDArray

from tbmap.belief import Frame, MassFunction
from tbmap.errors import InvalidMassError, MessageError

__all__ = [
    "Assignment",
    "AssignmentMessage",
    "ConsensusMessage",
    "encode",
    "frame_id",
    "make_assignment_message",
    "read_assignment_message",
    "read_consensus_message",
    "read_consensus_round",
]

_T = TypeVar("_T")

_Id = Annotated[int, msgspec.Meta(ge=0, le=2**32 - 1)]
_Mask = Annotated[int, msgspec.Meta(ge=0)]


@functools.lru_cache(maxsize=64)
def frame_id(frame: Frame) -> int:
    """Return a stable 32-bit id of ``frame``: a BLAKE2b hash of its element names in order.

    Examples
    --------
    >>> frame_id(Frame(["L", "O", "D", "T", "X"])) == frame_id(Frame("L O D T X".split()))
    True
    >>> frame_id(Frame(["a", "b"])) == frame_id(Frame(["b", "a"]))
    False
    """
    digest = hashlib.blake2b("\x1f".join(frame.elements).encode(), digest_size=4).digest()
    return int.from_bytes(digest, "big")


class Assignment(msgspec.Struct, array_like=True, frozen=True):
    """One robot's assignment inside a message: its id and (mask, mass) focal pairs."""

    robot: _Id
    focal: list[tuple[_Mask, float]]


class AssignmentMessage(msgspec.Struct, array_like=True, frozen=True, tag="A"):
    """A broadcast or flooding message: assignments the sender passes on.

    ``known`` is empty or a bitmap (bit ``k`` of byte ``k // 8``) of the robots whose
    assignments the sender holds: on lossy links it acknowledges what the sender got.
    """

    sender: _Id
    seq: _Id
    frame: _Id
    known: bytes
    assignments: list[Assignment]


class ConsensusMessage(msgspec.Struct, array_like=True, frozen=True, tag="C"):
    """A consensus message: the sender's state in one round.

    ``state`` holds float64 little-endian values: the running average of the
    log-commonalities of the 2**n subsets (zero commonalities sent as 0), then, when the
    team size is estimated, the sender's weight. ``zero`` holds 2**n packed bits (numpy
    ``packbits`` order): the subsets whose commonality the sender knows to be 0.
    ``neighbours`` and ``flows`` (float64, one state-sized row per neighbour) are empty
    unless links are lossy.
    """

    sender: _Id
    seq: _Id
    frame: _Id
    degree: _Id
    leader: _Id
    state: bytes
    zero: bytes
    neighbours: list[_Id]
    flows: bytes


_encoder = msgspec.msgpack.Encoder()
_assignment_decoder = msgspec.msgpack.Decoder(AssignmentMessage)
_consensus_decoder = msgspec.msgpack.Decoder(ConsensusMessage)


def encode(message: AssignmentMessage | ConsensusMessage) -> bytes:
    """Return the msgpack bytes of ``message``; their length is what the radio carries.

    Examples
    --------
    >>> frame = Frame(["a", "b"])
    >>> msg = make_assignment_message(0, 1, frame, {0: MassFunction(frame, {1: .5, 3: .5})})
    >>> len(encode(msg))
    38
    """
    return _encoder.encode(message)


def make_assignment_message(
    sender: int,
    seq: int,
    frame: Frame,
    assignments: Mapping[int, MassFunction],
    *,
    known: bytes = b"",
) -> AssignmentMessage:
    """Return the message by which ``sender`` passes on ``assignments`` (robot -> mass)."""
    items = [
        Assignment(robot, list(zip(m.masks.tolist(), m.values.tolist(), strict=True)))
        for robot, m in sorted(assignments.items())
    ]
    return AssignmentMessage(sender, seq, frame_id(frame), known, items)


def _decode(decoder: msgspec.msgpack.Decoder[_T], data: bytes) -> _T:
    if not isinstance(data, bytes | bytearray | memoryview):
        msg = f"a message is bytes, got {type(data).__name__}"
        raise MessageError(msg)
    try:
        return decoder.decode(data)
    except (msgspec.DecodeError, msgspec.ValidationError) as exc:
        msg = f"malformed message: {exc}"
        raise MessageError(msg) from exc


def _check_header(sender: int, frame_value: int, frame: Frame, count: int) -> None:
    if frame_value != frame_id(frame):
        msg = (
            f"message on a foreign frame (id {frame_value:#010x}, expected {frame_id(frame):#010x})"
        )
        raise MessageError(msg)
    if sender >= count:
        msg = f"message from unknown robot {sender} (the team is 0..{count - 1})"
        raise MessageError(msg)


def read_assignment_message(
    data: bytes,
    *,
    frame: Frame,
    count: int,
    checked: dict[tuple[int, tuple[tuple[int, float], ...]], MassFunction] | None = None,
) -> tuple[AssignmentMessage, dict[int, MassFunction]]:
    """Decode and check an :class:`AssignmentMessage`; return it and its assignments.

    Parameters
    ----------
    data : bytes
        What arrived.
    frame : Frame
        The frame the receiver works on; the message's frame id must be its id.
    count : int
        Team size: robot ids are ``0 .. count-1``.
    checked : dict, optional
        Items that passed the checks before, by (robot, focal pairs); a relayed item seen
        again is taken from here instead of being checked again. Updated in place.

    Raises
    ------
    MessageError
        Malformed bytes, a foreign frame, an unknown robot, a robot twice, a focal set
        outside the frame or twice, masses that are negative, not finite or not summing
        to 1 (within 1e-9), or an acknowledgement bitmap of the wrong length.

    Examples
    --------
    >>> frame = Frame(["a", "b"])
    >>> data = encode(make_assignment_message(1, 0, frame, {1: MassFunction.vacuous(frame)}))
    >>> read_assignment_message(data, frame=frame, count=2)[1]
    {1: MassFunction({{a,b}: 1})}
    >>> read_assignment_message(data, frame=Frame(["a", "c"]), count=2)
    Traceback (most recent call last):
    ...
    tbmap.errors.MessageError: message on a foreign frame (id ...)
    """
    message = _decode(_assignment_decoder, data)
    _check_header(message.sender, message.frame, frame, count)
    if message.known and len(message.known) != (count + 7) // 8:
        msg = f"acknowledgement bitmap of {len(message.known)} bytes for {count} robots"
        raise MessageError(msg)
    result: dict[int, MassFunction] = {}
    for item in message.assignments:
        if item.robot >= count:
            msg = f"assignment of unknown robot {item.robot} (the team is 0..{count - 1})"
            raise MessageError(msg)
        if item.robot in result:
            msg = f"robot {item.robot}'s assignment appears twice in one message"
            raise MessageError(msg)
        key = (item.robot, tuple(item.focal)) if checked is not None else None
        if key is not None and checked is not None and key in checked:
            result[item.robot] = checked[key]
            continue
        masses: dict[int, float] = {}
        for mask, mass in item.focal:
            if mask > frame.full:
                msg = f"robot {item.robot}: focal set {mask} is outside the frame"
                raise MessageError(msg)
            if mask in masses:
                msg = f"robot {item.robot}: focal set {frame.format(mask)} appears twice"
                raise MessageError(msg)
            if not math.isfinite(mass) or mass <= 0.0:
                msg = f"robot {item.robot}: mass {mass!r} is not finite and positive"
                raise MessageError(msg)
            masses[mask] = mass
        try:
            result[item.robot] = MassFunction(frame, masses)
        except InvalidMassError as exc:
            msg = f"robot {item.robot}: {exc}"
            raise MessageError(msg) from exc
        if key is not None and checked is not None:
            checked[key] = result[item.robot]
    return message, result


def read_consensus_message(
    data: bytes, *, frame: Frame, count: int, columns: int
) -> tuple[ConsensusMessage, NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64]]:
    """Decode and check a :class:`ConsensusMessage`; return it, its state, zero flags, flows.

    Parameters
    ----------
    columns : int
        Length of the state the receiver expects: 2**n, plus 1 when the team size is
        estimated.

    Returns
    -------
    message : ConsensusMessage
    state : ndarray, shape (columns,)
    zero : ndarray of bool, shape (2**n,)
    flows : ndarray, shape (len(message.neighbours), columns)

    Raises
    ------
    MessageError
        Malformed bytes, a foreign frame, an unknown robot or neighbour, fields of the
        wrong length, or values that are not finite.
    """
    message = _decode(_consensus_decoder, data)
    _check_consensus(message, frame, count, columns)
    state = np.frombuffer(message.state, dtype="<f8").astype(np.float64)
    flows = np.frombuffer(message.flows, dtype="<f8").reshape(len(message.neighbours), columns)
    if not (np.isfinite(state).all() and np.isfinite(flows).all()):
        msg = "consensus values must be finite"
        raise MessageError(msg)
    size = 1 << len(frame)
    zero = np.unpackbits(np.frombuffer(message.zero, dtype=np.uint8))[:size].astype(bool)
    return message, state, zero, flows.astype(np.float64)


def read_consensus_round(
    messages: Sequence[bytes], *, frame: Frame, count: int, columns: int
) -> tuple[list[ConsensusMessage], NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64]]:
    """Decode and check one round's consensus messages at once (as :func:`read_consensus_message`).

    Returns the messages, their states stacked (R, columns), zero flags (R, 2**n) and
    all flows stacked in message order (sum of neighbours, columns).

    Raises
    ------
    MessageError
        As soon as one message fails its checks.
    """
    decoded = [_decode(_consensus_decoder, data) for data in messages]
    for message in decoded:
        _check_consensus(message, frame, count, columns)
    size = 1 << len(frame)
    # Read-only views of the joined bytes: no copy of what may be many megabytes.
    states = np.frombuffer(b"".join(m.state for m in decoded), dtype="<f8")
    states = states.reshape(len(decoded), columns)
    flows = np.frombuffer(b"".join(m.flows for m in decoded), dtype="<f8").reshape(-1, columns)
    if not (_all_finite(states) and _all_finite(flows)):
        msg = "consensus values must be finite"
        raise MessageError(msg)
    packed = np.frombuffer(b"".join(m.zero for m in decoded), dtype=np.uint8)
    zero = np.unpackbits(packed.reshape(len(decoded), -1), axis=1)[:, :size].astype(bool)
    return decoded, states, zero, flows


def _all_finite(values: NDArray[np.float64]) -> bool:
    # One pass, no temporary: a sum is finite only if every term is (inf and nan
    # propagate); only a sum that overflows needs the exact check.
    return bool(np.isfinite(values.sum()) or np.isfinite(values).all())


def _check_consensus(message: ConsensusMessage, frame: Frame, count: int, columns: int) -> None:
    _check_header(message.sender, message.frame, frame, count)
    size = 1 << len(frame)
    if len(message.state) != 8 * columns:
        msg = f"consensus state of {len(message.state)} bytes, expected {8 * columns}"
        raise MessageError(msg)
    if len(message.zero) != (size + 7) // 8:
        msg = f"zero flags of {len(message.zero)} bytes, expected {(size + 7) // 8}"
        raise MessageError(msg)
    if message.leader >= count or message.degree >= count:
        msg = f"leader {message.leader} or degree {message.degree} outside the team"
        raise MessageError(msg)
    neighbours = message.neighbours
    if neighbours and (max(neighbours) >= count or len(set(neighbours)) != len(neighbours)):
        msg = "flows for unknown or repeated neighbours"
        raise MessageError(msg)
    if len(message.flows) != 8 * columns * len(neighbours):
        msg = f"flows of {len(message.flows)} bytes for {len(neighbours)} neighbours"
        raise MessageError(msg)
