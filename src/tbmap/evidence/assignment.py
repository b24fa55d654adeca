"""From observed features to a basic belief assignment (paper eq. 2 and 3, SPEC section 6).

Given the relational features s of one robot:

- a pattern p is compatible when s is a subset of its F (the strict reading under which
  Theorem 1 holds); A is the set of compatible patterns;
- m(Omega) = zeta, m(A) = eta, and the rest 1 - eta - zeta goes to every B_j = A minus
  one pattern with |B_j| > 1, in proportion to the sum of the similarities
  alpha_p = |F_p ∩ s| / |F_p| over B_j; when there is no such B_j, m(A) takes it;
  masses on the same set add;
- no features, or no compatible pattern: the vacuous assignment m(Omega) = 1.

zeta is fixed, or follows the quality of the extraction:
zeta = zeta_min + (zeta_max - zeta_min) * (1 - quality).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Literal, Protocol, TypeAlias

from tbmap.belief import Frame, MassFunction
from tbmap.errors import EvidenceError, FrameMismatchError
from tbmap.patterns import (
    DEFAULT_MIN_WIDTH_M,
    AtomicElement,
    FrameName,
    PatternLibrary,
    check_frame_name,
    default_library,
    relational_features,
)

__all__ = [
    "DEFAULT_ETA",
    "DEFAULT_ZETA",
    "DEFAULT_ZETA_MAX",
    "DEFAULT_ZETA_MIN",
    "HasElements",
    "Observation",
    "Quality",
    "assign",
    "assign_features",
    "assign_step_two",
    "coarsen_to_types",
    "observation_features",
    "observed_elements",
    "zeta_from_quality",
]

DEFAULT_ETA = 0.6
"""Mass on the set A of all compatible patterns (SPEC section 6)."""

DEFAULT_ZETA = 0.1
"""Mass on Omega when zeta is fixed (SPEC section 6)."""

DEFAULT_ZETA_MIN = 0.02
"""zeta of a perfect extraction (quality 1): a little doubt is always kept."""

DEFAULT_ZETA_MAX = 0.2
"""zeta of the worst extraction (quality 0); quality 0.5 gives 0.11, near the fixed 0.1."""

_TOLERANCE = 1e-12


class HasElements(Protocol):
    """Anything with detected atomic elements, such as perception's ``Extraction``."""

    @property
    def elements(self) -> Sequence[AtomicElement]: ...


Observation: TypeAlias = HasElements | str | Iterable[AtomicElement | str]
"""What one robot saw: an object with ``.elements``, labels in one string (separated by
white space or commas), or an iterable of :class:`~tbmap.patterns.AtomicElement` or
label strings."""

Quality: TypeAlias = float | Literal["auto"] | None
"""``None``: zeta is fixed; a number in [0, 1]: zeta follows it; ``"auto"``: zeta follows
the observation's own ``.quality`` (perception's ``Extraction`` has one)."""


def observed_elements(observation: Observation) -> tuple[AtomicElement | str, ...]:
    """Return the elements of one robot's observation.

    Examples
    --------
    >>> observed_elements("W_W, C_SE")
    ('W_W', 'C_SE')
    >>> observed_elements([])
    ()
    """
    if isinstance(observation, str):
        return tuple(observation.replace(",", " ").split())
    elements = getattr(observation, "elements", None)
    items: object = observation if elements is None else elements
    if isinstance(items, str) or not isinstance(items, Iterable):
        msg = (
            "an observation is labels, AtomicElements or an object with .elements, "
            f"got {type(observation).__name__}"
        )
        raise EvidenceError(msg)
    return tuple(items)


def observation_features(
    observation: Observation,
    *,
    frame: FrameName = "oriented",
    min_width_m: float = DEFAULT_MIN_WIDTH_M,
) -> frozenset[str]:
    """Return the relational features of one observation in ``frame``.

    Examples
    --------
    >>> sorted(observation_features("W_W W_E", frame="type"))
    ['W', 'W+W:opposite']
    """
    return relational_features(observed_elements(observation), frame=frame, min_width_m=min_width_m)


def _unit_interval(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        msg = f"{name} must be a number in [0, 1], got {value!r}"
        raise EvidenceError(msg)
    number = float(value)
    if not (math.isfinite(number) and 0.0 <= number <= 1.0):
        msg = f"{name} must be in [0, 1], got {value!r}"
        raise EvidenceError(msg)
    return number


def zeta_from_quality(
    quality: float,
    *,
    zeta_min: float = DEFAULT_ZETA_MIN,
    zeta_max: float = DEFAULT_ZETA_MAX,
) -> float:
    """Return zeta = zeta_min + (zeta_max - zeta_min) * (1 - quality) (SPEC section 6).

    The better the extraction, the less mass stays on Omega (paper section IV-D).

    Examples
    --------
    >>> zeta_from_quality(1.0), zeta_from_quality(0.0), round(zeta_from_quality(0.5), 12)
    (0.02, 0.2, 0.11)
    """
    q = _unit_interval(quality, "quality")
    low = _unit_interval(zeta_min, "zeta_min")
    high = _unit_interval(zeta_max, "zeta_max")
    if low > high:
        msg = f"zeta_min ({low}) must not exceed zeta_max ({high})"
        raise EvidenceError(msg)
    return low + (high - low) * (1.0 - q)


def _check_eta_zeta(eta: float, zeta: float) -> tuple[float, float]:
    eta = _unit_interval(eta, "eta")
    zeta = _unit_interval(zeta, "zeta")
    if eta + zeta > 1.0 + _TOLERANCE:
        msg = f"eta + zeta must not exceed 1, got eta={eta} and zeta={zeta}"
        raise EvidenceError(msg)
    return eta, zeta


def _resolve_zeta(
    observation: Observation,
    eta: float,
    zeta: float,
    quality: Quality,
    zeta_min: float,
    zeta_max: float,
) -> tuple[float, float]:
    if quality is None:
        return _check_eta_zeta(eta, zeta)
    eta = _unit_interval(eta, "eta")
    if quality == "auto":
        own = getattr(observation, "quality", None)
        if own is None:
            msg = "quality='auto' needs an observation with a .quality (an Extraction)"
            raise EvidenceError(msg)
        return eta, zeta_from_quality(own, zeta_min=zeta_min, zeta_max=zeta_max)
    if eta + _unit_interval(zeta_max, "zeta_max") > 1.0 + _TOLERANCE:
        msg = f"eta + zeta_max must not exceed 1, got eta={eta} and zeta_max={zeta_max}"
        raise EvidenceError(msg)
    return eta, zeta_from_quality(quality, zeta_min=zeta_min, zeta_max=zeta_max)


def assign_features(
    features: Iterable[str],
    *,
    frame: FrameName = "oriented",
    eta: float = DEFAULT_ETA,
    zeta: float = DEFAULT_ZETA,
    library: PatternLibrary | None = None,
    among: Iterable[str] | None = None,
) -> MassFunction:
    """Return the assignment of eq. 2 and 3 for a set of relational features.

    Parameters
    ----------
    features : iterable of str
        The features s (as :func:`~tbmap.patterns.relational_features` makes them).
    frame : {"oriented", "type"}
        The frame of the result and of the features.
    eta, zeta : float
        Masses of A and of the universe; both in [0, 1], eta + zeta <= 1.
    library : PatternLibrary, optional
        Default: :func:`~tbmap.patterns.default_library`.
    among : iterable of str, optional
        Restrict the frame to these of its elements (default: the whole frame): the
        result is then on ``Frame(among)``, in the library's order, which takes Omega's
        role (zeta, and the vacuous case). Step 2 of the two-step decision uses the
        candidate types' orientations.

    Examples
    --------
    >>> print(assign_features({"W"}, frame="type").format())
    {O,T}=0.9;{L,O,D,T,X}=0.1
    >>> print(assign_features({"W_W"}, among=["O:NS", "O:EW"]).format())
    {O:NS}=0.9;{O:NS,O:EW}=0.1
    """
    frame = check_frame_name(frame)
    library = default_library() if library is None else library
    eta, zeta = _check_eta_zeta(eta, zeta)
    sets = library.feature_sets(frame)
    if among is None:
        omega = library.frame(frame)
    else:
        wanted = set(among)
        unknown = sorted(wanted - set(sets))
        if unknown:
            msg = f"{', '.join(unknown)} not in the {frame} frame"
            raise EvidenceError(msg)
        if not wanted:
            msg = "among must name at least one frame element"
            raise EvidenceError(msg)
        omega = Frame([name for name in sets if name in wanted])
    universe_mask = omega.full
    s = frozenset(features)
    compatible = [name for name in omega if s <= sets[name]] if s else []
    if not compatible:
        return MassFunction.vacuous(omega)
    a_mask = omega.mask(compatible)
    masses: dict[int, float] = {universe_mask: zeta}
    masses[a_mask] = masses.get(a_mask, 0.0) + eta
    rest = max(0.0, 1.0 - eta - zeta)
    if len(compatible) > 2:
        alphas = {name: len(sets[name] & s) / len(sets[name]) for name in compatible}
        total = math.fsum(alphas.values())
        denominator = (len(compatible) - 1) * total
        for name in compatible:
            b_mask = a_mask & ~omega.mask(name)
            masses[b_mask] = masses.get(b_mask, 0.0) + rest * (total - alphas[name]) / denominator
    else:
        masses[a_mask] += rest
    return MassFunction(omega, masses)


def assign(
    observation: Observation,
    *,
    frame: FrameName = "oriented",
    eta: float = DEFAULT_ETA,
    zeta: float = DEFAULT_ZETA,
    quality: Quality = None,
    zeta_min: float = DEFAULT_ZETA_MIN,
    zeta_max: float = DEFAULT_ZETA_MAX,
    min_width_m: float = DEFAULT_MIN_WIDTH_M,
    library: PatternLibrary | None = None,
) -> MassFunction:
    """Return one robot's basic belief assignment (paper eq. 2 and 3, SPEC section 6).

    Parameters
    ----------
    observation : Observation
        Labels (one string, separated by white space or commas, or an iterable),
        :class:`~tbmap.patterns.AtomicElement` values, or an object with ``.elements``
        (perception's ``Extraction``).
    frame : {"oriented", "type"}
        15 oriented patterns, or the five types ``L O D T X``.
    eta : float
        Mass of A, the set of compatible patterns; in [0, 1].
    zeta : float
        Mass of Omega; in [0, 1] with eta + zeta <= 1. Ignored when ``quality`` is given.
    quality : float or "auto" or None
        ``None`` keeps ``zeta``; a number in [0, 1] sets
        zeta = zeta_min + (zeta_max - zeta_min) * (1 - quality); ``"auto"`` takes the
        number from ``observation.quality``.
    zeta_min, zeta_max : float
        The range of zeta when it follows quality; eta + zeta_max <= 1.
    min_width_m : float
        Two opposite walls closer than this (metres) form no pair feature.
    library : PatternLibrary, optional
        Default: :func:`~tbmap.patterns.default_library`.

    Returns
    -------
    MassFunction
        On ``library.frame(frame)``; vacuous when there is no feature or no compatible
        pattern.

    Raises
    ------
    EvidenceError
        On eta, zeta, zeta_min, zeta_max or quality out of range.
    PatternError
        On an unknown label or frame.

    References
    ----------
    Paper, section IV-C, eq. (2) and (3), and section IV-D for zeta.

    Examples
    --------
    >>> print(assign(["V_NW"], frame="type").format())
    {L,D}=0.9;{L,O,D,T,X}=0.1
    >>> print(assign("C_SE", frame="type", zeta=0.0).format(3))
    {L,T}=0.127;{L,X}=0.145;{T,X}=0.127;{L,T,X}=0.6
    """
    frame = check_frame_name(frame)
    eta, zeta = _resolve_zeta(observation, eta, zeta, quality, zeta_min, zeta_max)
    features = observation_features(observation, frame=frame, min_width_m=min_width_m)
    return assign_features(features, frame=frame, eta=eta, zeta=zeta, library=library)


def assign_step_two(
    observation: Observation,
    candidates: Iterable[str],
    *,
    eta: float = DEFAULT_ETA,
    zeta: float = DEFAULT_ZETA,
    quality: Quality = None,
    zeta_min: float = DEFAULT_ZETA_MIN,
    zeta_max: float = DEFAULT_ZETA_MAX,
    min_width_m: float = DEFAULT_MIN_WIDTH_M,
    library: PatternLibrary | None = None,
) -> MassFunction:
    """Return one robot's step-2 assignment: oriented, over the candidates' orientations.

    Step 2 of the two-step decision (paper section IV-E): the frame is U, the
    orientations of the candidate types (step 1's result, see
    :func:`~tbmap.evidence.candidate_types`), in the library's order — a few elements
    instead of 15, the point of the two steps. Eq. 2 and 3 run on the oriented features
    with only the patterns of U. Robots with the same candidates get the same frame, so
    their step-2 assignments combine with :func:`~tbmap.belief.conjunctive`.

    Parameters are those of :func:`assign`; ``candidates`` are type names (a single
    string is one type name).

    Examples
    --------
    >>> m = assign_step_two("W_W", ("O", "T"))
    >>> m.frame
    Frame(['O:NS', 'O:EW', 'T:NES', 'T:ESW', 'T:NSW', 'T:NEW'])
    >>> print(m.format())
    {O:NS,T:NES}=0.9;{O:NS,O:EW,T:NES,T:ESW,T:NSW,T:NEW}=0.1
    """
    library = default_library() if library is None else library
    chosen = [candidates] if isinstance(candidates, str) else list(dict.fromkeys(candidates))
    if not chosen:
        msg = "step 2 needs at least one candidate type"
        raise EvidenceError(msg)
    universe = [name for type_name in chosen for name in library.orientations(type_name)]
    eta, zeta = _resolve_zeta(observation, eta, zeta, quality, zeta_min, zeta_max)
    features = observation_features(observation, frame="oriented", min_width_m=min_width_m)
    return assign_features(
        features, frame="oriented", eta=eta, zeta=zeta, library=library, among=universe
    )


def coarsen_to_types(m: MassFunction, *, library: PatternLibrary | None = None) -> MassFunction:
    """Return an oriented assignment carried to the type frame: each set to its types.

    Every focal set's mass moves to the set of the types of its patterns (the empty set
    stays empty), so beliefs about types are kept and orientation is forgotten. ``m`` may
    be on the oriented frame or on a frame of some oriented patterns (step 2's).

    Raises
    ------
    FrameMismatchError
        When ``m``'s frame holds something that is not a pattern of the library.

    Examples
    --------
    >>> from tbmap.belief import Frame, MassFunction
    >>> from tbmap.patterns import oriented_frame
    >>> m = MassFunction(oriented_frame(), {("O:NS",): 0.8, ("O:NS", "T:NES"): 0.2})
    >>> print(coarsen_to_types(m).format())
    {O}=0.8;{O,T}=0.2
    """
    library = default_library() if library is None else library
    oriented = library.frame("oriented")
    if not all(name in oriented for name in m.frame):
        msg = f"coarsen_to_types needs a mass function on oriented patterns of {list(oriented)}"
        raise FrameMismatchError(msg)
    types = library.frame("type")
    bit = [types.mask(library.type_of(name)) for name in m.frame]
    masses: dict[int, float] = {}
    for mask, value in m.focal.items():
        image = 0
        for i, type_bit in enumerate(bit):
            if mask >> i & 1:
                image |= type_bit
        masses[image] = masses.get(image, 0.0) + value
    return MassFunction(types, masses)
