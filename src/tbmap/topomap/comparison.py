"""Found places against the true ones (SPEC section 11)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from tbmap.topomap.places import Place

__all__ = ["PlaceComparison", "compare_places"]


@dataclass(frozen=True, slots=True)
class PlaceComparison:
    """The alignment of found places with the true place sequence.

    Attributes
    ----------
    true, found : int
        How many true and found places there are.
    correct : int
        True places matched by a found place of the same pattern.
    matches : tuple of (int, int)
        The aligned pairs (index of the true place, index of the found place).
    missed : tuple of int
        Indices of true places no found place matched.
    wrong : tuple of int
        Indices of found places that matched no true place.
    """

    true: int
    found: int
    correct: int
    matches: tuple[tuple[int, int], ...]
    missed: tuple[int, ...]
    wrong: tuple[int, ...]

    @property
    def exact(self) -> bool:
        """Whether the found places are exactly the true places, in order."""
        return self.correct == self.true == self.found


def _overlap(a: Place, b: Place, slack_s: float) -> bool:
    return a.start_s - slack_s <= b.end_s and b.start_s - slack_s <= a.end_s


def compare_places(
    true: Sequence[Place], found: Sequence[Place], *, slack_s: float = 0.0
) -> PlaceComparison:
    """Align found places with true places, in order, and count the matches.

    A found place can match a true place when both have the same pattern and their time
    spans overlap (each widened by ``slack_s`` seconds). Among the order-preserving
    alignments, the one with most matches is taken (a longest common subsequence).

    Examples
    --------
    >>> def p(pattern, start, end):
    ...     return Place(pattern, 0.0, 0.0, start, end, 0, 0, 1)
    >>> true = [p("O:NS", 0, 9), p("T:ESW", 10, 19), p("O:EW", 20, 29)]
    >>> found = [p("O:NS", 0, 8), p("L:ES", 11, 12), p("O:EW", 21, 29)]
    >>> c = compare_places(true, found)
    >>> c.correct, c.missed, c.wrong
    (2, (1,), (1,))
    """
    n, k = len(true), len(found)
    best = [[0] * (k + 1) for _ in range(n + 1)]
    for i in range(n - 1, -1, -1):
        for j in range(k - 1, -1, -1):
            skip = max(best[i + 1][j], best[i][j + 1])
            if true[i].pattern == found[j].pattern and _overlap(true[i], found[j], slack_s):
                skip = max(skip, best[i + 1][j + 1] + 1)
            best[i][j] = skip
    matches: list[tuple[int, int]] = []
    i = j = 0
    while i < n and j < k:
        pair = true[i].pattern == found[j].pattern and _overlap(true[i], found[j], slack_s)
        if pair and best[i][j] == best[i + 1][j + 1] + 1:
            matches.append((i, j))
            i, j = i + 1, j + 1
        elif best[i + 1][j] >= best[i][j + 1]:
            i += 1
        else:
            j += 1
    matched_true = {a for a, _ in matches}
    matched_found = {b for _, b in matches}
    return PlaceComparison(
        true=n,
        found=k,
        correct=len(matches),
        matches=tuple(matches),
        missed=tuple(a for a in range(n) if a not in matched_true),
        wrong=tuple(b for b in range(k) if b not in matched_found),
    )
