"""Decision from a team's assignments: pignistic arg-max, joint and two-step procedures.

"Combine" and "decide" are separate so that fusion over a network can combine the
assignments its own way and then call the deciding half:

- joint (SPEC section 8): every robot assigns on the 15-element oriented frame, the team
  combines (eq. 4), :func:`joint_decision` decides;
- two-step (paper section IV-E): step 1 assigns and combines on the type frame and
  :func:`candidate_types` keeps the types at the top of the pignistic probability (the
  ambiguity step 1 cannot resolve, e.g. {O, T} in a corridor); step 2 has every robot
  assign on a frame of the candidates' orientations only
  (:func:`~tbmap.evidence.assign_step_two`), the team combines again and
  :func:`two_step_decision` decides. The conjunctive rule keeps the types whose
  orientations the robots agree on: a type whose orientation they disagree on loses its
  mass, and that loss is reported as the type's orientation conflict.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Literal

from tbmap.belief import MassFunction, conjunctive, pignistic
from tbmap.errors import FrameMismatchError
from tbmap.evidence.assignment import (
    DEFAULT_ETA,
    DEFAULT_ZETA,
    DEFAULT_ZETA_MAX,
    DEFAULT_ZETA_MIN,
    Observation,
    Quality,
    assign,
    assign_step_two,
    coarsen_to_types,
)
from tbmap.patterns import DEFAULT_MIN_WIDTH_M, PatternLibrary, default_library

__all__ = [
    "TIE_TOLERANCE",
    "Estimate",
    "TeamDecision",
    "candidate_types",
    "decide",
    "decide_joint",
    "decide_two_step",
    "joint_decision",
    "orientation_conflict",
    "two_step_decision",
]

TIE_TOLERANCE = 1e-9
"""Pignistic probabilities within this of the maximum tie: the estimate is ambiguous."""


@dataclass(frozen=True, slots=True)
class Estimate:
    """The decision on one mass function (SPEC section 8).

    Attributes
    ----------
    pattern : str or None
        The pignistic arg-max; ``None`` when ambiguous or when all mass is conflict.
    top : tuple of str
        The elements tied at the top (one when decided, none under total conflict).
    probability : float
        Their pignistic probability (0 under total conflict).
    pignistic : mapping of str to float
        BetP over the frame (empty under total conflict).
    conflict : float
        m(empty) of the mass function.
    """

    pattern: str | None
    top: tuple[str, ...]
    probability: float
    pignistic: Mapping[str, float]
    conflict: float

    @property
    def ambiguous(self) -> bool:
        """Whether several elements tie at the top."""
        return len(self.top) > 1

    def to_json_dict(self) -> dict[str, Any]:
        """Return a JSON-ready summary (estimate, top, probability, ambiguous, conflict)."""
        return {
            "estimate": self.pattern,
            "top": list(self.top),
            "probability": self.probability,
            "ambiguous": self.ambiguous,
            "conflict": self.conflict,
        }

    def summary(self) -> str:
        """Return a one-line text form, e.g. ``O:NS (BetP 0.9067, conflict 0)``."""
        if not self.top:
            return f"none (total conflict {self.conflict:.4g})"
        shown = self.pattern or "ambiguous {" + ",".join(self.top) + "}"
        return f"{shown} (BetP {self.probability:.4g}, conflict {self.conflict:.4g})"


def decide(m: MassFunction, *, tie_tolerance: float = TIE_TOLERANCE) -> Estimate:
    """Return the pignistic arg-max of ``m`` over non-empty sets, with the conflict.

    A tie at the top (within ``tie_tolerance``) is no estimate: ``pattern`` is ``None``
    and ``top`` names the tied elements. When all mass is on the empty set, nothing is
    decided either (``top`` is empty).

    Examples
    --------
    >>> from tbmap.evidence import assign
    >>> decide(assign("W_W", frame="type")).top
    ('O', 'T')
    >>> e = decide(assign("W_W W_E"))
    >>> e.pattern, round(e.probability, 4), e.conflict
    ('O:NS', 0.9067, 0.0)
    """
    conflict = m.conflict
    if not any(mask != 0 for mask in m.focal):
        return Estimate(None, (), 0.0, MappingProxyType({}), conflict)
    betp = pignistic(m)
    best = max(betp.values())
    top = tuple(name for name, p in betp.items() if p >= best - tie_tolerance)
    pattern = top[0] if len(top) == 1 else None
    return Estimate(pattern, top, best, MappingProxyType(betp), conflict)


def candidate_types(
    m_type_combined: MassFunction, *, tie_tolerance: float = TIE_TOLERANCE
) -> tuple[str, ...]:
    """Return step 1's result: the types still in the running after the type frame.

    These are the types at the top of the pignistic probability of the team's combined
    type-frame assignment (ties within ``tie_tolerance``): one type when step 1 decides,
    several when it cannot (a corridor's walls support {O, T}, a dead-end's convex
    corners {L, D}), none under total conflict. Step 2 chooses among their orientations.

    Examples
    --------
    >>> from tbmap.belief import conjunctive
    >>> from tbmap.evidence import assign
    >>> candidate_types(conjunctive(assign("W_W", frame="type"), assign("W_E", frame="type")))
    ('O', 'T')
    """
    return decide(m_type_combined, tie_tolerance=tie_tolerance).top


def orientation_conflict(
    m_oriented: MassFunction, type_name: str, *, library: PatternLibrary | None = None
) -> float:
    """Return the mass of ``m_oriented`` on sets that hold no orientation of the type.

    ``m_oriented`` is on the oriented frame or on some oriented patterns (step 2's frame).
    This is m(empty) after conditioning on the type (1 - pl of its orientations): the
    conflict the robots would have if the place were of that type. Conditioning commutes
    with the conjunctive rule, so it is the same whether computed on each robot's
    assignment first or on the team's combination.

    Examples
    --------
    >>> from tbmap.belief import conjunctive
    >>> from tbmap.evidence import assign_step_two
    >>> m = conjunctive(*(assign_step_two(o, ("O", "T")) for o in ("W_W", "W_E")))
    >>> round(orientation_conflict(m, "T"), 6), orientation_conflict(m, "O")
    (0.81, 0.0)
    """
    library = default_library() if library is None else library
    _check_oriented(m_oriented, library, "orientation_conflict")
    frame = m_oriented.frame
    mask = frame.mask([name for name in library.orientations(type_name) if name in frame])
    return float(sum(v for k, v in m_oriented.focal.items() if not k & mask))


def _check_oriented(m: MassFunction, library: PatternLibrary, what: str) -> None:
    oriented = library.frame("oriented")
    if not all(name in oriented for name in m.frame):
        msg = f"{what} needs a mass function on oriented patterns of the library"
        raise FrameMismatchError(msg)


@dataclass(frozen=True, slots=True)
class TeamDecision:
    """A team's decision by the joint or the two-step procedure.

    Attributes
    ----------
    procedure : {"joint", "two-step"}
    oriented : Estimate or None
        The decision on the oriented combination (joint: of the robots' oriented
        assignments; two-step: of their step-2 assignments). ``None`` when step 2 did not
        run because step 1 left no candidate (total conflict).
    types : Estimate
        The type-level decision (joint: on the oriented combination carried to the type
        frame; two-step: step 1's, on the type-frame combination).
    oriented_mass : MassFunction or None
        The combination that ``oriented`` decided on.
    type_mass : MassFunction
        The combination that ``types`` decided on.
    orientation_conflict : mapping of str to float
        For each candidate type (``types.top``), :func:`orientation_conflict` of
        ``oriented_mass``.
    """

    procedure: Literal["joint", "two-step"]
    oriented: Estimate | None
    types: Estimate
    oriented_mass: MassFunction | None
    type_mass: MassFunction
    orientation_conflict: Mapping[str, float]

    @property
    def oriented_estimate(self) -> str | None:
        """The oriented pattern decided, or ``None``."""
        return None if self.oriented is None else self.oriented.pattern

    @property
    def type_estimate(self) -> str | None:
        """The type decided at type level, or ``None`` (ambiguous or total conflict)."""
        return self.types.pattern

    @property
    def type_ambiguous(self) -> bool:
        """Whether the type-level result was a tie (e.g. {O, T} in a corridor)."""
        return self.types.ambiguous

    @property
    def candidates(self) -> tuple[str, ...]:
        """The types at the top of the type-level decision (step 1's result)."""
        return self.types.top

    @property
    def conflict(self) -> float:
        """m(empty) of the team's combination of its own assignments.

        Joint: of the oriented combination. Two-step: of step 1's type-frame combination
        (the robots' disagreement, as in the paper's Fig. 6); step 2's m(empty), the
        disagreement on the candidates' orientations, is ``oriented.conflict``.
        """
        if self.procedure == "two-step" or self.oriented is None:
            return self.types.conflict
        return self.oriented.conflict

    def to_json_dict(self) -> dict[str, Any]:
        """Return a JSON-ready summary of both decisions and the conflicts (no masses)."""
        return {
            "procedure": self.procedure,
            "oriented": None if self.oriented is None else self.oriented.to_json_dict(),
            "type": self.types.to_json_dict(),
            "type_ambiguous": self.type_ambiguous,
            "conflict": self.conflict,
            "orientation_conflict": dict(self.orientation_conflict),
        }

    def summary(self) -> str:
        """Return a one-line text form of both decisions.

        Examples
        --------
        >>> for part in decide_two_step(["W_W", "W_E"]).summary().split("; "):
        ...     print(part)
        oriented O:NS (BetP 0.9017, conflict 0)
        type ambiguous {O,T} (BetP 0.497, conflict 0)
        orientation conflict: O 0, T 0.81
        """
        oriented = "not run" if self.oriented is None else self.oriented.summary()
        text = f"oriented {oriented}; type {self.types.summary()}"
        if self.orientation_conflict:
            conflicts = ", ".join(f"{t} {c:.4g}" for t, c in self.orientation_conflict.items())
            text += f"; orientation conflict: {conflicts}"
        return text


def _conflicts(
    m_oriented: MassFunction | None, types: Iterable[str], library: PatternLibrary
) -> Mapping[str, float]:
    if m_oriented is None:
        return MappingProxyType({})
    return MappingProxyType(
        {t: orientation_conflict(m_oriented, t, library=library) for t in types}
    )


def joint_decision(
    m_oriented_combined: MassFunction, *, library: PatternLibrary | None = None
) -> TeamDecision:
    """Decide on a team's combined oriented assignment (the joint procedure's half).

    Examples
    --------
    >>> from tbmap.belief import conjunctive
    >>> from tbmap.evidence import assign
    >>> d = joint_decision(conjunctive(assign("W_W"), assign("W_E")))
    >>> d.oriented_estimate, d.type_estimate, d.type_ambiguous
    ('O:NS', 'O', False)
    """
    library = default_library() if library is None else library
    m_type = coarsen_to_types(m_oriented_combined, library=library)
    types = decide(m_type)
    return TeamDecision(
        "joint",
        decide(m_oriented_combined),
        types,
        m_oriented_combined,
        m_type,
        _conflicts(m_oriented_combined, types.top, library),
    )


def two_step_decision(
    m_type_combined: MassFunction,
    m_step_two_combined: MassFunction | None,
    *,
    library: PatternLibrary | None = None,
) -> TeamDecision:
    """Decide from step 1's and step 2's combinations (the two-step procedure's half).

    ``m_step_two_combined`` is the combination of the robots' :func:`assign_step_two`
    over ``candidate_types(m_type_combined)``, or ``None`` when there is no candidate.

    Examples
    --------
    >>> from tbmap.belief import conjunctive
    >>> from tbmap.evidence import assign, assign_step_two
    >>> step1 = conjunctive(assign("W_W", frame="type"), assign("W_E", frame="type"))
    >>> step2 = conjunctive(*(assign_step_two(o, candidate_types(step1)) for o in ("W_W", "W_E")))
    >>> d = two_step_decision(step1, step2)
    >>> d.type_estimate, d.candidates, d.oriented_estimate
    (None, ('O', 'T'), 'O:NS')
    """
    library = default_library() if library is None else library
    if m_type_combined.frame != library.frame("type"):
        msg = "step 1's combination must be on the library's type frame"
        raise FrameMismatchError(msg)
    if m_step_two_combined is not None:
        _check_oriented(m_step_two_combined, library, "step 2's combination")
    types = decide(m_type_combined)
    oriented = None if m_step_two_combined is None else decide(m_step_two_combined)
    return TeamDecision(
        "two-step",
        oriented,
        types,
        m_step_two_combined,
        m_type_combined,
        _conflicts(m_step_two_combined, types.top, library),
    )


def _combine(masses: list[MassFunction], library: PatternLibrary, frame: str) -> MassFunction:
    if not masses:
        return MassFunction.vacuous(library.frame("type" if frame == "type" else "oriented"))
    return conjunctive(*masses)


def decide_joint(
    observations: Iterable[Observation],
    *,
    eta: float = DEFAULT_ETA,
    zeta: float = DEFAULT_ZETA,
    quality: Quality = None,
    zeta_min: float = DEFAULT_ZETA_MIN,
    zeta_max: float = DEFAULT_ZETA_MAX,
    min_width_m: float = DEFAULT_MIN_WIDTH_M,
    library: PatternLibrary | None = None,
) -> TeamDecision:
    """Assign on the oriented frame, combine (eq. 4) and decide: the joint procedure.

    ``observations`` holds one observation per robot (see :func:`~tbmap.evidence.assign`
    for the forms and the parameters); no robot at all gives the vacuous combination.

    Examples
    --------
    >>> d = decide_joint(["C_SE C_SW", "W_N"])
    >>> d.oriented_estimate, d.type_estimate, d.conflict
    ('T:ESW', 'T', 0.0)
    """
    library = default_library() if library is None else library
    masses = [
        assign(
            o,
            frame="oriented",
            eta=eta,
            zeta=zeta,
            quality=quality,
            zeta_min=zeta_min,
            zeta_max=zeta_max,
            min_width_m=min_width_m,
            library=library,
        )
        for o in observations
    ]
    return joint_decision(_combine(masses, library, "oriented"), library=library)


def decide_two_step(
    observations: Iterable[Observation],
    *,
    eta: float = DEFAULT_ETA,
    zeta: float = DEFAULT_ZETA,
    quality: Quality = None,
    zeta_min: float = DEFAULT_ZETA_MIN,
    zeta_max: float = DEFAULT_ZETA_MAX,
    min_width_m: float = DEFAULT_MIN_WIDTH_M,
    library: PatternLibrary | None = None,
) -> TeamDecision:
    """Decide in two steps (paper section IV-E): types first, then the orientation.

    Step 1 assigns and combines on the type frame and keeps :func:`candidate_types`;
    step 2 assigns over the candidates' orientations (:func:`assign_step_two`),
    combines and decides. Parameters as for :func:`decide_joint`.

    Examples
    --------
    >>> d = decide_two_step(["W_W", "W_E"])
    >>> d.type_ambiguous, d.candidates, d.oriented_estimate
    (True, ('O', 'T'), 'O:NS')
    >>> {t: round(c, 6) for t, c in d.orientation_conflict.items()}
    {'O': 0.0, 'T': 0.81}
    """
    library = default_library() if library is None else library
    seen = list(observations)

    step1 = _combine(
        [
            assign(
                o,
                frame="type",
                eta=eta,
                zeta=zeta,
                quality=quality,
                zeta_min=zeta_min,
                zeta_max=zeta_max,
                min_width_m=min_width_m,
                library=library,
            )
            for o in seen
        ],
        library,
        "type",
    )
    candidates = candidate_types(step1)
    step2: MassFunction | None = None
    if candidates:
        step2 = _combine(
            [
                assign_step_two(
                    o,
                    candidates,
                    eta=eta,
                    zeta=zeta,
                    quality=quality,
                    zeta_min=zeta_min,
                    zeta_max=zeta_max,
                    min_width_m=min_width_m,
                    library=library,
                )
                for o in seen
            ],
            library,
            "oriented",
        )
    return two_step_decision(step1, step2, library=library)
