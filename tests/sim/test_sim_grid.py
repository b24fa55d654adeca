"""Grid maps: patterns by the open-sides rule, walls, hand-checked cells of the scenarios."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from tbmap.errors import ScenarioError
from tbmap.sim import PATTERN_NAMES, GridMap, OpenHallWarning, load_scenario, pattern_name

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def test_open_sides_rule_names_all_fifteen_patterns() -> None:
    names = {
        pattern_name("".join(sides))
        for k in range(1, 5)
        for sides in itertools.combinations("NESW", k)
    }
    assert names == set(PATTERN_NAMES)
    assert pattern_name("") is None
    assert pattern_name("EN") == "L:NE"
    assert pattern_name("SE") == "L:ES"
    assert pattern_name("WE") == "O:EW"
    assert pattern_name("WSN") == "T:NSW"
    with pytest.raises(ValueError, match="distinct letters"):
        pattern_name("NN")
    with pytest.raises(ValueError, match="distinct letters"):
        pattern_name("Q")


def test_cell_centres_and_lookup_follow_the_convention() -> None:
    grid = GridMap.from_text("####\n#..#\n#.##\n####", cell_m=1.5)
    # Row 0 is north: cell (1, 1) is the second row from the top of four.
    assert grid.cell_centre(1, 1) == (2.25, 3.75)
    assert grid.cell_centre(3, 0) == (0.75, 0.75)
    assert grid.cell_at(2.25, 3.75) == (1, 1)
    assert grid.cells_at(np.array([[2.25, 3.75], [0.1, 0.1]])).tolist() == [[1, 1], [3, 0]]
    assert grid.pattern(1, 1) == "L:ES"
    assert grid.pattern(1, 2) == "D:W"
    assert grid.pattern(2, 1) == "D:N"
    with pytest.raises(ScenarioError, match="not a free cell"):
        grid.pattern(0, 0)


def test_isolated_cell_is_not_a_place() -> None:
    grid = GridMap.from_text("###\n#.#\n###")
    assert grid.pattern(1, 1) is None
    assert grid.patterns() == {}


def test_walls_bound_the_free_cells() -> None:
    grid = GridMap.from_text("#####\n#...#\n#####", cell_m=1.0)
    walls = {tuple(row) for row in grid.wall_segments().tolist()}
    # One corridor 3 cells long: two long walls, two end walls.
    assert walls == {
        (1.0, 1.0, 1.0, 2.0),
        (4.0, 1.0, 4.0, 2.0),
        (1.0, 2.0, 4.0, 2.0),
        (1.0, 1.0, 4.0, 1.0),
    }
    # A free cell on the grid's border is walled by the border.
    edge = GridMap.from_text(".#", cell_m=2.0).wall_segments().tolist()
    assert sorted(map(tuple, edge)) == [
        (0.0, 0.0, 0.0, 2.0),
        (0.0, 0.0, 2.0, 0.0),
        (0.0, 2.0, 2.0, 2.0),
        (2.0, 0.0, 2.0, 2.0),
    ]


def test_walls_are_read_only_and_map_is_immutable() -> None:
    grid = GridMap.from_text("#.#")
    with pytest.raises(ValueError, match="read-only"):
        grid.wall_segments()[0, 0] = 5.0
    with pytest.raises(ValueError, match="read-only"):
        grid.free[0, 0] = True
    with pytest.raises(AttributeError):
        grid.cell_m = 2.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        (("###", "##"), "ragged rows: row 1 has 2 characters"),
        (("#.#", "#x#"), "row 1 holds 'x'"),
        ((), "no rows"),
        (("",), "rows are empty"),
    ],
)
def test_bad_maps_are_refused(rows: tuple[str, ...], message: str) -> None:
    with pytest.raises(ScenarioError, match=message):
        GridMap(rows)


def test_bad_cell_size_is_refused() -> None:
    with pytest.raises(ScenarioError, match="cell must be a positive"):
        GridMap(("#.#",), cell_m=0.0)


def test_open_halls_warn() -> None:
    grid = GridMap.from_text("####\n#..#\n#..#\n####")
    assert grid.open_halls() == [(1, 1)]
    with pytest.warns(OpenHallWarning, match=r"2x2 blocks of free cells at rows/cols \(1, 1\)"):
        grid.warn_open_halls(source="hall.toml")


def test_paper_1_hand_checked_cells() -> None:
    grid = load_scenario(SCENARIOS / "paper-1-corridor-t-deadend.toml").grid
    assert grid.pattern(1, 3) == "D:S"
    assert grid.pattern(3, 3) == "O:NS"
    assert grid.pattern(5, 3) == "T:NEW"  # entered from the north: its stem
    assert grid.pattern(5, 6) == "O:EW"
    assert grid.pattern(5, 8) == "D:W"
    assert grid.pattern(5, 1) == "D:E"


def test_paper_2_hand_checked_cells() -> None:
    grid = load_scenario(SCENARIOS / "paper-2-crossing.toml").grid
    assert grid.pattern(4, 4) == "X:NESW"
    assert grid.pattern(6, 4) == "O:NS"
    assert grid.pattern(4, 2) == "O:EW"
    assert grid.pattern(1, 4) == "D:S"
    assert grid.pattern(4, 7) == "D:W"


def test_paper_3_hand_checked_cells() -> None:
    grid = load_scenario(SCENARIOS / "paper-3-l-turn.toml").grid
    assert grid.pattern(1, 1) == "L:ES"
    assert grid.pattern(3, 1) == "O:NS"
    assert grid.pattern(1, 4) == "O:EW"
    assert grid.pattern(5, 1) == "D:N"


def test_office_loop_hand_checked_cells() -> None:
    scenario = load_scenario(SCENARIOS / "office-loop.toml")
    grid = scenario.grid
    assert grid.pattern(3, 3) == "L:ES"
    assert grid.pattern(3, 15) == "L:SW"
    assert grid.pattern(13, 3) == "L:NE"
    assert grid.pattern(13, 15) == "L:NW"
    assert grid.pattern(3, 9) == "T:NEW"
    assert grid.pattern(13, 9) == "T:ESW"
    assert grid.pattern(8, 15) == "T:NES"
    assert grid.pattern(8, 3) == "X:NESW"
    assert grid.pattern(1, 9) == "D:S"
    assert grid.pattern(15, 9) == "D:N"
    assert grid.pattern(8, 1) == "D:E"
    assert grid.pattern(8, 7) == "D:W"
    assert grid.pattern(8, 17) == "D:W"
    kinds = {name[0] for name in scenario.route_patterns if name}
    assert kinds == {"O", "L", "T", "X", "D"}


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.stem)
def test_shipped_scenarios_have_no_open_halls_and_one_cell_corridors(path: Path) -> None:
    scenario = load_scenario(path)  # filterwarnings=error: a hall would fail here
    assert scenario.grid.open_halls() == []
    assert scenario.grid.cell_m == 1.5
    # Places along the route hold several cells' worth of steps: each route cell is a
    # free cell, and every place type on the route is one of the five.
    assert all(name is not None for name in scenario.route_patterns)


def test_names_agree_with_the_pattern_library() -> None:
    from tbmap.patterns import type_from_open_sides

    for k in range(1, 5):
        for sides in itertools.combinations("NESW", k):
            name = pattern_name("".join(sides))
            assert name is not None
            assert name[0] == type_from_open_sides("".join(sides))
