"""The pattern library: oriented patterns, their types and feature sets in both frames.

The 15 oriented patterns are the non-empty sets of open sides of a grid cell (SPEC
section 1); each one's atomic labels follow from its open sides by the rule of SPEC
section 5 (:func:`labels_from_open_sides`) and its feature set F from its labels
(:func:`~tbmap.patterns.relational_features`). Property (1) of the paper — no pattern's
F inside another's — is checked by :meth:`PatternLibrary.validate`, in both frames.

A user library is a TOML file::

    types = ["O", "T"]          # optional: the type frame's order
    include_default = false     # optional: start from the 15 default patterns

    [[pattern]]
    name = "O:NS"
    type = "O"
    labels = ["W_E", "W_W"]
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from itertools import permutations
from pathlib import Path
from types import MappingProxyType

from tbmap.belief import Frame
from tbmap.errors import InvalidFrameError, PatternError
from tbmap.patterns.elements import ATOMIC_LABELS, QUADRANTS, SIDES
from tbmap.patterns.features import (
    FrameName,
    check_frame_name,
    feature_sort_key,
    relational_features,
)

__all__ = [
    "ORIENTED_TYPE_ORDER",
    "PATTERN_TYPES",
    "Pattern",
    "PatternLibrary",
    "default_library",
    "labels_from_open_sides",
    "load_library",
    "oriented_frame",
    "oriented_to_type",
    "parse_library",
    "type_frame",
    "type_from_open_sides",
]

PATTERN_TYPES = ("L", "O", "D", "T", "X")
"""The type frame, in the paper's order: L-turn, corridor, dead-end, T-junction, crossing."""

ORIENTED_TYPE_ORDER = ("O", "D", "L", "T", "X")
"""The order of the types in the oriented frame's names (SPEC section 1)."""

_LABEL_ORDER = {label: i for i, label in enumerate(ATOMIC_LABELS)}


def _normalise_sides(open_sides: str) -> str:
    letters = set(open_sides)
    if not letters or not letters <= set(SIDES) or len(letters) != len(open_sides):
        msg = f"open sides must be distinct letters of {''.join(SIDES)}, got {open_sides!r}"
        raise PatternError(msg)
    return "".join(side for side in SIDES if side in letters)


def type_from_open_sides(open_sides: str) -> str:
    """Return the type of a cell with these open sides (SPEC section 2).

    One open side is a dead-end ``D``, two opposite a corridor ``O``, two adjacent an
    L-turn ``L``, three a T-junction ``T``, four a crossing ``X``.

    Examples
    --------
    >>> [type_from_open_sides(s) for s in ("S", "NS", "ES", "NEW", "NESW")]
    ['D', 'O', 'L', 'T', 'X']
    """
    sides = _normalise_sides(open_sides)
    if len(sides) == 2:
        return "O" if sides in ("NS", "EW") else "L"
    return {1: "D", 3: "T", 4: "X"}[len(sides)]


def labels_from_open_sides(open_sides: str) -> frozenset[str]:
    """Return the atomic labels of the oriented pattern with these open sides.

    The rule of SPEC section 5: a quadrant whose two sides are both closed holds a convex
    corner ``V_q``, both open a concave corner ``C_q``; a closed side whose two
    neighbouring sides are both open is a wall ``W_side``.

    Examples
    --------
    >>> sorted(labels_from_open_sides("NS"))
    ['W_E', 'W_W']
    >>> sorted(labels_from_open_sides("ES"), key=ATOMIC_LABELS.index)
    ['V_NW', 'C_SE']
    """
    is_open = {side: side in _normalise_sides(open_sides) for side in SIDES}
    labels: set[str] = set()
    for quadrant in QUADRANTS:
        first, second = (is_open[side] for side in quadrant)
        if not first and not second:
            labels.add(f"V_{quadrant}")
        elif first and second:
            labels.add(f"C_{quadrant}")
    for i, side in enumerate(SIDES):
        if not is_open[side] and is_open[SIDES[i - 1]] and is_open[SIDES[(i + 1) % 4]]:
            labels.add(f"W_{side}")
    return frozenset(labels)


def _check_name(name: object, what: str) -> str:
    if not isinstance(name, str):
        msg = f"{what} must be a string, got {name!r}"
        raise PatternError(msg)
    try:
        Frame([name])
    except InvalidFrameError as exc:
        msg = f"{what} {name!r} is not a valid frame element name: {exc}"
        raise PatternError(msg) from exc
    return name


@dataclass(frozen=True, slots=True)
class Pattern:
    """One oriented environmental pattern: its name, type and atomic labels.

    Parameters
    ----------
    name : str
        A frame element name, e.g. ``"T:ESW"``.
    type_name : str
        Its type, an element of the type frame, e.g. ``"T"``.
    labels : iterable of str
        Its atomic labels (at least one), from :data:`~tbmap.patterns.ATOMIC_LABELS`.

    Examples
    --------
    >>> p = Pattern.from_open_sides("ESW")
    >>> p.name, p.type_name, sorted(p.labels)
    ('T:ESW', 'T', ['C_SE', 'C_SW', 'W_N'])
    >>> len(p.features("oriented")), sorted(p.features("type"))
    (6, ['C', 'C+C:adjacent', 'W', 'W+C:away'])
    """

    name: str
    type_name: str
    labels: frozenset[str]

    def __post_init__(self) -> None:
        _check_name(self.name, "a pattern's name")
        _check_name(self.type_name, f"the type of pattern {self.name}")
        if isinstance(self.labels, str):
            msg = f"labels of pattern {self.name} must be a list of labels, not one string"
            raise PatternError(msg)
        labels = frozenset(self.labels)
        unknown = sorted(str(label) for label in labels if label not in _LABEL_ORDER)
        if unknown:
            msg = (
                f"pattern {self.name} has unknown atomic labels {', '.join(unknown)}; "
                f"known: {', '.join(ATOMIC_LABELS)}"
            )
            raise PatternError(msg)
        if not labels:
            msg = f"pattern {self.name} needs at least one atomic label"
            raise PatternError(msg)
        object.__setattr__(self, "labels", labels)

    @classmethod
    def from_open_sides(cls, open_sides: str) -> Pattern:
        """Return the oriented pattern of a cell with these open sides (e.g. ``"NS"``)."""
        sides = _normalise_sides(open_sides)
        kind = type_from_open_sides(sides)
        return cls(f"{kind}:{sides}", kind, labels_from_open_sides(sides))

    def sorted_labels(self) -> tuple[str, ...]:
        """Return the labels in :data:`~tbmap.patterns.ATOMIC_LABELS` order."""
        return tuple(sorted(self.labels, key=_LABEL_ORDER.__getitem__))

    def features(self, frame: FrameName = "oriented") -> frozenset[str]:
        """Return the feature set F of the pattern in ``frame``: labels and their pairs."""
        return relational_features(self.labels, frame=frame)


def _default_patterns() -> tuple[Pattern, ...]:
    def start(sides: str) -> int:
        # Where the open sides begin, clockwise from N: a crossing has no closed side.
        starts = [i for i, s in enumerate(SIDES) if s in sides and SIDES[i - 1] not in sides]
        return min(starts, default=0)

    subsets = {
        "".join(side for side, bit in zip(SIDES, bits, strict=True) if bit)
        for bits in _bit_patterns(len(SIDES))
    } - {""}
    ordered = sorted(
        subsets, key=lambda s: (ORIENTED_TYPE_ORDER.index(type_from_open_sides(s)), start(s))
    )
    return tuple(Pattern.from_open_sides(sides) for sides in ordered)


def _bit_patterns(n: int) -> list[tuple[bool, ...]]:
    return [tuple(bool(k >> i & 1) for i in range(n)) for k in range(1 << n)]


@dataclass(frozen=True, slots=True)
class PatternLibrary:
    """A set of oriented patterns with their feature sets in the oriented and type frames.

    The oriented frame's elements are the patterns' names, in order; the type frame's are
    ``types`` (default: the patterns' types in order of first appearance). All patterns
    of one type must have the same type-level feature set, since the type frame describes
    a pattern up to rotation. Construction checks the structure; :meth:`validate` checks
    property (1).

    Parameters
    ----------
    patterns : iterable of Pattern
        At most 64 patterns with distinct names and distinct label sets.
    types : sequence of str, optional
        The type frame's order; every type must have at least one pattern.

    Examples
    --------
    >>> library = default_library()
    >>> library.compatible(["W_W"])
    ('O:NS', 'T:NES')
    >>> library.compatible(["W"], frame="type")
    ('O', 'T')
    >>> library.orientations("O")
    ('O:NS', 'O:EW')
    """

    patterns: tuple[Pattern, ...]
    types: tuple[str, ...] = ()
    _frames: Mapping[str, Frame] = field(init=False, repr=False, compare=False)
    _features: Mapping[str, Mapping[str, frozenset[str]]] = field(
        init=False, repr=False, compare=False
    )
    _type_of: Mapping[str, str] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        patterns = tuple(self.patterns)
        for pattern in patterns:
            if not isinstance(pattern, Pattern):
                msg = f"a library holds Pattern values, got {pattern!r}"
                raise PatternError(msg)
        if not patterns:
            msg = "a pattern library needs at least one pattern"
            raise PatternError(msg)
        seen: dict[str, Pattern] = {}
        for pattern in patterns:
            if pattern.name in seen:
                msg = f"pattern {pattern.name!r} is defined twice"
                raise PatternError(msg)
            seen[pattern.name] = pattern
        present = list(dict.fromkeys(p.type_name for p in patterns))
        if isinstance(self.types, str):
            msg = f"types must be a list of type names, not the string {self.types!r}"
            raise PatternError(msg)
        types = tuple(self.types) if self.types else tuple(present)
        for name in types:
            _check_name(name, "a type name")
        missing = [name for name in present if name not in types]
        if missing:
            msg = f"the types list misses the types {', '.join(missing)} of some patterns"
            raise PatternError(msg)
        empty = [name for name in types if name not in present]
        if empty:
            msg = f"types {', '.join(empty)} have no pattern"
            raise PatternError(msg)
        try:
            frames = {
                "oriented": Frame([p.name for p in patterns]),
                "type": Frame(types),
            }
        except InvalidFrameError as exc:
            msg = f"the library does not make a frame: {exc}"
            raise PatternError(msg) from exc
        oriented = {p.name: p.features("oriented") for p in patterns}
        by_type: dict[str, frozenset[str]] = {}
        for pattern in patterns:
            features = pattern.features("type")
            known = by_type.setdefault(pattern.type_name, features)
            if known != features:
                first = next(p for p in patterns if p.type_name == pattern.type_name)
                msg = (
                    f"patterns {first.name} and {pattern.name} of type {pattern.type_name} "
                    "have different type-level features; a type is one pattern up to rotation"
                )
                raise PatternError(msg)
        object.__setattr__(self, "patterns", patterns)
        object.__setattr__(self, "types", types)
        object.__setattr__(self, "_frames", MappingProxyType(frames))
        object.__setattr__(
            self,
            "_features",
            MappingProxyType(
                {
                    "oriented": MappingProxyType(oriented),
                    "type": MappingProxyType({name: by_type[name] for name in types}),
                }
            ),
        )
        object.__setattr__(
            self, "_type_of", MappingProxyType({p.name: p.type_name for p in patterns})
        )

    def frame(self, frame: FrameName = "oriented") -> Frame:
        """Return the frame of discernment: pattern names, or types."""
        return self._frames[check_frame_name(frame)]

    def feature_sets(self, frame: FrameName = "oriented") -> Mapping[str, frozenset[str]]:
        """Return every frame element's feature set F, in frame order (read-only)."""
        return self._features[check_frame_name(frame)]

    def features(self, name: str, *, frame: FrameName = "oriented") -> frozenset[str]:
        """Return the feature set F of one pattern (oriented) or type (type frame)."""
        sets = self.feature_sets(frame)
        if name not in sets:
            msg = f"{name!r} is not in the {frame} frame {list(sets)}"
            raise PatternError(msg)
        return sets[name]

    def labels(self, name: str, *, frame: FrameName = "oriented") -> tuple[str, ...]:
        """Return the labels (single-label features) of a pattern or type, sorted."""
        return tuple(
            sorted(
                (f for f in self.features(name, frame=frame) if "+" not in f), key=feature_sort_key
            )
        )

    def pairs(self, name: str, *, frame: FrameName = "oriented") -> tuple[str, ...]:
        """Return the pair features of a pattern or type, sorted."""
        return tuple(
            sorted((f for f in self.features(name, frame=frame) if "+" in f), key=feature_sort_key)
        )

    def type_of(self, name: str) -> str:
        """Return the type of the oriented pattern ``name``."""
        if name not in self._type_of:
            msg = f"{name!r} is not a pattern of the library"
            raise PatternError(msg)
        return self._type_of[name]

    def oriented_to_type(self) -> Mapping[str, str]:
        """Return the mapping oriented pattern -> type (read-only)."""
        return self._type_of

    def orientations(self, type_name: str) -> tuple[str, ...]:
        """Return the oriented patterns of one type, in frame order."""
        if type_name not in self.types:
            msg = f"{type_name!r} is not a type of the library; types: {', '.join(self.types)}"
            raise PatternError(msg)
        return tuple(p.name for p in self.patterns if p.type_name == type_name)

    def compatible(
        self, features: Iterable[str], *, frame: FrameName = "oriented"
    ) -> tuple[str, ...]:
        """Return the elements whose feature set F holds all ``features`` (frame order).

        This is SPEC section 6's strict compatibility: ``s`` is a subset of F. No features
        are compatible with every element.
        """
        wanted = frozenset(features)
        return tuple(name for name, f in self.feature_sets(frame).items() if wanted <= f)

    def validate(self) -> None:
        """Check the paper's property (1) in both frames: no F inside another's.

        Raises
        ------
        PatternError
            Naming the frame and the offending pair.

        Examples
        --------
        >>> default_library().validate()
        >>> w = Pattern("w", "O", frozenset({"W_E", "W_W"}))
        >>> PatternLibrary((w, Pattern("h", "H", frozenset({"W_E"})))).validate()
        Traceback (most recent call last):
        ...
        tbmap.errors.PatternError: property (1) fails in the oriented frame: F(h) is inside F(w)
        """
        for frame in ("oriented", "type"):
            sets = self.feature_sets(check_frame_name(frame))
            for p, q in permutations(sets, 2):
                if sets[p] <= sets[q]:
                    relation = "equals" if sets[p] == sets[q] else "is inside"
                    msg = f"property (1) fails in the {frame} frame: F({p}) {relation} F({q})"
                    raise PatternError(msg)


@cache
def default_library() -> PatternLibrary:
    """Return the library of the 15 oriented patterns of SPEC section 1 (types L O D T X)."""
    return PatternLibrary(_default_patterns(), PATTERN_TYPES)


def oriented_frame() -> Frame:
    """Return the oriented frame: the 15 pattern names in SPEC section 1's order.

    Examples
    --------
    >>> " ".join(oriented_frame())
    'O:NS O:EW D:N D:E D:S D:W L:NE L:ES L:SW L:NW T:NES T:ESW T:NSW T:NEW X:NESW'
    """
    return default_library().frame("oriented")


def type_frame() -> Frame:
    """Return the type frame ``L O D T X``."""
    return default_library().frame("type")


def oriented_to_type() -> Mapping[str, str]:
    """Return the mapping oriented pattern -> type of the default library.

    Examples
    --------
    >>> oriented_to_type()["L:NW"]
    'L'
    """
    return default_library().oriented_to_type()


def parse_library(text: str, *, source: str = "<string>") -> PatternLibrary:
    """Return the validated library of a TOML text (see the module's docstring).

    Raises
    ------
    PatternError
        On malformed TOML, unknown keys, bad names or labels, or a property (1) failure;
        the message starts with ``source``.

    Examples
    --------
    >>> text = '[[pattern]]\\nname = "hall"\\ntype = "O"\\nlabels = ["W_E", "W_W"]'
    >>> library = parse_library(text)
    >>> library.frame("oriented"), library.compatible(["W_E"])
    (Frame(['hall']), ('hall',))
    >>> parse_library(text.replace("W_W", "W_Q"), source="mine.toml")
    Traceback (most recent call last):
    ...
    tbmap.errors.PatternError: mine.toml: pattern[0]: pattern hall has unknown atomic labels W_Q;...
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = f"{source}: malformed TOML: {exc}"
        raise PatternError(msg) from exc
    try:
        library = _library_from_dict(data)
        library.validate()
    except PatternError as exc:
        msg = f"{source}: {exc}"
        raise PatternError(msg) from exc
    return library


def load_library(path: str | Path) -> PatternLibrary:
    """Return the validated library of a TOML file (see :func:`parse_library`)."""
    path = Path(path)
    return parse_library(path.read_text(encoding="utf-8"), source=str(path))


def _library_from_dict(data: Mapping[str, object]) -> PatternLibrary:
    unknown = sorted(set(data) - {"types", "include_default", "pattern"})
    if unknown:
        msg = f"unknown keys {', '.join(unknown)} (known: types, include_default, pattern)"
        raise PatternError(msg)
    include = data.get("include_default", False)
    if not isinstance(include, bool):
        msg = f"include_default must be true or false, got {include!r}"
        raise PatternError(msg)
    entries = data.get("pattern", [])
    if not isinstance(entries, list):
        msg = "pattern must be an array of tables ([[pattern]])"
        raise PatternError(msg)
    patterns: list[Pattern] = list(default_library().patterns) if include else []
    for i, entry in enumerate(entries):
        patterns.append(_pattern_from_dict(entry, i))
    types = data.get("types")
    if types is None:
        chosen: Sequence[str] = PATTERN_TYPES if include else ()
        if include:
            chosen = list(PATTERN_TYPES) + [
                p.type_name for p in patterns if p.type_name not in PATTERN_TYPES
            ]
            chosen = list(dict.fromkeys(chosen))
    elif isinstance(types, list) and all(isinstance(t, str) for t in types):
        chosen = types
    else:
        msg = "types must be a list of type names"
        raise PatternError(msg)
    if len(set(chosen)) != len(chosen):
        msg = f"types lists a type twice: {chosen}"
        raise PatternError(msg)
    return PatternLibrary(tuple(patterns), tuple(chosen))


def _pattern_from_dict(entry: object, index: int) -> Pattern:
    where = f"pattern[{index}]"
    if not isinstance(entry, dict):
        msg = f"{where} must be a table with name, type and labels"
        raise PatternError(msg)
    keys = set(entry)
    if keys != {"name", "type", "labels"}:
        missing = sorted({"name", "type", "labels"} - keys)
        extra = sorted(keys - {"name", "type", "labels"})
        parts = [f"missing {', '.join(missing)}"] if missing else []
        parts += [f"unknown {', '.join(extra)}"] if extra else []
        msg = f"{where} needs exactly the keys name, type, labels ({'; '.join(parts)})"
        raise PatternError(msg)
    labels = entry["labels"]
    if not isinstance(labels, list) or not all(isinstance(label, str) for label in labels):
        msg = f"{where}: labels must be a list of atomic labels"
        raise PatternError(msg)
    if len(set(labels)) != len(labels):
        msg = f"{where}: labels lists a label twice: {labels}"
        raise PatternError(msg)
    try:
        return Pattern(entry["name"], entry["type"], frozenset(labels))
    except PatternError as exc:
        msg = f"{where}: {exc}"
        raise PatternError(msg) from exc
