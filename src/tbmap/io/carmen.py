"""Read CARMEN laser logs (``FLASER`` and ``ODOM`` lines) into :class:`~tbmap.scan.Scan` records.

A CARMEN log is text, one message a line, fields separated by spaces; the file may be
gzip-compressed (recognised by its magic bytes, not its name). Two messages matter:

``FLASER n r_1 ... r_n x y theta odom_x odom_y odom_theta ipc_timestamp hostname logger_timestamp``
    A front laser scan: ``n`` ranges in metres, beam ``i`` at
    ``-90 deg + i * 180 / n deg`` from the robot's heading, then the laser pose and the
    odometry pose (metres, radians) and the timestamps.
``ODOM x y theta tv rv accel ipc_timestamp hostname logger_timestamp``
    An odometry reading.

Every other line (``PARAM``, ``SYNC``, ``NEFF``, ``RLASER``, ..., comments starting with
``#``, blank lines) is skipped and counted. A reading at or beyond ``max_range_m`` is
"no return", one at or below ``min_range_m`` or not finite is invalid: both become
``valid=False`` with range ``+inf`` and are counted apart. A line that cannot be read
(wrong field count, a word where a number belongs, a non-finite pose) is *malformed*:
it is skipped and reported with its line number in :class:`CarmenReport` — or, with
``strict=True``, it raises :class:`~tbmap.errors.ScanError`.
"""

from __future__ import annotations

import gzip
import logging
import math
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Literal

import numpy as np
from numpy.typing import NDArray

from tbmap.errors import ScanError
from tbmap.scan import Pose, Scan

__all__ = [
    "DEFAULT_MAX_RANGE_M",
    "CarmenLog",
    "CarmenReport",
    "MalformedLine",
    "Odometry",
    "carmen_beam_angles",
    "open_text",
    "parse_carmen",
    "read_carmen",
]

logger = logging.getLogger(__name__)
logger.addHandler(logging.NullHandler())

#: Readings at or beyond this range are "no return": the SICK lasers of the shared logs
#: report about 81.8-81.9 m there; no wall of an office is 80 m away.
DEFAULT_MAX_RANGE_M = 80.0
#: At most this many malformed lines are kept in a report (all are counted).
MAX_REPORTED_LINES = 100

_GZIP_MAGIC = b"\x1f\x8b"
# After the ranges, FLASER has 6 pose values and ipc_timestamp, then hostname and
# logger_timestamp in the format of the shared logs (older CARMEN logs lack the last two).
_FLASER_TAILS = (9, 7)
# ODOM: x y theta tv rv accel ipc_timestamp [hostname logger_timestamp]
_ODOM_FIELDS = (9, 7)


@dataclass(frozen=True, slots=True)
class MalformedLine:
    """One line of a log that could not be read.

    Attributes
    ----------
    line_number : int
        1-based number of the line in its file.
    reason : str
        What is wrong with it.
    """

    line_number: int
    reason: str

    def __str__(self) -> str:
        return f"line {self.line_number}: {self.reason}"


@dataclass(frozen=True, slots=True)
class Odometry:
    """One ``ODOM`` message: pose (metres, radians, log frame), velocities, time.

    Attributes
    ----------
    time_s : float
        The message's ``ipc_timestamp``, seconds.
    pose : Pose
        Odometry pose.
    speed_m_s, turn_rate_rad_s : float
        Translational and rotational velocity.
    """

    time_s: float
    pose: Pose
    speed_m_s: float
    turn_rate_rad_s: float


@dataclass(frozen=True, slots=True)
class CarmenReport:
    """What a CARMEN reader met: counts of lines and readings, and the malformed lines.

    Attributes
    ----------
    source : str
        The file's path, or ``"<lines>"`` for parsed text.
    lines : int
        Lines read.
    scans, odometry : int
        ``FLASER`` and ``ODOM`` messages read.
    skipped : dict of str to int
        Lines skipped, by their first word (``PARAM``, ``NEFF``, ...; ``#`` for comments,
        ``""`` for blank lines).
    readings : int
        Range readings in the scans read.
    max_range_readings : int
        Readings at or beyond the maximum range ("no return").
    invalid_readings : int
        Readings at or below the minimum range, or not finite.
    n_malformed : int
        Malformed lines (all of them).
    malformed : tuple of MalformedLine
        The first :data:`MAX_REPORTED_LINES` malformed lines.
    """

    source: str
    lines: int
    scans: int
    odometry: int
    skipped: dict[str, int]
    readings: int
    max_range_readings: int
    invalid_readings: int
    n_malformed: int
    malformed: tuple[MalformedLine, ...] = field(default_factory=tuple)

    @property
    def ok(self) -> bool:
        """True when no line was malformed."""
        return self.n_malformed == 0

    def summary(self) -> str:
        """Return a one-line summary, e.g. for a log message."""
        text = (
            f"{self.source}: {self.lines} lines, {self.scans} scans, {self.odometry} odometry, "
            f"{self.readings} readings ({self.max_range_readings} no return, "
            f"{self.invalid_readings} invalid), {self.n_malformed} malformed"
        )
        if self.malformed:
            text += f" (first: {self.malformed[0]})"
        return text


@dataclass(frozen=True, slots=True)
class CarmenLog:
    """The readable content of a CARMEN log.

    Attributes
    ----------
    scans : tuple of Scan
        One record per ``FLASER`` line, in file order; robot 0.
    odometry : tuple of Odometry
        One record per ``ODOM`` line, in file order.
    report : CarmenReport
        Counts and malformed lines.
    """

    scans: tuple[Scan, ...]
    odometry: tuple[Odometry, ...]
    report: CarmenReport


def carmen_beam_angles(n: int) -> NDArray[np.float64]:
    """Return the body-frame angles of a CARMEN ``FLASER`` scan of ``n`` beams.

    Beam ``i`` points at ``-90 deg + i * 180 / n deg`` from the robot's heading.

    Parameters
    ----------
    n : int
        Number of beams, positive.

    Returns
    -------
    ndarray, shape (n,), radians, counter-clockwise from the heading

    Examples
    --------
    >>> np.degrees(carmen_beam_angles(4)).tolist()
    [-90.0, -45.0, 0.0, 45.0]
    """
    if n <= 0:
        msg = f"n must be positive, got {n}"
        raise ScanError(msg)
    angles: NDArray[np.float64] = np.radians(-90.0 + np.arange(n) * (180.0 / n))
    return angles


def open_text(path: str | Path) -> IO[str]:
    """Open a text file for reading, gunzipping it when it starts with gzip's magic bytes.

    Parameters
    ----------
    path : str or Path
        The file; its name does not matter, only its first two bytes.

    Returns
    -------
    text stream
        Decoded as UTF-8 (undecodable bytes replaced, so they show up as malformed lines).
    """
    path = Path(path)
    with path.open("rb") as raw:
        magic = raw.read(2)
    if magic == _GZIP_MAGIC:
        return gzip.open(path, "rt", encoding="utf-8", errors="replace")
    return path.open("r", encoding="utf-8", errors="replace")


class _Malformed(Exception):
    """Internal: a line that cannot be read, with the reason."""


def _floats(words: list[str], what: str) -> list[float]:
    try:
        return [float(word) for word in words]
    except ValueError as exc:
        msg = f"{what}: {exc}"
        raise _Malformed(msg) from None


def _pose(values: list[float], what: str) -> Pose:
    if not all(math.isfinite(v) for v in values):
        msg = f"{what} is not finite: {values}"
        raise _Malformed(msg)
    return Pose(values[0], values[1], values[2])


class _Parser:
    """Parses lines one at a time, counting what it meets."""

    def __init__(
        self,
        *,
        source: str,
        max_range_m: float,
        min_range_m: float,
        pose: Literal["laser", "odometry"],
        strict: bool,
    ) -> None:
        if not (math.isfinite(max_range_m) and max_range_m > 0.0):
            msg = f"max_range_m must be positive and finite, got {max_range_m!r}"
            raise ScanError(msg)
        if not (math.isfinite(min_range_m) and 0.0 <= min_range_m < max_range_m):
            msg = f"min_range_m must be in [0, max_range_m), got {min_range_m!r}"
            raise ScanError(msg)
        if pose not in ("laser", "odometry"):
            msg = f"pose must be 'laser' or 'odometry', got {pose!r}"
            raise ScanError(msg)
        self.source = source
        self.max_range_m = max_range_m
        self.min_range_m = min_range_m
        self.pose_offset = 0 if pose == "laser" else 3
        self.strict = strict
        self.lines = 0
        self.skipped: Counter[str] = Counter()
        self.readings = 0
        self.max_range = 0
        self.invalid = 0
        self.n_malformed = 0
        self.malformed: list[MalformedLine] = []
        self.scans: list[Scan] = []
        self.odometry: list[Odometry] = []
        self._angles: dict[int, NDArray[np.float64]] = {}

    def feed(self, line_number: int, line: str) -> None:
        self.lines += 1
        words = line.split()
        if not words:
            self.skipped[""] += 1
            return
        kind = words[0]
        if kind.startswith("#"):
            self.skipped["#"] += 1
            return
        try:
            if kind == "FLASER":
                self._flaser(words)
            elif kind == "ODOM":
                self._odom(words)
            else:
                self.skipped[kind] += 1
        except _Malformed as exc:
            self._report(line_number, f"{kind}: {exc}")

    def _report(self, line_number: int, reason: str) -> None:
        bad = MalformedLine(line_number, reason)
        if self.strict:
            msg = f"{self.source}: {bad}"
            raise ScanError(msg)
        self.n_malformed += 1
        if len(self.malformed) < MAX_REPORTED_LINES:
            self.malformed.append(bad)
        logger.debug("%s: skipped malformed %s", self.source, bad)

    def _flaser(self, words: list[str]) -> None:
        if len(words) < 2:
            raise _Malformed("no beam count")
        try:
            n = int(words[1])
        except ValueError:
            msg = f"beam count {words[1]!r} is not an integer"
            raise _Malformed(msg) from None
        if n <= 0:
            msg = f"beam count {n} is not positive"
            raise _Malformed(msg)
        tail = len(words) - 2 - n
        if tail not in _FLASER_TAILS:
            expected = " or ".join(str(n + 2 + t) for t in _FLASER_TAILS)
            msg = f"{len(words)} fields for {n} beams, expected {expected}"
            raise _Malformed(msg)
        ranges = np.array(_floats(words[2 : 2 + n], "range"), dtype=np.float64)
        rest = _floats(words[2 + n : 2 + n + 7], "pose or timestamp")
        pose = _pose(rest[self.pose_offset : self.pose_offset + 3], "pose")
        time_s = rest[6]
        if not math.isfinite(time_s):
            msg = f"timestamp {time_s} is not finite"
            raise _Malformed(msg)
        with np.errstate(invalid="ignore"):
            no_return = ranges >= self.max_range_m
            invalid = ~np.isfinite(ranges) | (ranges <= self.min_range_m)
        no_return &= ~invalid
        valid = ~(no_return | invalid)
        self.readings += n
        self.max_range += int(no_return.sum())
        self.invalid += int(invalid.sum())
        angles = self._angles.get(n)
        if angles is None:
            angles = self._angles.setdefault(n, carmen_beam_angles(n))
        self.scans.append(Scan(time_s, pose, angles, np.where(valid, ranges, np.inf), valid))

    def _odom(self, words: list[str]) -> None:
        fields = len(words) - 1
        if fields not in _ODOM_FIELDS:
            expected = " or ".join(str(f + 1) for f in _ODOM_FIELDS)
            msg = f"{len(words)} fields, expected {expected}"
            raise _Malformed(msg)
        values = _floats(words[1:7], "odometry") + _floats(words[7:8], "timestamp")
        pose = _pose(values[0:3], "pose")
        if not all(math.isfinite(v) for v in values[3:]):
            msg = f"velocity or timestamp is not finite: {values[3:]}"
            raise _Malformed(msg)
        self.odometry.append(Odometry(values[6], pose, values[3], values[4]))

    def result(self) -> CarmenLog:
        report = CarmenReport(
            source=self.source,
            lines=self.lines,
            scans=len(self.scans),
            odometry=len(self.odometry),
            skipped=dict(self.skipped),
            readings=self.readings,
            max_range_readings=self.max_range,
            invalid_readings=self.invalid,
            n_malformed=self.n_malformed,
            malformed=tuple(self.malformed),
        )
        if report.n_malformed:
            logger.info("%s", report.summary())
        return CarmenLog(tuple(self.scans), tuple(self.odometry), report)


def _lines(lines: Iterable[str] | str) -> Iterator[str]:
    if isinstance(lines, str):
        return iter(lines.splitlines())
    return iter(lines)


def parse_carmen(
    lines: Iterable[str] | str,
    *,
    max_range_m: float = DEFAULT_MAX_RANGE_M,
    min_range_m: float = 0.0,
    pose: Literal["laser", "odometry"] = "laser",
    strict: bool = False,
    max_scans: int | None = None,
    source: str = "<lines>",
) -> CarmenLog:
    """Parse the lines of a CARMEN log.

    Parameters
    ----------
    lines : iterable of str, or str
        The log's lines (a string is split into lines).
    max_range_m : float
        Readings at or beyond it are "no return" (``valid=False``, range ``+inf``).
    min_range_m : float
        Readings at or below it (and non-finite ones) are invalid.
    pose : {"laser", "odometry"}
        Which pose triple of ``FLASER`` becomes the scan's pose (in the corrected logs
        both hold the corrected pose).
    strict : bool
        Raise :class:`~tbmap.errors.ScanError` at the first malformed line instead of
        skipping and reporting it.
    max_scans : int, optional
        Stop after this many scans (the report then counts the lines read so far).
    source : str
        Name of the input in messages.

    Returns
    -------
    CarmenLog

    Raises
    ------
    ScanError
        On bad arguments, or on a malformed line when ``strict``.

    Examples
    --------
    >>> log = parse_carmen('''# a comment
    ... FLASER 4 1.0 2.0 81.9 0.5 1.0 2.0 0.0 1.0 2.0 0.0 10.0 host 10.0
    ... FLASER 4 1.0 oops 1.0 1.0 1.0 2.0 0.0 1.0 2.0 0.0 10.5 host 10.5
    ... ODOM 1.0 2.0 0.0 0.1 0.0 0.0 10.2 host 10.2''')
    >>> scan = log.scans[0]
    >>> scan.valid.tolist(), scan.ranges_m.tolist()
    ([True, True, False, True], [1.0, 2.0, inf, 0.5])
    >>> log.report.max_range_readings, log.report.skipped
    (1, {'#': 1})
    >>> print(log.report.malformed[0])
    line 3: FLASER: range: could not convert string to float: 'oops'
    """
    if max_scans is not None and max_scans < 0:
        msg = f"max_scans must be non-negative, got {max_scans}"
        raise ScanError(msg)
    parser = _Parser(
        source=source,
        max_range_m=max_range_m,
        min_range_m=min_range_m,
        pose=pose,
        strict=strict,
    )
    for number, line in enumerate(_lines(lines), start=1):
        if max_scans is not None and len(parser.scans) >= max_scans:
            break
        parser.feed(number, line)
    return parser.result()


def read_carmen(
    path: str | Path,
    *,
    max_range_m: float = DEFAULT_MAX_RANGE_M,
    min_range_m: float = 0.0,
    pose: Literal["laser", "odometry"] = "laser",
    strict: bool = False,
    max_scans: int | None = None,
) -> CarmenLog:
    """Read a CARMEN log file, gzip-compressed or plain.

    Parameters
    ----------
    path : str or Path
        The log; compression is recognised by the file's magic bytes.
    max_range_m, min_range_m, pose, strict, max_scans
        As in :func:`parse_carmen`.

    Returns
    -------
    CarmenLog

    Raises
    ------
    ScanError
        When the file is not a readable text log, holds no ``FLASER`` line, or (``strict``)
        has a malformed line.
    FileNotFoundError
        When the file does not exist.
    """
    path = Path(path)
    try:
        with open_text(path) as stream:
            log = parse_carmen(
                stream,
                max_range_m=max_range_m,
                min_range_m=min_range_m,
                pose=pose,
                strict=strict,
                max_scans=max_scans,
                source=str(path),
            )
    except (gzip.BadGzipFile, EOFError) as exc:
        msg = f"{path}: not a readable gzip file: {exc}"
        raise ScanError(msg) from exc
    if not log.scans and max_scans != 0:
        msg = f"{path}: no FLASER line in {log.report.lines} lines ({log.report.summary()})"
        raise ScanError(msg)
    return log
