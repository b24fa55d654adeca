"""Fusion across a team: rounds, bytes and wall time to reach 1e-6, per strategy.

Teams of 10, 100 and 1,000 robots dropped on a unit square, linked as a random geometric
graph of range twice the connectivity threshold sqrt(ln N / (pi N)). Three robots see the
place (assignments shaped like eq. 2-3: m(A) = 0.6, m(Omega) = 0.1, the rest on the sets
A minus one pattern); all others are out of sensing range and vacuous. (When every robot
of a large team has evidence, the combination tends to all conflict, m(empty) -> 1, and
the absolute mass error becomes small long before the information has spread: see the
last table.) The baseline is the centralised combination (``conjunctive`` of all
assignments) timed in the same run.

Also: the bytes per decision of broadcast, two-step and joint fusion for small teams
against a ZigBee link's budget (250 kbit/s shared by the team, one decision every 0.2 s),
and the figure docs/figures/fusion_error_by_round.png (error against rounds, log scale).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import networkx as nx
import numpy as np

from tbmap.belief import Frame, MassFunction, conjunctive
from tbmap.fusion import STRATEGIES, FusionResult, fuse, fuse_two_step, random_geometric_graph

TYPES = Frame(["L", "O", "D", "T", "X"])
ORIENTED = Frame(
    [
        *("O:NS", "O:EW", "D:N", "D:E", "D:S", "D:W", "L:NE", "L:ES"),
        *("L:SW", "L:NW", "T:NES", "T:ESW", "T:NSW", "T:NEW", "X:NESW"),
    ]
)
TOL = 1e-6
ZIGBEE_BYTES_PER_DECISION = 250_000 * 0.2 / 8  # 250 kbit/s shared, one decision per 0.2 s
FIGURE = Path(__file__).resolve().parent.parent / "docs" / "figures" / "fusion_error_by_round.png"


def evidence_like(frame: Frame, rng: np.random.Generator) -> MassFunction:
    """An assignment shaped like eq. 2-3 around the true pattern (element 0)."""
    n = len(frame)
    others = rng.choice(
        np.arange(1, n), size=int(rng.integers(1, min(4, n - 1) + 1)), replace=False
    )
    a = 1 | sum(1 << int(o) for o in others)
    masses = {a: 0.6}
    masses[frame.full] = masses.get(frame.full, 0.0) + 0.1
    members = [b for b in range(n) if a >> b & 1]
    smaller = [a & ~(1 << b) for b in members] if len(members) > 2 else []
    for b in smaller:
        masses[b] = masses.get(b, 0.0) + 0.3 / len(smaller)
    if not smaller:
        masses[a] += 0.3
    return MassFunction(frame, masses)


def team(
    frame: Frame, count: int, *, seed: int, informed: int | None = 3
) -> tuple[nx.Graph, list[MassFunction]]:
    """A random geometric team; ``informed`` robots see the place (all when None)."""
    rng = np.random.default_rng(seed)
    range_m = min(1.5, 2.0 * math.sqrt(math.log(count) / (math.pi * count)))
    graph, _ = random_geometric_graph(count, range_m=range_m, rng=rng)
    seeing = count if informed is None else min(informed, count)
    masses = [evidence_like(frame, rng) for _ in range(seeing)]
    masses += [MassFunction.vacuous(frame)] * (count - seeing)
    order = rng.permutation(count)
    return graph, [masses[k] for k in order]


def _timed(
    masses: list[MassFunction], graph: nx.Graph, strategy: str, rounds: int | None
) -> tuple[FusionResult, float]:
    start = time.perf_counter()
    result = fuse(masses, graph, strategy=strategy, tol=TOL, rounds=rounds)  # type: ignore[arg-type]
    return result, time.perf_counter() - start


def _centralised_s(masses: list[MassFunction], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        conjunctive(*masses)
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def _scaling(quick: bool) -> None:
    print("### Rounds, bytes and wall time to reach 1e-6 (random geometric graphs)\n")
    print(
        "| frame | robots | diameter | strategy | rounds to 1e-6 | team bytes to 1e-6 "
        "| bytes per robot | wall s | ms per round | error at end | wall / centralised |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for frame, name in ((TYPES, "type (5)"), (ORIENTED, "oriented (15)")):
        for count in (10, 100, 1000):
            if quick and frame is ORIENTED and count == 1000:
                continue
            graph, masses = team(frame, count, seed=count)
            diameter = nx.diameter(graph) if count <= 100 else "-"
            central = _centralised_s(masses, 1 if count == 1000 else 3)
            for strategy in STRATEGIES:
                cap = None
                if strategy == "consensus" and frame is ORIENTED and count == 1000:
                    cap = 3 if quick else 10  # ~2 s a round: report the rate, not the end
                result, wall = _timed(masses, graph, strategy, cap)
                reached = result.rounds_to(TOL)
                team_bytes = result.bytes_to(TOL)
                per_robot = "-" if team_bytes is None else f"{team_bytes / count:,.0f}"
                print(
                    f"| {name} | {count} | {diameter} | {strategy} "
                    f"| {'not reached' if reached is None else reached} "
                    f"| {'-' if team_bytes is None else f'{team_bytes:,}'} | {per_robot} "
                    f"| {wall:.2f} | {1000 * wall / max(result.rounds, 1):.1f} "
                    f"| {result.max_error:.1e} | {wall / central:.0f} |",
                    flush=True,
                )


def _corridor_step_two(robot: int, combined: MassFunction) -> MassFunction:
    """Paper, Fig. 6 before t1: robots alternately see the west and the east wall."""
    walls = {"O:NS": "WE", "O:EW": "NS", "T:NES": "W", "T:ESW": "N", "T:NSW": "E", "T:NEW": "S"}
    best = max((k for k in combined.focal if k), key=combined.focal.__getitem__)
    types = set(combined.frame.names(best))
    frame = Frame([p for p in walls if p.split(":")[0] in types])
    side = "WE"[robot % 2]
    return MassFunction(frame, {tuple(p for p in frame if side in walls[p]): 0.9, frame.full: 0.1})


def _budget(quick: bool) -> None:
    print("\n### Bytes per decision against a ZigBee link (250 kbit/s shared, 0.2 s cycle)\n")
    print(f"Budget: {ZIGBEE_BYTES_PER_DECISION:,.0f} bytes per decision for the whole team.\n")
    print("| robots | graph | fusion | team bytes per decision | share of the budget |")
    print("|---|---|---|---|---|")
    wall = MassFunction(TYPES, {("O", "T"): 0.9, TYPES.full: 0.1})
    sizes = (2, 10) if quick else (2, 10, 50)
    for count in sizes:
        graph = nx.complete_graph(count)
        joint = [
            MassFunction(
                ORIENTED,
                {("O:NS", "T:NES") if i % 2 == 0 else ("O:NS", "T:NSW"): 0.9, ORIENTED.full: 0.1},
            )
            for i in range(count)
        ]
        for strategy in ("broadcast", "consensus"):
            rows = [
                (
                    "two-step",
                    fuse_two_step(
                        [wall] * count, _corridor_step_two, graph, strategy=strategy, tol=TOL
                    ).total_bytes,
                ),
                (
                    "type frame only",
                    int(fuse([wall] * count, graph, strategy=strategy, tol=TOL).bytes_sent.sum()),
                ),
                (
                    "joint oriented",
                    int(fuse(joint, graph, strategy=strategy, tol=TOL).bytes_sent.sum()),
                ),
            ]
            for label, total in rows:
                share = total / ZIGBEE_BYTES_PER_DECISION
                print(f"| {count} | complete | {strategy}, {label} | {total:,} | {share:.1%} |")


def _conflict_note(quick: bool) -> None:
    print("\n### Every robot informed: the combination of a large team is all conflict\n")
    print("| robots | strategy | m(empty) of the team | rounds to 1e-6 | all heard by then |")
    print("|---|---|---|---|---|")
    for count in (10, 100) if quick else (10, 100, 1000):
        graph, masses = team(TYPES, count, seed=count, informed=None)
        for strategy in ("flooding", "consensus"):
            result, _ = _timed(masses, graph, strategy, None)
            reached = result.rounds_to(TOL)
            early = (
                None if reached is None else fuse(masses, graph, strategy=strategy, rounds=reached)
            )  # type: ignore[arg-type]
            heard = "-" if early is None else ("yes" if early.all_heard else "no")
            print(
                f"| {count} | {strategy} | {result.reference.conflict:.6f} | {reached} | {heard} |"
            )


def _plot() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    graph, masses = team(TYPES, 100, seed=100)
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    styles = {"broadcast": "o--", "flooding": "s-", "consensus": "-"}
    last = 0
    for strategy in STRATEGIES:
        result = fuse(masses, graph, strategy=strategy, tol=1e-12)
        worst = np.maximum(result.error_by_round.max(axis=1), 1e-17)
        median = np.maximum(np.median(result.error_by_round, axis=1), 1e-17)
        rounds = np.arange(worst.size)
        last = max(last, int(rounds[-1]))
        big = strategy == "broadcast"  # hollow and larger: it sits under flooding's start
        (line,) = ax.plot(
            rounds,
            worst,
            styles[strategy],
            label=f"{strategy}, worst robot",
            ms=9 if big else 4,
            mfc="none" if big else None,
        )
        ax.plot(rounds, median, ":", color=line.get_color(), label=f"{strategy}, median robot")
        print(f"figure: {strategy} ran {result.rounds} rounds, worst error {result.max_error:.1e}")
    ax.axhline(TOL, color="grey", lw=0.8, ls="--")
    ax.set_yscale("log")
    ax.set_xscale("symlog", linthresh=10)
    ax.set_xlim(0, last * 1.05)
    ax.set_xlabel("round (linear to 10, then log)")
    ax.set_ylabel("max |m - m_centralised| (exact 0 drawn at 1e-17)")
    ax.set_title("100 robots, random geometric graph, type frame; broadcast stops after 1 round")
    ax.title.set_fontsize(9)
    ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(0.3, 0.05))
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=120)
    plt.close(fig)
    print(f"figure: {FIGURE.relative_to(FIGURE.parent.parent.parent)}")


def run(quick: bool) -> None:
    """Print the tables (``quick`` skips the 1,000-robot oriented team) and draw the figure."""
    _scaling(quick)
    _budget(quick)
    _conflict_note(quick)
    _plot()
