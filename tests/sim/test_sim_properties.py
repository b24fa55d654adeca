"""Hypothesis laws of the world: walls, patterns and ray casting on random maps."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from tbmap.sim import GridMap, cast_rays, cast_rays_loop


@st.composite
def grids(draw: st.DrawFn) -> GridMap:
    rows = draw(st.integers(1, 6))
    cols = draw(st.integers(1, 6))
    cells = draw(st.lists(st.booleans(), min_size=rows * cols, max_size=rows * cols))
    if not any(cells):
        cells[0] = True
    text = ["".join("." if cells[r * cols + c] else "#" for c in range(cols)) for r in range(rows)]
    return GridMap(tuple(text), cell_m=draw(st.sampled_from([1.0, 1.5])))


def _boundary_edges(grid: GridMap) -> int:
    free = np.pad(np.asarray(grid.free), 1)
    return int((free[1:, :] != free[:-1, :]).sum() + (free[:, 1:] != free[:, :-1]).sum())


@given(grids())
def test_walls_cover_exactly_the_free_solid_boundary(grid: GridMap) -> None:
    walls = np.asarray(grid.wall_segments())
    lengths = np.hypot(walls[:, 2] - walls[:, 0], walls[:, 3] - walls[:, 1])
    assert_allclose(lengths.sum(), _boundary_edges(grid) * grid.cell_m)
    # Axis-aligned, on grid lines.
    assert np.all((walls[:, 0] == walls[:, 2]) | (walls[:, 1] == walls[:, 3]))
    assert_allclose(walls / grid.cell_m, np.round(walls / grid.cell_m), atol=1e-12)


@given(grids())
def test_patterns_follow_the_count_of_open_sides(grid: GridMap) -> None:
    kinds = {1: "D", 3: "T", 4: "X"}
    for (row, col), name in grid.patterns().items():
        sides = grid.open_sides(row, col)
        kind, named_sides = name.split(":")
        assert named_sides == sides
        if len(sides) == 2:
            assert kind == ("O" if sides in ("NS", "EW") else "L")
        else:
            assert kind == kinds[len(sides)]


@given(grids(), st.integers(0, 2**32 - 1))
def test_rays_from_free_cells_hit_the_boundary_and_agree_with_the_loop(
    grid: GridMap, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    free = np.argwhere(np.asarray(grid.free))
    picks = free[rng.integers(0, len(free), 12)]
    centres = np.array([grid.cell_centre(int(r), int(c)) for r, c in picks])
    origins = centres + rng.uniform(-0.45, 0.45, centres.shape) * grid.cell_m
    angles = rng.uniform(-math.pi, math.pi, 12)
    walls = grid.wall_segments()
    fast = cast_rays(origins, angles, walls)
    assert_allclose(fast, cast_rays_loop(origins, angles, walls), atol=1e-9)
    # Outside the grid is solid, so every ray ends on a wall, on a free/solid edge.
    assert np.all(np.isfinite(fast))
    ends = origins + fast[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
    step = 1e-6
    before = grid.cells_at(ends - step * np.column_stack([np.cos(angles), np.sin(angles)]))
    after = grid.cells_at(ends + step * np.column_stack([np.cos(angles), np.sin(angles)]))
    for (r0, c0), (r1, c1) in zip(before.tolist(), after.tolist(), strict=True):
        assert grid.is_free(r0, c0)
        assert not grid.is_free(r1, c1)
