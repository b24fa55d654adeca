"""Evidence and decision: the two-step procedure against the joint one (paper IV-E).

The paper splits the decision in two steps to keep the frame small. This measures, for
teams of N robots at a T-junction (each robot sees one or two of its labels), the median
time of a whole decision by each procedure, and the ratio two-step / joint; the joint
procedure, on the 15-element frame, is the baseline measured in the same run.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

from tbmap.evidence import assign, decide_joint, decide_two_step

_VIEWS = ["W_N C_SE", "C_SW", "W_N", "C_SE C_SW", "C_SE", "W_N C_SW"]


def _median_s(call: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def run(quick: bool) -> None:
    """Print the table of medians (milliseconds) and ratios."""
    repeats = 5 if quick else 31
    print(f"median of {repeats} runs, milliseconds")
    print(f"{'case':<28} {'joint':>9} {'two-step':>9} {'ratio':>7}")
    one = _median_s(lambda: assign("W_N C_SE"), repeats * 10)
    one_type = _median_s(lambda: assign("W_N C_SE", frame="type"), repeats * 10)
    print(
        f"{'assign, 1 robot':<28} {one * 1e3:>9.3f} {one_type * 1e3:>9.3f} {one_type / one:>7.2f}"
    )
    for n in (2, 4, 8, 16):
        robots = [_VIEWS[i % len(_VIEWS)] for i in range(n)]
        joint = _median_s(lambda robots=robots: decide_joint(robots), repeats)
        two = _median_s(lambda robots=robots: decide_two_step(robots), repeats)
        label = f"decide, {n} robots"
        print(f"{label:<28} {joint * 1e3:>9.3f} {two * 1e3:>9.3f} {two / joint:>7.2f}")
    print("(the assign row compares the oriented frame (joint) with the type frame)")
