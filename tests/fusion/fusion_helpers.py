"""Shared builders for the fusion tests: random assignments and the graphs they run on."""

from __future__ import annotations

import networkx as nx
import numpy as np

from tbmap.belief import Frame, MassFunction
from tbmap.fusion import random_geometric_graph

TYPES = Frame(["L", "O", "D", "T", "X"])


def random_assignments(
    count: int,
    frame: Frame = TYPES,
    *,
    rng: np.random.Generator | int = 0,
    focal: int = 4,
    dogmatic: bool = False,
) -> list[MassFunction]:
    """Return ``count`` random assignments; dogmatic ones give Omega no mass."""
    rng = np.random.default_rng(rng)
    result = []
    for _ in range(count):
        masks = rng.choice(np.arange(1, frame.full + 1), size=focal, replace=False)
        masses = {
            int(k): float(v) for k, v in zip(masks, rng.uniform(0.1, 1.0, focal), strict=True)
        }
        if dogmatic:
            masses.pop(frame.full, None)
        else:
            masses[frame.full] = masses.get(frame.full, 0.0) + 0.2
        total = sum(masses.values())
        result.append(MassFunction(frame, {k: v / total for k, v in masses.items()}))
    return result


def graph_of(kind: str, count: int, seed: int = 0) -> nx.Graph:
    """Return a connected test graph: complete, ring, line or random geometric."""
    if kind == "complete":
        return nx.complete_graph(count)
    if kind == "ring":
        return nx.cycle_graph(count) if count > 2 else nx.path_graph(count)
    if kind == "line":
        return nx.path_graph(count)
    if kind == "random":
        graph, _ = random_geometric_graph(count, range_m=min(1.0, 2.2 / np.sqrt(count)), rng=seed)
        return graph
    raise ValueError(kind)
