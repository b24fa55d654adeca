"""One entry point for every log format: :func:`read_log`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from tbmap.errors import ScanError
from tbmap.io.carmen import DEFAULT_MAX_RANGE_M, read_carmen
from tbmap.io.rosbag import read_rosbag
from tbmap.scan import Scan

__all__ = ["LogFormat", "LogScans", "guess_format", "read_log"]

LogFormat = Literal["carmen", "rosbag"]


@dataclass(frozen=True, slots=True)
class LogScans:
    """The scans of a log, its format and the reader's one-line report."""

    format: LogFormat
    scans: tuple[Scan, ...]
    report: str


def guess_format(path: str | Path) -> LogFormat:
    """Return ``"rosbag"`` for a directory, a ``.db3`` or an ``.mcap`` file, else ``"carmen"``.

    Examples
    --------
    >>> guess_format("run.mcap"), guess_format("intel.log.gz")
    ('rosbag', 'carmen')
    """
    path = Path(path)
    return "rosbag" if path.is_dir() or path.suffix in (".db3", ".mcap") else "carmen"


def read_log(
    path: str | Path,
    *,
    format: LogFormat | None = None,
    max_range_m: float = DEFAULT_MAX_RANGE_M,
) -> LogScans:
    """Read the scans of a CARMEN log or a ROS 2 bag.

    Parameters
    ----------
    path : str or Path
        The log.
    format : {"carmen", "rosbag"}, optional
        Default: :func:`guess_format`.
    max_range_m : float
        CARMEN readings at or beyond it are "no return" (a bag says its own).

    Returns
    -------
    LogScans

    Raises
    ------
    ScanError
        An unknown format or an unreadable log.
    """
    fmt = guess_format(path) if format is None else format
    if fmt == "rosbag":
        bag = read_rosbag(path)
        return LogScans("rosbag", bag.scans, bag.report.summary())
    if fmt == "carmen":
        log = read_carmen(path, max_range_m=max_range_m)
        return LogScans("carmen", log.scans, log.report.summary())
    msg = f"format must be 'carmen' or 'rosbag', got {format!r}"
    raise ScanError(msg)
