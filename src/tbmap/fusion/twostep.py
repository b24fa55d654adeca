"""The paper's two-step procedure over the network (section IV-E), with its bytes counted.

Step 1: the team fuses its assignments on the 5-element type frame. Step 2: each robot
turns its step-1 combination and its own observation into an assignment on the oriented
patterns of the candidate types only (a frame of a few elements instead of 15), and the
team fuses those. The step-2 assignment is the caller's function, so this module needs no
particular evidence model: ``step_two(robot, combined_type_assignment) -> MassFunction``.

Robots whose step-1 results lead to different candidate frames (a disconnected graph,
lossy links) cannot combine their step-2 assignments; each group of robots that share a
step-2 frame fuses on the links among them (a message across groups would be rejected by
its frame id).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import networkx as nx
import numpy as np
from numpy.typing import NDArray

from tbmap.belief import Frame, MassFunction
from tbmap.errors import NetworkError
from tbmap.evidence import Observation, assign_step_two, candidate_types
from tbmap.fusion.consensus import TeamSize
from tbmap.fusion.network import check_graph
from tbmap.fusion.result import FusionResult
from tbmap.fusion.strategies import Strategy, fuse

__all__ = ["StepTwo", "TwoStepResult", "evidence_step_two", "fuse_two_step"]

StepTwo = Callable[[int, MassFunction], MassFunction | None]
"""``step_two(robot, type_combination)``: that robot's step-2 assignment, or None.

None means the robot takes no part in step 2 (step 1 left it no candidate type)."""


def evidence_step_two(observations: Sequence[Observation], **evidence: Any) -> StepTwo:
    """Return the step-2 function of :mod:`tbmap.evidence` for the robots' observations.

    Robot i's step-2 assignment is ``assign_step_two(observations[i], candidate_types(m))``
    where m is its step-1 combination; a robot left with no candidate (total conflict)
    sits step 2 out.

    Parameters
    ----------
    observations : sequence of Observation
        One per robot (labels, or perception's extractions).
    **evidence
        Passed to :func:`~tbmap.evidence.assign_step_two` (``eta``, ``zeta``, ...).

    Examples
    --------
    >>> from tbmap.evidence import assign
    >>> seen = ["W_W", "W_E"]
    >>> types = [assign(o, frame="type") for o in seen]
    >>> result = fuse_two_step(types, evidence_step_two(seen), nx.complete_graph(2))
    >>> print(result.per_robot[0].format(3))
    {O:NS}=0.81;{O:NS,T:NES}=0.09;{O:NS,T:NSW}=0.09;{O:NS,O:EW,T:NES,T:ESW,T:NSW,T:NEW}=0.01
    """

    def build(robot: int, combined: MassFunction) -> MassFunction | None:
        candidates = candidate_types(combined)
        if not candidates:
            return None
        return assign_step_two(observations[robot], candidates, **evidence)

    return build


@dataclass(frozen=True, slots=True)
class TwoStepResult:
    """The outcome of :func:`fuse_two_step`.

    Attributes
    ----------
    first : FusionResult
        Step 1, on the type frame.
    second : tuple of FusionResult
        Step 2, one run per group of robots sharing a step-2 frame (one group when all
        robots agree on the candidates); robot ids inside a run are positions in the group.
    groups : tuple of tuple of int
        The robots of each step-2 run.
    per_robot : tuple of MassFunction or None
        Each robot's step-2 combination, in robot order; None for a robot whose
        ``step_two`` returned None.
    bytes_sent : ndarray of int64, shape (N,)
        Bytes each robot sent over both steps.
    """

    first: FusionResult
    second: tuple[FusionResult, ...]
    groups: tuple[tuple[int, ...], ...]
    per_robot: tuple[MassFunction | None, ...]
    bytes_sent: NDArray[np.int64]

    def __post_init__(self) -> None:
        copy = np.array(self.bytes_sent, dtype=np.int64)
        copy.flags.writeable = False
        object.__setattr__(self, "bytes_sent", copy)

    @property
    def rounds(self) -> int:
        """Rounds of step 1 plus the longest step-2 run (the groups run side by side)."""
        return self.first.rounds + max((s.rounds for s in self.second), default=0)

    @property
    def total_bytes(self) -> int:
        """The team's bytes over both steps."""
        return int(self.bytes_sent.sum())


def fuse_two_step(
    type_assignments: Sequence[MassFunction],
    step_two: StepTwo,
    graph: nx.Graph,
    *,
    strategy: Strategy = "broadcast",
    rounds: int | None = None,
    tol: float = 1e-9,
    loss: float = 0.0,
    rng: np.random.Generator | int | None = None,
    team_size: TeamSize = "known",
    track_error: bool = True,
) -> TwoStepResult:
    """Fuse on the type frame, then on the orientations of the candidates only.

    Parameters
    ----------
    type_assignments : sequence of MassFunction, length N
        Each robot's assignment on the type frame.
    step_two : callable (robot, MassFunction) -> MassFunction or None
        Given a robot and its step-1 combination, that robot's step-2 assignment (on the
        frame of the candidates' orientations), or None to sit step 2 out. With
        :mod:`tbmap.evidence`: ``lambda i, m: assign_step_two(observations[i],
        candidate_types(m))``.
    graph, strategy, rounds, tol, loss, rng, team_size, track_error
        As for :func:`~tbmap.fusion.fuse`, used by both steps (``rounds`` for each).

    Examples
    --------
    >>> from tbmap.belief import Frame
    >>> types = Frame(["L", "O", "D", "T", "X"])
    >>> wall = MassFunction(types, {("O", "T"): 0.9, types.full: 0.1})
    >>> oriented = Frame(["O:NS", "T:ESW", "T:NSW"])
    >>> west = MassFunction(oriented, {("O:NS", "T:NSW"): 0.9, oriented.full: 0.1})
    >>> east = MassFunction(oriented, {("O:NS", "T:ESW"): 0.9, oriented.full: 0.1})
    >>> result = fuse_two_step([wall, wall], lambda i, m: [west, east][i], nx.complete_graph(2))
    >>> print(result.per_robot[0].format())
    {O:NS}=0.81;{O:NS,T:ESW}=0.09;{O:NS,T:NSW}=0.09;{O:NS,T:ESW,T:NSW}=0.01
    """
    count = len(type_assignments)
    graph = check_graph(graph, count)
    seeds = np.random.default_rng(rng).spawn(2)

    def run(
        masses: Sequence[MassFunction], links: nx.Graph, seed: np.random.Generator
    ) -> FusionResult:
        return fuse(
            masses,
            links,
            strategy=strategy,
            rounds=rounds,
            tol=tol,
            loss=loss,
            rng=seed,
            team_size=team_size,
            track_error=track_error,
        )

    first = run(type_assignments, graph, seeds[0])
    oriented: list[MassFunction | None] = []
    for i in range(count):
        m = step_two(i, first.per_robot[i])
        if m is not None and not isinstance(m, MassFunction):
            msg = (
                f"step_two must return a MassFunction or None, got {type(m).__name__} for robot {i}"
            )
            raise NetworkError(msg)
        oriented.append(m)
    by_frame: dict[Frame, list[int]] = {}
    for i, m in enumerate(oriented):
        if m is not None:
            by_frame.setdefault(m.frame, []).append(i)
    groups = tuple(tuple(g) for g in sorted(by_frame.values(), key=min))
    second_seeds = seeds[1].spawn(len(groups))
    second: list[FusionResult] = []
    per_robot: list[MassFunction | None] = [None] * count
    bytes_sent = first.bytes_sent.astype(np.int64).copy()
    for group, seed in zip(groups, second_seeds, strict=True):
        sub = nx.relabel_nodes(graph.subgraph(group), {r: k for k, r in enumerate(group)})
        step = run([m for i in group if (m := oriented[i]) is not None], sub, seed)
        second.append(step)
        for k, i in enumerate(group):
            per_robot[i] = step.per_robot[k]
            bytes_sent[i] += step.bytes_sent[k]
    return TwoStepResult(
        first=first,
        second=tuple(second),
        groups=groups,
        per_robot=tuple(per_robot),
        bytes_sent=bytes_sent,
    )
