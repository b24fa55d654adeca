"""What robots send each other over a network: signed, versioned assignment messages.

A message on the wire is the msgpack array of a :class:`BbaMessage` (version, team, robot
id, sequence number, step, phase, step time, frame id, focal sets as (mask, mass) pairs)
followed by the 32-byte HMAC-SHA256 of those bytes under the team's key. A receiver's
:class:`Verifier` checks the MAC before it decodes anything, then the version, team,
robot, frame, masses, sequence number and age, and counts every rejection by reason.

Sequence numbers are ``step * PHASES + phase``: unique per robot and message, and a robot
restarted mid-run resumes with numbers it never used.
"""

from __future__ import annotations

import functools
import hashlib
import hmac
import itertools
import logging
import math
import os
from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Annotated, Final

import msgspec

from tbmap.belief import Frame, MassFunction
from tbmap.errors import InvalidMassError, TeamKeyError
from tbmap.fusion.messages import frame_id
from tbmap.patterns import PatternLibrary, default_library

__all__ = [
    "KEY_ENV",
    "MAC_BYTES",
    "PHASES",
    "REASONS",
    "VERSION",
    "BbaMessage",
    "Phase",
    "Received",
    "Verifier",
    "known_frames",
    "load_team_key",
    "sign",
    "step_two_frame",
]

logger = logging.getLogger(__name__)

VERSION: Final = 1
"""The schema version this module writes and accepts."""
MAC_BYTES: Final = 32
"""Length of the HMAC-SHA256 tag after the message."""
KEY_ENV: Final = "TBMAP_TEAM_KEY"
"""The environment variable holding the team key when no key file is given."""
PHASES: Final = 3
"""Message phases per step: oriented (joint), type (step 1), step 2."""


class Phase:
    """The phases of a step's messages (integers on the wire)."""

    ORIENTED: Final = 0
    TYPE: Final = 1
    STEP_TWO: Final = 2


REASONS: Final = (
    "malformed",
    "mac",
    "version",
    "team",
    "robot",
    "frame",
    "mass",
    "duplicate",
    "repeat",
    "stale",
)
"""Why a message is rejected: bytes that do not decode, a MAC that does not verify, an
unknown schema version, another team, a robot id outside the team, an unknown frame or a
phase that does not match its frame, masses that are not a mass function (not finite and
positive, a focal set outside the frame or twice, not summing to 1), an exact copy of a
message already accepted, another message with a sequence number already used, a message
older than the staleness window."""

_U32 = Annotated[int, msgspec.Meta(ge=0, le=2**32 - 1)]
_Mask = Annotated[int, msgspec.Meta(ge=0)]


class BbaMessage(msgspec.Struct, array_like=True, frozen=True):
    """One robot's assignment at one step and phase (a msgpack array on the wire)."""

    version: _U32
    team: str
    robot: _U32
    seq: _U32
    step: _U32
    phase: _U32
    time_s: float
    frame: _U32
    focal: list[tuple[_Mask, float]]


_encoder = msgspec.msgpack.Encoder()
_decoder = msgspec.msgpack.Decoder(BbaMessage)


def load_team_key(
    key_file: str | Path | None = None, *, environ: Mapping[str, str] | None = None
) -> bytes:
    """Return the team key: the contents of ``key_file``, else ``$TBMAP_TEAM_KEY``.

    Trailing whitespace (a final newline) of the file is not part of the key.

    Raises
    ------
    TeamKeyError
        Neither is given, the file cannot be read, or the key is empty.

    Examples
    --------
    >>> load_team_key(environ={"TBMAP_TEAM_KEY": "s3cret"})
    b's3cret'
    >>> load_team_key(environ={})
    Traceback (most recent call last):
    ...
    tbmap.errors.TeamKeyError: no team key: give --key-file or set TBMAP_TEAM_KEY
    """
    environ = os.environ if environ is None else environ
    if key_file is not None:
        try:
            key = Path(key_file).read_bytes().rstrip()
        except OSError as exc:
            msg = f"cannot read the team key file {str(key_file)!r}: {exc.strerror}"
            raise TeamKeyError(msg) from exc
        source = f"key file {str(key_file)!r}"
    elif environ.get(KEY_ENV):
        key = environ[KEY_ENV].encode()
        source = KEY_ENV
    else:
        msg = f"no team key: give --key-file or set {KEY_ENV}"
        raise TeamKeyError(msg)
    if not key:
        msg = f"the team key from {source} is empty"
        raise TeamKeyError(msg)
    return key


def sign(message: BbaMessage, key: bytes) -> bytes:
    """Return the wire bytes of ``message``: its msgpack encoding, then its HMAC-SHA256.

    Examples
    --------
    >>> msg = BbaMessage(VERSION, "red", 0, 0, 0, Phase.TYPE, 1.0, 7, [(31, 1.0)])
    >>> data = sign(msg, b"key")
    >>> len(data) - MAC_BYTES == len(msgspec.msgpack.encode(msg))
    True
    """
    body = _encoder.encode(message)
    return body + hmac.new(key, body, hashlib.sha256).digest()


def step_two_frame(candidates: Iterable[str], *, library: PatternLibrary | None = None) -> Frame:
    """Return the frame of step 2 for ``candidates``, as :func:`~tbmap.evidence.assign_step_two`.

    Examples
    --------
    >>> step_two_frame(["O", "T"])
    Frame(['O:NS', 'O:EW', 'T:NES', 'T:ESW', 'T:NSW', 'T:NEW'])
    """
    library = default_library() if library is None else library
    chosen = list(dict.fromkeys(candidates))
    return Frame([name for t in chosen for name in library.orientations(t)])


def known_frames(
    *, library: PatternLibrary | None = None
) -> dict[int, tuple[frozenset[int], Frame]]:
    """Return every frame a teammate may send on, by frame id, with the phases it may have.

    The oriented frame (phase 0), the type frame (phase 1), and the step-2 frame of every
    ordered choice of candidate types (phase 2; all five types in the library's order give
    the oriented frame itself).

    Examples
    --------
    >>> frames = known_frames()
    >>> len(frames), sorted(frames[frame_id(default_library().frame("oriented"))][0])
    (326, [0, 2])
    """
    library = default_library() if library is None else library
    found: dict[int, tuple[set[int], Frame]] = {}

    def add(frame: Frame, phase: int) -> None:
        found.setdefault(frame_id(frame), (set(), frame))[0].add(phase)

    add(library.frame("oriented"), Phase.ORIENTED)
    types = library.frame("type")
    add(types, Phase.TYPE)
    names = types.elements
    for k in range(1, len(names) + 1):
        for chosen in itertools.permutations(names, k):
            add(step_two_frame(chosen, library=library), Phase.STEP_TWO)
    return {key: (frozenset(phases), frame) for key, (phases, frame) in found.items()}


@functools.cache
def _default_frames() -> Mapping[int, tuple[frozenset[int], Frame]]:
    return MappingProxyType(known_frames())


@dataclass(frozen=True, slots=True)
class Received:
    """A message that passed every check, with its assignment."""

    message: BbaMessage
    mass: MassFunction

    @property
    def robot(self) -> int:
        """The sender's id."""
        return self.message.robot


@dataclass(slots=True)
class Verifier:
    """Check what arrives and count every rejection by reason (:data:`REASONS`).

    Parameters
    ----------
    key : bytes
        The team key.
    team : str
        The team's name; a message of another team is rejected.
    count : int
        Team size: robot ids are ``0 .. count-1``.
    staleness_s : float
        A message whose step time is more than this before the receiver's current time
        (``now_s`` of :meth:`check`) is rejected as stale.

    Examples
    --------
    >>> frame = default_library().frame("type")
    >>> good = BbaMessage(VERSION, "red", 1, 1, 0, Phase.TYPE, 0.0, frame_id(frame), [(31, 1.0)])
    >>> verifier = Verifier(key=b"k", team="red", count=2)
    >>> verifier.check(sign(good, b"k"), now_s=0.0).mass
    MassFunction({{L,O,D,T,X}: 1})
    >>> verifier.check(sign(good, b"wrong"), now_s=0.0) is None, dict(verifier.rejected)
    (True, {'mac': 1})
    """

    key: bytes
    team: str
    count: int
    staleness_s: float = 10.0
    rejected: Counter[str] = field(default_factory=Counter)
    frames: Mapping[int, tuple[frozenset[int], Frame]] = field(default_factory=_default_frames)
    duplicate_of: BbaMessage | None = None
    _seen: dict[tuple[int, int], bytes] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.key:
            msg = "the team key must not be empty"
            raise TeamKeyError(msg)
        if not (math.isfinite(self.staleness_s) and self.staleness_s >= 0.0):
            msg = f"staleness_s must be a non-negative number of seconds, got {self.staleness_s!r}"
            raise ValueError(msg)

    @property
    def total_rejected(self) -> int:
        """How many messages were rejected, all reasons but ``duplicate`` together."""
        return sum(n for reason, n in self.rejected.items() if reason != "duplicate")

    def _reject(self, reason: str, detail: str) -> None:
        self.rejected[reason] += 1
        logger.debug("rejected a message (%s): %s", reason, detail)

    def check(self, data: bytes, *, now_s: float) -> Received | None:
        """Return the message and its assignment, or ``None`` (counted) if it fails a check.

        Parameters
        ----------
        data : bytes
            What arrived.
        now_s : float
            The receiver's current step time, seconds (for the staleness window).

        After a ``duplicate`` rejection, :attr:`duplicate_of` is the (authentic) message
        that came again, else None.
        """
        self.duplicate_of = None
        if not isinstance(data, bytes | bytearray | memoryview) or len(data) <= MAC_BYTES:
            self._reject("malformed", "too short for a signed message")
            return None
        raw = bytes(data)
        body, tag = raw[:-MAC_BYTES], raw[-MAC_BYTES:]
        if not hmac.compare_digest(hmac.new(self.key, body, hashlib.sha256).digest(), tag):
            self._reject("mac", "the HMAC does not verify under the team key")
            return None
        try:
            message = _decoder.decode(body)
        except (msgspec.DecodeError, msgspec.ValidationError) as exc:
            self._reject("malformed", str(exc))
            return None
        return self._check_message(message, tag, now_s)

    def _check_message(self, message: BbaMessage, tag: bytes, now_s: float) -> Received | None:
        if message.version != VERSION:
            self._reject("version", f"version {message.version}, expected {VERSION}")
            return None
        if message.team != self.team:
            self._reject("team", f"team {message.team!r}, expected {self.team!r}")
            return None
        if message.robot >= self.count:
            self._reject("robot", f"robot {message.robot} outside 0..{self.count - 1}")
            return None
        known = self.frames.get(message.frame)
        if known is None or message.phase not in known[0]:
            self._reject("frame", f"frame id {message.frame:#010x} in phase {message.phase}")
            return None
        mass = self._mass(message, known[1])
        if mass is None:
            return None
        key = (message.robot, message.seq)
        previous = self._seen.get(key)
        if previous is not None:
            if previous == tag:
                self._reject("duplicate", f"robot {message.robot} seq {message.seq} again")
                self.duplicate_of = message
            else:
                self._reject("repeat", f"robot {message.robot} reused seq {message.seq}")
            return None
        if not math.isfinite(message.time_s) or message.time_s < now_s - self.staleness_s:
            self._reject("stale", f"step time {message.time_s} s at {now_s} s")
            return None
        self._seen[key] = tag
        return Received(message, mass)

    def _mass(self, message: BbaMessage, frame: Frame) -> MassFunction | None:
        masses: dict[int, float] = {}
        for mask, value in message.focal:
            if mask > frame.full or mask in masses or not math.isfinite(value) or value <= 0.0:
                self._reject("mass", f"focal set {mask} = {value!r}")
                return None
            masses[mask] = value
        try:
            return MassFunction(frame, masses)
        except InvalidMassError as exc:
            self._reject("mass", str(exc))
            return None
