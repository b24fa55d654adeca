"""Frames of discernment: ordered element names and subsets as integer bitmasks."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

from tbmap.errors import InvalidFrameError

__all__ = ["MAX_ELEMENTS", "Frame", "Subset"]

MAX_ELEMENTS = 64
"""A frame holds at most this many elements, so a subset fits one unsigned 64-bit mask."""

Subset = int | Iterable[str]
"""A subset of a frame: an int bitmask (bit i is element i) or an iterable of names."""

_FORBIDDEN = frozenset(",;\"'{}[]")


def _check_name(name: object, position: int) -> str:
    if not isinstance(name, str):
        msg = f"frame element {position} must be a string, got {name!r}"
        raise InvalidFrameError(msg)
    if not name or name != name.strip() or any(c.isspace() or c in _FORBIDDEN for c in name):
        msg = (
            f"frame element {position} has an invalid name {name!r}: names are non-empty "
            "and hold no white space nor any of , ; \" ' { } [ ]"
        )
        raise InvalidFrameError(msg)
    return name


class Frame:
    """A frame of discernment Omega: 1 to 64 ordered, unique element names.

    Subsets of the frame are integer bitmasks: bit ``i`` stands for ``names[i]``, so the
    empty set is ``0`` and Omega is :attr:`full`. Frames compare equal by their names.

    Parameters
    ----------
    names : iterable of str
        The elements, in order. Names are non-empty and hold no white space or
        punctuation that the compact text formats use (``, ; " ' { } [ ]``).

    Examples
    --------
    >>> frame = Frame(["a", "b", "c"])
    >>> frame.mask(["a", "c"])
    5
    >>> frame.names(5)
    ('a', 'c')
    >>> frame.full, len(frame)
    (7, 3)
    """

    __slots__ = ("_full", "_index", "_names")

    _names: tuple[str, ...]
    _index: dict[str, int]
    _full: int

    def __init__(self, names: Iterable[str]) -> None:
        if isinstance(names, str):
            msg = f"Frame takes an iterable of names, not the single string {names!r}"
            raise InvalidFrameError(msg)
        checked = tuple(_check_name(name, i) for i, name in enumerate(names))
        if not 1 <= len(checked) <= MAX_ELEMENTS:
            msg = f"a frame holds 1 to {MAX_ELEMENTS} elements, got {len(checked)}"
            raise InvalidFrameError(msg)
        index: dict[str, int] = {}
        for i, name in enumerate(checked):
            if name in index:
                msg = f"frame element {name!r} appears twice (positions {index[name]} and {i})"
                raise InvalidFrameError(msg)
            index[name] = i
        object.__setattr__(self, "_names", checked)
        object.__setattr__(self, "_index", index)
        object.__setattr__(self, "_full", (1 << len(checked)) - 1)

    def __setattr__(self, name: str, value: object) -> None:
        msg = "Frame is immutable"
        raise AttributeError(msg)

    @property
    def elements(self) -> tuple[str, ...]:
        """The element names, in order."""
        return self._names

    @property
    def full(self) -> int:
        """The bitmask of Omega, the whole frame."""
        return self._full

    def __len__(self) -> int:
        return len(self._names)

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Frame):
            return NotImplemented
        return self._names == other._names

    def __hash__(self) -> int:
        return hash(self._names)

    def __repr__(self) -> str:
        return f"Frame({list(self._names)!r})"

    def __reduce__(self) -> tuple[type[Frame], tuple[tuple[str, ...]]]:
        return (Frame, (self._names,))

    def index(self, name: str) -> int:
        """Return the position of element ``name``; raise when it is not in the frame."""
        try:
            return self._index[name]
        except KeyError:
            msg = f"{name!r} is not an element of the frame {list(self._names)}"
            raise InvalidFrameError(msg) from None

    def mask(self, subset: Subset) -> int:
        """Return the bitmask of ``subset`` (an int bitmask is checked and returned).

        A single string is taken as one element name, not as its characters.
        """
        if isinstance(subset, bool):
            msg = f"a subset is a bitmask or names, not the boolean {subset!r}"
            raise InvalidFrameError(msg)
        if isinstance(subset, int):
            if subset < 0 or subset > self._full:
                msg = f"bitmask {subset} is not a subset of a frame of {len(self)} elements"
                raise InvalidFrameError(msg)
            return subset
        if isinstance(subset, str):
            return 1 << self.index(subset)
        result = 0
        for name in subset:
            result |= 1 << self.index(name)
        return result

    def names(self, mask: int) -> tuple[str, ...]:
        """Return the element names of the subset ``mask``, in frame order."""
        mask = self.mask(mask)
        return tuple(name for i, name in enumerate(self._names) if mask >> i & 1)

    def format(self, mask: int) -> str:
        """Return a compact text form of a subset: ``{a,b}``, ``{}`` for the empty set."""
        return "{" + ",".join(self.names(mask)) + "}"
