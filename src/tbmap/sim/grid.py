"""Office maps on a grid: free and solid cells, their walls and ground-truth patterns.

Conventions (SPEC section 2): ``#`` is solid, ``.`` is free floor; row 0 is the map's
first line (north), column 0 its first character (west). The world's origin is the map's
south-west corner, so cell ``(row, col)`` has its centre at
``x = (col + 0.5) * cell_m``, ``y = (rows - row - 0.5) * cell_m``. Outside the grid is
solid.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from tbmap.errors import ScenarioError
from tbmap.patterns import oriented_frame

__all__ = [
    "PATTERN_NAMES",
    "SIDE_STEPS",
    "GridMap",
    "OpenHallWarning",
    "pattern_name",
]

SIDE_STEPS: dict[str, tuple[int, int]] = {"N": (-1, 0), "E": (0, 1), "S": (1, 0), "W": (0, -1)}
"""The (row, col) step to the 4-neighbour on each side, sides in ``NESW`` order."""

PATTERN_NAMES: tuple[str, ...] = oriented_frame().elements
"""The 15 oriented pattern names of SPEC section 1 (the pattern library's frame)."""


class OpenHallWarning(UserWarning):
    """A map holds a 2x2 block of free cells: an open hall is none of the five patterns."""


def pattern_name(open_sides: str) -> str | None:
    """Return the oriented pattern named by a cell's open sides (the open-sides rule).

    Parameters
    ----------
    open_sides : str
        Letters of ``NESW``, any order, no repeats.

    Returns
    -------
    str or None
        ``"D:N"``, ``"O:NS"``, ``"L:ES"``, ``"T:NEW"``, ``"X:NESW"``...; ``None`` for no
        open side (not a place).

    Examples
    --------
    >>> pattern_name("SN"), pattern_name("WN"), pattern_name("WSE"), pattern_name("")
    ('O:NS', 'L:NW', 'T:ESW', None)
    """
    sides = "".join(side for side in "NESW" if side in open_sides)
    if len(sides) != len(open_sides) or len(set(open_sides)) != len(open_sides):
        msg = f"open sides must be distinct letters of NESW, got {open_sides!r}"
        raise ValueError(msg)
    if not sides:
        return None
    if len(sides) == 1:
        kind = "D"
    elif len(sides) == 2:
        kind = "O" if sides in ("NS", "EW") else "L"
    elif len(sides) == 3:
        kind = "T"
    else:
        kind = "X"
    return f"{kind}:{sides}"


def _merge_runs(keys: list[tuple[int, int]]) -> list[tuple[int, int, int]]:
    """Merge unit edges ``(line, start)`` into runs ``(line, start, stop)``."""
    runs: list[tuple[int, int, int]] = []
    for line, start in sorted(keys):
        if runs and runs[-1][0] == line and runs[-1][2] == start:
            runs[-1] = (line, runs[-1][1], start + 1)
        else:
            runs.append((line, start, start + 1))
    return runs


@dataclass(frozen=True, slots=True)
class GridMap:
    """An office map: a grid of free and solid square cells.

    Parameters
    ----------
    rows : tuple of str
        The grid, one string per row, all of one length, only ``#`` and ``.``.
    cell_m : float
        Side of a cell, metres (> 0).

    Examples
    --------
    >>> grid = GridMap.from_text('''
    ... ###
    ... #.#
    ... #.#
    ... ###''', cell_m=1.5)
    >>> grid.shape, grid.pattern(1, 1), grid.pattern(2, 1)
    ((4, 3), 'D:S', 'D:N')
    >>> grid.cell_centre(2, 1)
    (2.25, 2.25)
    >>> grid.cell_at(2.25, 2.25)
    (2, 1)
    """

    rows: tuple[str, ...]
    cell_m: float = 1.5
    free: NDArray[np.bool_] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        rows = tuple(self.rows)
        if not rows:
            msg = "the map has no rows"
            raise ScenarioError(msg)
        width = len(rows[0])
        if width == 0:
            msg = "the map's rows are empty"
            raise ScenarioError(msg)
        for index, row in enumerate(rows):
            if len(row) != width:
                msg = f"ragged rows: row {index} has {len(row)} characters, row 0 has {width}"
                raise ScenarioError(msg)
            bad = sorted(set(row) - {"#", "."})
            if bad:
                msg = (
                    f"row {index} holds {', '.join(repr(c) for c in bad)}: "
                    "only '#' (solid) and '.' (free) are allowed"
                )
                raise ScenarioError(msg)
        cell_m = float(self.cell_m)
        if not (math.isfinite(cell_m) and cell_m > 0.0):
            msg = f"cell must be a positive number of metres, got {self.cell_m!r}"
            raise ScenarioError(msg)
        free = np.array([[c == "." for c in row] for row in rows], dtype=bool)
        free.flags.writeable = False
        object.__setattr__(self, "rows", rows)
        object.__setattr__(self, "cell_m", cell_m)
        object.__setattr__(self, "free", free)

    @classmethod
    def from_text(cls, text: str, *, cell_m: float = 1.5) -> GridMap:
        """Parse a map from text; blank leading and trailing lines are dropped."""
        lines = [line.rstrip("\r") for line in text.split("\n")]
        while lines and not lines[0].strip():
            lines.pop(0)
        while lines and not lines[-1].strip():
            lines.pop()
        return cls(tuple(lines), cell_m)

    @property
    def shape(self) -> tuple[int, int]:
        """Number of (rows, columns)."""
        return (len(self.rows), len(self.rows[0]))

    @property
    def size_m(self) -> tuple[float, float]:
        """Extent of the map (width east, height north), metres."""
        n_rows, n_cols = self.shape
        return (n_cols * self.cell_m, n_rows * self.cell_m)

    def is_free(self, row: int, col: int) -> bool:
        """Return whether ``(row, col)`` is a free cell inside the grid."""
        n_rows, n_cols = self.shape
        return 0 <= row < n_rows and 0 <= col < n_cols and bool(self.free[row, col])

    def cell_centre(self, row: int, col: int) -> tuple[float, float]:
        """Return the world position (x, y) of a cell's centre, metres."""
        return ((col + 0.5) * self.cell_m, (self.shape[0] - row - 0.5) * self.cell_m)

    def cell_at(self, x_m: float, y_m: float) -> tuple[int, int]:
        """Return the (row, col) holding the world point (x, y); may lie outside the grid."""
        col = math.floor(x_m / self.cell_m)
        row = self.shape[0] - 1 - math.floor(y_m / self.cell_m)
        return (row, col)

    def cells_at(self, points_m: NDArray[np.float64]) -> NDArray[np.int64]:
        """Return the (row, col) of many world points.

        Parameters
        ----------
        points_m : ndarray, shape (M, 2), metres, world frame

        Returns
        -------
        ndarray of int, shape (M, 2)
        """
        points = np.asarray(points_m, dtype=float).reshape(-1, 2)
        col = np.floor(points[:, 0] / self.cell_m).astype(np.int64)
        row = self.shape[0] - 1 - np.floor(points[:, 1] / self.cell_m).astype(np.int64)
        return np.column_stack([row, col])

    def open_sides(self, row: int, col: int) -> str:
        """Return the sides (in ``NESW`` order) of a free cell whose neighbour is free."""
        if not self.is_free(row, col):
            msg = f"cell ({row}, {col}) is not a free cell of the map"
            raise ScenarioError(msg)
        return "".join(
            side
            for side, (d_row, d_col) in SIDE_STEPS.items()
            if self.is_free(row + d_row, col + d_col)
        )

    def pattern(self, row: int, col: int) -> str | None:
        """Return the ground-truth oriented pattern of a free cell (``None``: not a place)."""
        return pattern_name(self.open_sides(row, col))

    def patterns(self) -> dict[tuple[int, int], str]:
        """Return the ground-truth pattern of every free cell that is a place."""
        result: dict[tuple[int, int], str] = {}
        for row, col in zip(*np.nonzero(self.free), strict=True):
            name = self.pattern(int(row), int(col))
            if name is not None:
                result[(int(row), int(col))] = name
        return result

    def pattern_grid(self) -> NDArray[np.str_]:
        """Return the pattern of every cell as an array of str, ``""`` where none."""
        out = np.full(self.shape, "", dtype="<U6")
        for (row, col), name in self.patterns().items():
            out[row, col] = name
        return out

    def open_halls(self) -> list[tuple[int, int]]:
        """Return the top-left (row, col) of every 2x2 block of free cells."""
        f = self.free
        block = f[:-1, :-1] & f[1:, :-1] & f[:-1, 1:] & f[1:, 1:]
        return [(int(r), int(c)) for r, c in zip(*np.nonzero(block), strict=True)]

    def warn_open_halls(self, *, source: str = "map") -> None:
        """Warn (:class:`OpenHallWarning`) about 2x2 blocks of free cells."""
        halls = self.open_halls()
        if halls:
            shown = ", ".join(f"({r}, {c})" for r, c in halls[:5])
            more = f" and {len(halls) - 5} more" if len(halls) > 5 else ""
            msg = (
                f"{source}: 2x2 blocks of free cells at rows/cols {shown}{more}: an open "
                "hall is none of the five patterns"
            )
            warnings.warn(msg, OpenHallWarning, stacklevel=2)

    def wall_segments(self) -> NDArray[np.float64]:
        """Return the walls: boundaries between free and solid cells, merged into segments.

        Returns
        -------
        ndarray, shape (S, 4), metres, world frame
            One row ``(x0, y0, x1, y1)`` per maximal straight wall segment.

        Examples
        --------
        >>> GridMap(("#.#",), cell_m=1.0).wall_segments().tolist()
        [[1.0, 0.0, 1.0, 1.0], [2.0, 0.0, 2.0, 1.0], [1.0, 1.0, 2.0, 1.0], [1.0, 0.0, 2.0, 0.0]]
        """
        n_rows, n_cols = self.shape
        padded = np.zeros((n_rows + 2, n_cols + 2), dtype=bool)
        padded[1:-1, 1:-1] = self.free
        # Vertical edges: between column j-1 and j of the padded grid, per row.
        vert = padded[1:-1, 1:] != padded[1:-1, :-1]  # shape (rows, cols + 1)
        horiz = padded[1:, 1:-1] != padded[:-1, 1:-1]  # shape (rows + 1, cols)
        # Vertical edge at grid line x = col, spanning row `row` (y from top).
        v_keys = [(int(c), int(r)) for r, c in zip(*np.nonzero(vert), strict=True)]
        h_keys = [(int(r), int(c)) for r, c in zip(*np.nonzero(horiz), strict=True)]
        cell = self.cell_m
        segments: list[tuple[float, float, float, float]] = []
        for col, row_start, row_stop in _merge_runs(v_keys):
            x = col * cell
            segments.append((x, (n_rows - row_stop) * cell, x, (n_rows - row_start) * cell))
        for row, col_start, col_stop in _merge_runs(h_keys):
            y = (n_rows - row) * cell
            segments.append((col_start * cell, y, col_stop * cell, y))
        out = np.array(segments, dtype=float).reshape(-1, 4)
        out.flags.writeable = False
        return out
