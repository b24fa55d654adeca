"""The belief core against a plain dict implementation and the peer libraries on PyPI.

Cases: the conjunctive combination of two assignments with k = 8, 64, 512 random focal
sets on frames of n = 5, 15, 20 elements (k is at most 2**n), and of teams of R = 2, 10,
100 assignments with 4 to 8 random focal sets each on the 15-element frame. Every
implementation's answer is checked against tbmap's (largest absolute difference of any
mass at most 1e-9); a disagreement is printed, not hidden. Then one dense fast Möbius
transform at n = 20 against the memory-bandwidth bound measured in the same run, and the
pignistic probability of a team of 100 whose conflict is 1 - 1e-20 against an exact
(rational) reference.

Peers (the ``bench`` extra): ``pybelief`` (``MassFunction.combine_conjunctive``, sparse
bitmask dicts) and ``py-dempster-shafer`` (``pyds``; ``combine_conjunctive(...,
normalization=False)``, dicts of frozensets). A peer that is not installed is skipped.
"""

from __future__ import annotations

import functools
import importlib.util
import statistics
import time
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import numpy as np

from tbmap.belief import Frame, MassFunction, conjunctive, pignistic, superset_sum
from tbmap.belief._kernels import numba_available, set_numba

Result = dict[int, float]
Case = tuple[str, Frame, list[MassFunction]]

AGREEMENT = 1e-9


def _random_mass(frame: Frame, focal: int, rng: np.random.Generator) -> MassFunction:
    masks = rng.choice(np.arange(1, frame.full + 1), size=min(focal, frame.full), replace=False)
    weights = rng.dirichlet(np.ones(masks.size))
    return MassFunction(frame, dict(zip(masks.tolist(), weights.tolist(), strict=True)))


def _cases(rng: np.random.Generator) -> list[Case]:
    cases: list[Case] = []
    for n in (5, 15, 20):
        frame = Frame([f"e{i}" for i in range(n)])
        for k in sorted({min(k, frame.full) for k in (8, 64, 512)}):  # 31 sets on n = 5
            ms = [_random_mass(frame, k, rng) for _ in range(2)]
            cases.append((f"n={n} k={k} R=2", frame, ms))
    frame = Frame([f"e{i}" for i in range(15)])
    for count in (2, 10, 100):
        team = [_random_mass(frame, int(rng.integers(4, 9)), rng) for _ in range(count)]
        cases.append((f"n=15 k=4..8 R={count}", frame, team))
    return cases


# --- implementations: each takes the prepared inputs and returns mask -> mass -----------


def _plain_dict(ms: list[dict[frozenset[int], float]]) -> dict[frozenset[int], float]:
    """The common way in Python: dicts of frozensets, every pair of focal sets."""
    result = ms[0]
    for m in ms[1:]:
        out: dict[frozenset[int], float] = {}
        for a, va in result.items():
            for b, vb in m.items():
                c = a & b
                out[c] = out.get(c, 0.0) + va * vb
        result = out
    return result


def _classic_fmt(rows: np.ndarray, inverse: bool) -> np.ndarray:
    """The textbook numpy superset-sum transform: one strided pass a bit, in place."""
    n = rows.shape[-1].bit_length() - 1
    for i in range(n):
        view = rows.reshape(rows.shape[0], -1, 2, 1 << i)
        if inverse:
            view[:, :, 0, :] -= view[:, :, 1, :]
        else:
            view[:, :, 0, :] += view[:, :, 1, :]
    return rows


def _numpy_fmt(frame: Frame, ms: list[MassFunction]) -> Result:
    """A plain numpy fast Möbius transform: product of commonalities, one inverse."""
    q = np.prod(_classic_fmt(np.stack([m.to_dense() for m in ms]), inverse=False), axis=0)
    m = _classic_fmt(q[None, :], inverse=True)[0]
    nonzero = np.flatnonzero(m)
    return dict(zip(nonzero.tolist(), m[nonzero].tolist(), strict=True))


def _without_numba(function: Callable[[], MassFunction]) -> MassFunction:
    """Run ``function`` on tbmap's numpy paths only."""
    previous = set_numba(False)
    try:
        return function()
    finally:
        set_numba(previous)


def _to_frozen(frame: Frame, m: MassFunction) -> dict[frozenset[int], float]:
    return {frozenset(i for i in range(len(frame)) if k >> i & 1): v for k, v in m.focal.items()}


def _from_frozen(result: dict[Any, float], index: dict[Any, int]) -> Result:
    out: Result = {}
    for s, v in result.items():
        mask = sum(1 << index[e] for e in s)
        out[mask] = out.get(mask, 0.0) + v
    return out


Timed = tuple[Callable[[], Any], Callable[[Any], Result]]


def _implementations(frame: Frame, ms: list[MassFunction]) -> dict[str, Timed]:
    """Each implementation: the timed call (its own result type) and the untimed conversion."""
    index = {i: i for i in range(len(frame))}
    frozen = [_to_frozen(frame, m) for m in ms]

    def ours(m: MassFunction) -> Result:
        return dict(m.focal)

    def from_frozen(result: dict[Any, float]) -> Result:
        return _from_frozen(result, index)

    def same(result: Result) -> Result:
        return result

    impls: dict[str, Timed] = {
        "tbmap": (lambda: conjunctive(*ms), ours),
        "tbmap numpy": (lambda: _without_numba(lambda: conjunctive(*ms)), ours),
        "plain dict": (lambda: _plain_dict(frozen), from_frozen),
        "numpy FMT": (lambda: _numpy_fmt(frame, ms), same),
    }
    if importlib.util.find_spec("pybelief") is not None:
        import pybelief

        peer = [pybelief.MassFunction(list(frame), dict(m.focal)) for m in ms]
        impls["pybelief"] = (
            lambda: functools.reduce(lambda a, b: a.combine_conjunctive(b), peer),
            lambda result: result.focal_elements(),
        )
    if importlib.util.find_spec("pyds") is not None:
        import pyds

        peer_ds = [pyds.MassFunction(f) for f in frozen]
        impls["pyds"] = (
            lambda: peer_ds[0].combine_conjunctive(peer_ds[1:], normalization=False),
            from_frozen,
        )
    return impls


def _median_ms(function: Callable[[], Any], reps: int, budget_s: float) -> tuple[float, Any]:
    times, result = [], function()
    spent = 0.0
    while len(times) < reps and (spent < budget_s or len(times) < 1):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
        spent += times[-1]
    return statistics.median(times) * 1e3, result


def _max_difference(a: Result, b: Result) -> float:
    return max((abs(a.get(k, 0.0) - b.get(k, 0.0)) for k in set(a) | set(b)), default=0.0)


def _combination_table(quick: bool) -> None:
    reps, budget = (3, 0.3) if quick else (15, 2.0)
    rng = np.random.default_rng(2024)
    columns = ["tbmap", "tbmap numpy", "plain dict", "numpy FMT", "pybelief", "pyds"]
    print("conjunctive combination, median ms (repetitions: up to", reps, "a case)")
    print("tbmap: as installed (numba kernels when numba is); tbmap numpy: numba switched off\n")
    print(
        "| case | " + " | ".join(columns) + " | fastest non-tbmap | its time / tbmap's |"
        " best peer / tbmap | best peer / tbmap numpy |"
    )
    print("|---" * (len(columns) + 5) + "|")
    problems: list[str] = []
    for label, frame, ms in _cases(rng):
        impls = _implementations(frame, ms)
        timings: dict[str, float] = {}
        ours: Result = {}
        for name in columns:
            if name not in impls:
                continue
            timed, convert = impls[name]
            timings[name], native = _median_ms(timed, reps, budget)
            result = convert(native)
            if name == "tbmap":
                ours = result
            elif (difference := _max_difference(ours, result)) > AGREEMENT:
                problems.append(f"{label}: {name} differs from tbmap by {difference:.3g}")
        peers = {k: v for k, v in timings.items() if k in ("pybelief", "pyds")}
        others = {k: v for k, v in timings.items() if not k.startswith("tbmap")}
        best = min(others, key=others.__getitem__)
        cells = [f"{timings[c]:.3g}" if c in timings else "-" for c in columns]
        ratios = [others[best] / timings["tbmap"]]
        if peers:
            best_peer = min(peers, key=peers.__getitem__)
            ratios += [
                peers[best_peer] / timings["tbmap"],
                peers[best_peer] / timings["tbmap numpy"],
            ]
        shown = " | ".join(f"{r:.2f}" for r in ratios)
        print(f"| {label} | " + " | ".join(cells) + f" | {best} | {shown} |")
    print()
    print("answers:", "all agree with tbmap to 1e-9" if not problems else "")
    for problem in problems:
        print("  DISAGREES:", problem)


def _bandwidth(quick: bool) -> None:
    n = 20
    reps = 5 if quick else 21
    vector = np.random.default_rng(0).random(1 << n)
    scratch = vector.copy()

    def seconds(function: Callable[[], object]) -> float:
        start = time.perf_counter()
        function()
        return time.perf_counter() - start

    def one_pass() -> float:  # read and write the vector once: the median of 5
        return statistics.median(
            seconds(lambda: np.multiply(scratch, 1.0, out=scratch)) for _ in range(5)
        )

    print(f"\none dense fast Möbius transform, n = {n} (2**{n} float64, {8 << n >> 20} MiB)")
    print("bound = n x one in-place pass over the vector, measured beside each transform\n")
    print("| transform | median ms | min ms | bound ms (median) | median ratio | min ratio |")
    print("|---|---|---|---|---|---|")
    backends = ["numpy"] + (["numba"] if numba_available() else [])
    for backend in backends:
        superset_sum(vector, backend=backend)  # compile / warm up
        times, bounds, ratios = [], [], []
        for _ in range(reps):
            bound = n * one_pass()
            took = seconds(lambda backend=backend: superset_sum(vector, backend=backend))
            times.append(took)
            bounds.append(bound)
            ratios.append(took / bound)
        print(
            f"| superset_sum ({backend}) | {statistics.median(times) * 1e3:.3g} "
            f"| {min(times) * 1e3:.3g} | {statistics.median(bounds) * 1e3:.3g} "
            f"| {statistics.median(ratios):.2f} | {min(times) / min(bounds):.2f} |"
        )


def _near_total_conflict() -> None:
    frame = Frame(["a", "b", "c"])
    rng = np.random.default_rng(7)
    team = []
    for _ in range(100):
        p = float(rng.uniform(0.55, 0.7))
        team.append(MassFunction(frame, {"a": p, "b": 0.99 - p, frame.full: 0.01}))
    exact: dict[int, Fraction] = {k: Fraction(v) for k, v in team[0].focal.items()}
    for m in team[1:]:
        nxt: dict[int, Fraction] = {}
        for a, va in exact.items():
            for b, vb in m.focal.items():
                nxt[a & b] = nxt.get(a & b, Fraction(0)) + va * Fraction(vb)
        exact = nxt
    total = sum(v for k, v in exact.items() if k)
    exact_b = float(sum(v / k.bit_count() for k, v in exact.items() if k & 2) / total)
    print(f"\nteam of 100, conflict 1 - {float(total):.3g}: BetP(b) (exact {exact_b:.6g})\n")
    print("| implementation | BetP(b) | relative error |")
    print("|---|---|---|")
    ours = _show(lambda: pignistic(conjunctive(*team))["b"])
    rows: list[tuple[str, float | str]] = [("tbmap", ours)]
    if importlib.util.find_spec("pybelief") is not None:
        import pybelief

        peer = [pybelief.MassFunction(list(frame), dict(m.focal)) for m in team]
        combined = functools.reduce(lambda x, y: x.combine_conjunctive(y), peer)
        rows.append(("pybelief", _show(lambda: combined.pignistic()["b"])))
    if importlib.util.find_spec("pyds") is not None:
        import pyds

        ds = [pyds.MassFunction(_to_frozen(frame, m)) for m in team]
        joint = ds[0].combine_conjunctive(ds[1:], normalization=False)
        rows.append(("pyds", _show(lambda: joint.pignistic()[frozenset({1})])))
    for name, value in rows:
        if isinstance(value, float):
            print(f"| {name} | {value:.6g} | {abs(value - exact_b) / exact_b:.2g} |")
        else:
            print(f"| {name} | {value} | - |")


def _show(function: Callable[[], float]) -> float | str:
    try:
        return float(function())
    except Exception as exc:  # a peer's failure is a result to report
        return f"fails: {type(exc).__name__}: {exc}"


def run(quick: bool) -> None:
    """Print the tables: combinations, the transform's bandwidth ratio, near-total conflict."""
    accel = "numba kernel" if numba_available() else "numpy only (numba not installed)"
    print(f"tbmap transforms: {accel}; numpy {np.__version__}\n")
    _combination_table(quick)
    _bandwidth(quick)
    _near_total_conflict()
