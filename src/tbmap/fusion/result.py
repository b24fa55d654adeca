"""What a fusion run returns, and the per-round error bookkeeping shared by the strategies."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np
from numpy.typing import NDArray

from tbmap.belief import Frame, MassFunction, conjunctive

__all__ = ["FusionResult"]


def _read_only(array: NDArray[np.generic]) -> NDArray[np.generic]:
    copy = np.array(array, copy=True)
    copy.flags.writeable = False
    return copy


@dataclass(frozen=True, slots=True)
class FusionResult:
    """The outcome of :func:`~tbmap.fusion.fuse` over a team of N robots.

    Attributes
    ----------
    strategy : str
        ``"broadcast"``, ``"flooding"`` or ``"consensus"``.
    per_robot : tuple of MassFunction, length N
        Each robot's combined assignment, in the order of the assignments given.
    reference : MassFunction
        The centralised conjunctive combination of all N assignments.
    rounds : int
        Communication rounds run.
    bytes_sent : ndarray of int64, shape (N,)
        Encoded bytes each robot transmitted (one radio transmission reaches all its
        neighbours; a relay or a retry is sent again and counted again).
    messages_sent : ndarray of int64, shape (N,)
        Transmissions per robot.
    bytes_by_round : ndarray of int64, shape (rounds + 1,)
        The team's bytes sent in each round (entry 0, before any round, is 0).
    error_by_round : ndarray of float64, shape (rounds + 1, N)
        Row ``r`` holds each robot's max absolute mass difference to :attr:`reference`
        after round ``r``; row 0 is before any communication (own assignment only).
    heard : tuple of frozenset of int, length N
        The robots whose assignments each robot's result includes.
    rejected : ndarray of int64, shape (N,)
        Messages each robot received and rejected (malformed, foreign frame, unknown or
        non-neighbouring sender, stale) — never combined.
    """

    strategy: str
    per_robot: tuple[MassFunction, ...]
    reference: MassFunction
    rounds: int
    bytes_sent: NDArray[np.int64]
    messages_sent: NDArray[np.int64]
    bytes_by_round: NDArray[np.int64]
    error_by_round: NDArray[np.float64]
    heard: tuple[frozenset[int], ...]
    rejected: NDArray[np.int64]

    def __post_init__(self) -> None:
        n = len(self.per_robot)
        if self.bytes_sent.shape != (n,) or self.rejected.shape != (n,) or len(self.heard) != n:
            msg = "per-robot fields of a FusionResult must all have one entry per robot"
            raise ValueError(msg)
        if self.error_by_round.shape != (self.rounds + 1, n):
            msg = f"error_by_round must have shape ({self.rounds + 1}, {n})"
            raise ValueError(msg)
        if self.bytes_by_round.shape != (self.rounds + 1,):
            msg = f"bytes_by_round must have shape ({self.rounds + 1},)"
            raise ValueError(msg)
        for name in ("bytes_sent", "messages_sent", "bytes_by_round", "error_by_round", "rejected"):
            object.__setattr__(self, name, _read_only(getattr(self, name)))

    @property
    def all_heard(self) -> bool:
        """Whether every robot's result includes every robot's assignment."""
        n = len(self.per_robot)
        return all(len(h) == n for h in self.heard)

    @property
    def max_error(self) -> float:
        """The largest error of any robot after the last round."""
        return float(self.error_by_round[-1].max())

    def rounds_to(self, tol: float) -> int | None:
        """Return the first round after which every robot's error is at most ``tol``.

        None when no round reached it.
        """
        below = np.flatnonzero(self.error_by_round.max(axis=1) <= tol)
        return int(below[0]) if below.size else None

    def bytes_to(self, tol: float) -> int | None:
        """Return the team's total bytes sent up to :meth:`rounds_to` ``tol``; None if never."""
        r = self.rounds_to(tol)
        return None if r is None else int(self.bytes_by_round[: r + 1].sum())


class ErrorTracker:
    """Each robot's error against the centralised and its component's combination."""

    def __init__(
        self, assignments: Sequence[MassFunction], graph: nx.Graph, *, enabled: bool = True
    ) -> None:
        frame = assignments[0].frame
        self.frame: Frame = frame
        self.enabled = enabled
        self.reference = conjunctive(*assignments)
        count = len(assignments)
        self.rows: list[NDArray[np.float64]] = []
        self.component = np.zeros(count, dtype=np.int64)
        self.members: list[list[int]] = []
        for c, nodes in enumerate(sorted(nx.connected_components(graph), key=min)):
            members = sorted(nodes)
            self.members.append(members)
            self.component[members] = c
        self._local = np.zeros(count)
        if not enabled:  # errors are NaN: nothing dense is computed
            return
        self.reference_dense = self.reference.to_dense()
        self.component_dense = np.stack(
            [
                self.reference_dense
                if len(members) == count
                else conjunctive(*(assignments[i] for i in members)).to_dense()
                for members in self.members
            ]
        )

    def record(self, masses: NDArray[np.float64], rows: NDArray[np.int64] | None = None) -> float:
        """Record the errors of the dense (N, 2**n) masses; return the worst component error.

        When ``rows`` is given, only those robots changed: ``masses`` holds their rows.
        A disabled tracker records a row of NaN and returns NaN.
        """
        if not self.enabled:
            self.rows.append(np.full(self.component.shape[0], np.nan))
            return math.nan
        if rows is None:
            error = np.abs(masses - self.reference_dense).max(axis=1)
            if len(self.members) == 1:  # connected: the component's combination is the team's
                local = error
            else:
                local = np.abs(masses - self.component_dense[self.component]).max(axis=1)
            self._local = local
        else:
            error = self.rows[-1].copy()
            local = self._local.copy()
            if rows.size:
                error[rows] = np.abs(masses - self.reference_dense).max(axis=1)
                local[rows] = np.abs(masses - self.component_dense[self.component[rows]]).max(
                    axis=1
                )
            self._local = local
        self.rows.append(error)
        return float(local.max()) if local.size else 0.0

    def errors(self) -> NDArray[np.float64]:
        """Return the recorded errors, shape (rounds + 1, N)."""
        return np.stack(self.rows)
