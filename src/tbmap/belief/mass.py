"""Mass functions (basic belief assignments) on a frame, stored sparsely by focal set."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Iterator, Mapping
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tbmap.belief.frame import Frame, Subset
from tbmap.errors import FrameMismatchError, InvalidFrameError, InvalidMassError

__all__ = ["SUM_TOLERANCE", "MassFunction", "check_same_frame"]

SUM_TOLERANCE = 1e-9
"""Masses must sum to 1 within this absolute tolerance."""


class MassFunction:
    """An immutable mass function m: 2**Omega -> [0, 1] summing to 1.

    Parameters
    ----------
    frame : Frame
        The frame of discernment.
    masses : mapping of subset to float
        Subsets as int bitmasks or iterables of names; keys naming the same set add up.
        Masses must be finite and non-negative and sum to 1 within 1e-9; zero masses are
        dropped. The empty set may carry mass: in the TBM it is the conflict.

    Examples
    --------
    >>> frame = Frame(["a", "b", "c"])
    >>> m = MassFunction(frame, {("a",): 0.6, ("a", "b", "c"): 0.4})
    >>> m[["a"]], m[frame.full], m[0]
    (0.6, 0.4, 0.0)
    >>> m.conflict
    0.0
    """

    __slots__ = ("_focal", "_frame", "_masks", "_values")

    _frame: Frame
    _focal: Mapping[int, float] | None  # built from the arrays on first use
    _masks: NDArray[np.uint64] | None  # built from the dict on first use
    _values: NDArray[np.float64] | None

    def __init__(self, frame: Frame, masses: Mapping[Any, float]) -> None:
        if not isinstance(frame, Frame):
            msg = f"frame must be a Frame, got {type(frame).__name__}"
            raise InvalidFrameError(msg)
        total: dict[int, float] = {}
        for subset, value in masses.items():
            try:
                mask = frame.mask(subset)
            except InvalidFrameError as exc:
                msg = f"focal set {subset!r}: {exc}"
                raise InvalidMassError(msg) from exc
            try:
                mass = float(value)
            except (TypeError, ValueError) as exc:
                msg = f"mass of {frame.format(mask)} is not a number: {value!r}"
                raise InvalidMassError(msg) from exc
            if not math.isfinite(mass) or mass < 0.0:
                msg = f"mass of {frame.format(mask)} must be finite and >= 0, got {mass!r}"
                raise InvalidMassError(msg)
            total[mask] = total.get(mask, 0.0) + mass
        focal = {mask: total[mask] for mask in sorted(total) if total[mask] > 0.0}
        _init(self, frame, focal)
        s = math.fsum(focal.values())
        if abs(s - 1.0) > SUM_TOLERANCE:
            msg = f"masses must sum to 1 (within {SUM_TOLERANCE:g}), they sum to {s!r}"
            raise InvalidMassError(msg)

    @classmethod
    def _trusted(cls, frame: Frame, focal: dict[int, float]) -> MassFunction:
        """Build from a checked, sorted dict of positive masses (the rules' fast path)."""
        m = cls.__new__(cls)
        _init(m, frame, focal)
        return m

    @classmethod
    def _from_arrays(
        cls, frame: Frame, masks: NDArray[np.uint64], values: NDArray[np.float64]
    ) -> MassFunction:
        """Build from unique masks and their masses, dropping zeros (the rules' fast path)."""
        keep = values > 0.0
        masks, values = masks[keep], values[keep]
        if masks.size > 1 and np.any(masks[1:] <= masks[:-1]):
            order = np.argsort(masks, kind="stable")
            masks, values = masks[order], values[order]
        masks = np.array(masks, dtype=np.uint64)
        values = np.array(values, dtype=np.float64)
        masks.flags.writeable = False
        values.flags.writeable = False
        m = cls.__new__(cls)
        object.__setattr__(m, "_frame", frame)
        object.__setattr__(m, "_focal", None)
        object.__setattr__(m, "_masks", masks)
        object.__setattr__(m, "_values", values)
        return m

    # --- constructors -------------------------------------------------------------------

    @classmethod
    def vacuous(cls, frame: Frame) -> MassFunction:
        """Return total ignorance, m(Omega) = 1: the conjunctive rule's neutral element."""
        return cls._trusted(frame, {frame.full: 1.0})

    @classmethod
    def categorical(cls, frame: Frame, subset: Subset) -> MassFunction:
        """Return the assignment with all mass on ``subset``."""
        return cls._trusted(frame, {frame.mask(subset): 1.0})

    @classmethod
    def from_dense(cls, frame: Frame, vector: ArrayLike) -> MassFunction:
        """Return the mass function of a dense vector of length 2**n indexed by mask."""
        v = np.asarray(vector, dtype=np.float64)
        size = 1 << len(frame)
        if v.shape != (size,):
            msg = f"a dense mass vector on {len(frame)} elements has shape ({size},), got {v.shape}"
            raise InvalidMassError(msg)
        nonzero = np.flatnonzero(v)
        return cls(frame, dict(zip(nonzero.tolist(), v[nonzero].tolist(), strict=True)))

    def to_dense(self) -> NDArray[np.float64]:
        """Return the masses as a dense vector of length 2**n indexed by mask (a copy)."""
        if len(self._frame) > 30:
            msg = f"a dense vector on {len(self._frame)} elements would not fit in memory"
            raise InvalidMassError(msg)
        v = np.zeros(1 << len(self._frame))
        v[self.masks.astype(np.int64)] = self.values
        return v

    # --- access -------------------------------------------------------------------------

    @property
    def frame(self) -> Frame:
        """The frame of discernment."""
        return self._frame

    @property
    def focal(self) -> Mapping[int, float]:
        """The focal sets (mask -> positive mass), sorted by mask; read-only."""
        return self._focal_map()

    def _focal_map(self) -> Mapping[int, float]:
        focal = self._focal
        if focal is None:
            mapping = dict(zip(self.masks.tolist(), self.values.tolist(), strict=True))
            focal = MappingProxyType(mapping)
            object.__setattr__(self, "_focal", focal)
        return focal

    @property
    def conflict(self) -> float:
        """The mass of the empty set: in the TBM, the conflict between the sources."""
        if self._focal is not None:
            return self._focal.get(0, 0.0)
        masks = self.masks
        return float(self.values[0]) if masks.size and masks[0] == 0 else 0.0

    @property
    def masks(self) -> NDArray[np.uint64]:
        """The focal sets' masks as a read-only array, sorted."""
        if self._masks is None:
            focal = self._focal_map()
            masks = np.fromiter(focal.keys(), dtype=np.uint64, count=len(focal))
            values = np.fromiter(focal.values(), dtype=np.float64, count=len(focal))
            masks.flags.writeable = False
            values.flags.writeable = False
            object.__setattr__(self, "_masks", masks)
            object.__setattr__(self, "_values", values)
            return masks
        return self._masks

    @property
    def values(self) -> NDArray[np.float64]:
        """The focal sets' masses as a read-only array, in the order of :attr:`masks`."""
        if self._values is None:
            self.masks  # noqa: B018  (builds both arrays)
        assert self._values is not None
        return self._values

    def __getitem__(self, subset: Subset) -> float:
        return self._focal_map().get(self._frame.mask(subset), 0.0)

    def __iter__(self) -> Iterator[int]:
        return iter(self._focal_map())

    def __len__(self) -> int:
        return len(self._focal) if self._focal is not None else int(self.masks.size)

    def __setattr__(self, name: str, value: object) -> None:
        msg = "MassFunction is immutable"
        raise AttributeError(msg)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MassFunction):
            return NotImplemented
        return self._frame == other._frame and dict(self.focal) == dict(other.focal)

    def __hash__(self) -> int:
        return hash((self._frame, tuple(self.focal.items())))

    def __reduce__(self) -> tuple[type[MassFunction], tuple[Frame, dict[int, float]]]:
        return (MassFunction, (self._frame, dict(self.focal)))

    def __repr__(self) -> str:
        body = ", ".join(f"{self._frame.format(k)}: {v:.6g}" for k, v in self.focal.items())
        return f"MassFunction({{{body}}})"

    def isclose(self, other: MassFunction, *, atol: float = 1e-12) -> bool:
        """Return whether both are on one frame and every mass differs by at most ``atol``."""
        if self._frame != other._frame:
            return False
        keys = set(self.focal) | set(other.focal)
        return all(abs(self[k] - other[k]) <= atol for k in keys)

    def max_abs_difference(self, other: MassFunction) -> float:
        """Return the largest absolute difference of masses over all subsets."""
        if self._frame != other._frame:
            msg = "max_abs_difference needs mass functions on one frame"
            raise InvalidMassError(msg)
        keys = set(self.focal) | set(other.focal)
        return max((abs(self[k] - other[k]) for k in keys), default=0.0)

    def format(self, digits: int = 4) -> str:
        """Return a compact one-line text form: ``{a}=0.6;{a,b,c}=0.4``."""
        return ";".join(f"{self._frame.format(k)}={v:.{digits}g}" for k, v in self.focal.items())

    # --- JSON ---------------------------------------------------------------------------

    def to_json_dict(self) -> dict[str, Any]:
        """Return the JSON-ready form ``{"frame": [...], "masses": [{"set", "mass"}]}``."""
        return {
            "frame": list(self._frame.elements),
            "masses": [
                {"set": list(self._frame.names(k)), "mass": v} for k, v in self.focal.items()
            ],
        }

    def to_json(self, *, indent: int | None = None) -> str:
        """Return the JSON text of :meth:`to_json_dict`."""
        return json.dumps(self.to_json_dict(), indent=indent)

    @classmethod
    def from_json_dict(cls, data: object) -> MassFunction:
        """Return the mass function of a parsed JSON object; raise on any malformed part."""
        if not isinstance(data, dict):
            msg = 'a mass function is a JSON object with "frame" and "masses"'
            raise InvalidMassError(msg)
        unknown = set(data) - {"frame", "masses"}
        if unknown or "frame" not in data or "masses" not in data:
            msg = 'a mass function has exactly the keys "frame" and "masses"'
            raise InvalidMassError(msg)
        names = data["frame"]
        if not isinstance(names, list):
            msg = '"frame" must be a list of element names'
            raise InvalidMassError(msg)
        try:
            frame = Frame(names)
        except InvalidFrameError as exc:
            raise InvalidMassError(str(exc)) from exc
        entries = data["masses"]
        if not isinstance(entries, list):
            msg = '"masses" must be a list of {"set": [...], "mass": number}'
            raise InvalidMassError(msg)
        masses: list[tuple[int, float]] = []
        for i, entry in enumerate(entries):
            if not isinstance(entry, dict) or set(entry) != {"set", "mass"}:
                msg = f'masses[{i}] must be an object with keys "set" and "mass"'
                raise InvalidMassError(msg)
            subset, value = entry["set"], entry["mass"]
            if not isinstance(subset, list) or not all(isinstance(n, str) for n in subset):
                msg = f'masses[{i}]["set"] must be a list of element names'
                raise InvalidMassError(msg)
            if isinstance(value, bool) or not isinstance(value, int | float):
                msg = f'masses[{i}]["mass"] must be a number, got {value!r}'
                raise InvalidMassError(msg)
            try:
                masses.append((frame.mask(subset), float(value)))
            except InvalidFrameError as exc:
                msg = f"masses[{i}]: {exc}"
                raise InvalidMassError(msg) from exc
        summed: dict[int, float] = {}
        for mask, value in masses:
            if not math.isfinite(value) or value < 0.0:
                msg = f"mass of {frame.format(mask)} must be finite and >= 0, got {value!r}"
                raise InvalidMassError(msg)
            summed[mask] = summed.get(mask, 0.0) + value
        return cls(frame, summed)

    @classmethod
    def from_json(cls, text: str) -> MassFunction:
        """Return the mass function of a JSON text (see :meth:`to_json_dict`)."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            msg = f"malformed JSON: {exc}"
            raise InvalidMassError(msg) from exc
        return cls.from_json_dict(data)


def _init(m: MassFunction, frame: Frame, focal: dict[int, float]) -> None:
    object.__setattr__(m, "_frame", frame)
    object.__setattr__(m, "_focal", MappingProxyType(focal))
    object.__setattr__(m, "_masks", None)
    object.__setattr__(m, "_values", None)


def check_same_frame(masses: Iterable[MassFunction]) -> Frame:
    """Return the frame shared by ``masses``; raise ``FrameMismatchError`` otherwise."""
    frame: Frame | None = None
    for i, m in enumerate(masses):
        if not isinstance(m, MassFunction):
            msg = f"argument {i} is not a MassFunction but {type(m).__name__}"
            raise TypeError(msg)
        if frame is None:
            frame = m.frame
        elif m.frame != frame:
            msg = f"mass function {i} is on frame {list(m.frame)}, the first on {list(frame)}"
            raise FrameMismatchError(msg)
    if frame is None:
        msg = "at least one mass function is needed"
        raise InvalidMassError(msg)
    return frame
