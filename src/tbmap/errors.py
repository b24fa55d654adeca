"""The exceptions of tbmap: one root, :class:`TbmapError`, and a subclass per kind of fault.

Every error that a user's input can cause is a subclass of :class:`TbmapError`; the CLI
turns it into one line on stderr and exit code 2. Subclasses also derive from the builtin
exception that fits (``ValueError`` for bad values), so callers can catch either.
"""

from __future__ import annotations

__all__ = [
    "DependencyError",
    "EvidenceError",
    "FrameMismatchError",
    "InvalidFrameError",
    "InvalidMassError",
    "MessageError",
    "NetworkError",
    "PatternError",
    "PerceptionError",
    "ScanError",
    "ScenarioError",
    "SweepError",
    "TbmapError",
    "TeamKeyError",
    "TotalConflictError",
]


class TbmapError(Exception):
    """Root of every error tbmap raises on purpose."""


class InvalidFrameError(TbmapError, ValueError):
    """A frame of discernment with bad, duplicate or too many element names."""


class InvalidMassError(TbmapError, ValueError):
    """Masses that are negative, not finite, not summing to 1, or outside the frame."""


class FrameMismatchError(TbmapError, ValueError):
    """Mass functions on different frames were given to one operation."""


class TotalConflictError(TbmapError, ArithmeticError):
    """Normalisation was asked of a mass function whose conflict m(empty) is 1."""


class PatternError(TbmapError, ValueError):
    """An unknown atomic label, a malformed pattern library, or one breaking property (1)."""


class ScenarioError(TbmapError, ValueError):
    """A scenario file that cannot be loaded: its path, the key and what is wrong."""


class ScanError(TbmapError, ValueError):
    """Range readings with inconsistent shapes or values, or an unreadable log."""


class MessageError(TbmapError, ValueError):
    """A fusion message that is malformed, foreign or fails its checks."""


class EvidenceError(TbmapError, ValueError):
    """Bad evidence parameters (eta, zeta, quality) or observations that cannot be read."""


class PerceptionError(TbmapError, ValueError):
    """Perception parameters out of range, or points and scans of the wrong shape."""


class NetworkError(TbmapError, ValueError):
    """A communication graph that does not fit the team, or a fusion run set up wrongly."""


class SweepError(TbmapError, ValueError):
    """A Monte-Carlo sweep set up wrongly: a bad ``--param``, team size, seed count or cluster."""


class TeamKeyError(TbmapError, ValueError):
    """No team key (neither ``--key-file`` nor ``TBMAP_TEAM_KEY``), or an unreadable one."""


class DependencyError(TbmapError, ImportError):
    """An optional dependency (an extra such as ``ros``) that a feature needs is missing."""
