"""Laws of extraction: labels follow the robot's frame, not where the map is drawn."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from tbmap.perception import extract, rotate_points
from tbmap.perception.synthetic import (
    PATTERN_NAMES,
    SensorModel,
    pattern_labels,
    synthetic_local_map,
)

TURN_SIDE = {"N": "W", "W": "S", "S": "E", "E": "N"}  # a quarter turn counter-clockwise


def _turned(label: str) -> str:
    kind, direction = label.split("_")
    turned = "".join(TURN_SIDE[side] for side in direction)
    if len(turned) == 2 and turned[0] in "EW":
        turned = turned[::-1]  # quadrants are written N/S first
    return f"{kind}_{turned}"


patterns = st.sampled_from(PATTERN_NAMES)
offsets = st.tuples(st.floats(-0.08, 0.08), st.floats(-0.08, 0.08))
seeds = st.integers(0, 2**32 - 1)


@given(patterns, offsets, seeds, st.integers(1, 3))
def test_a_quarter_turn_turns_the_labels(
    name: str, offset: tuple[float, float], seed: int, quarters: int
) -> None:
    points = synthetic_local_map(name, robot_xy=offset, sensor=SensorModel.noise_free(), rng=seed)
    labels = set(extract(points).labels)
    turned = set(extract(rotate_points(points, quarters * math.pi / 2)).labels)
    expected = labels
    for _ in range(quarters):
        expected = {_turned(label) for label in expected}
    assert turned == expected


@given(patterns, seeds, st.floats(-50.0, 50.0), st.floats(-50.0, 50.0))
def test_moving_the_frame_moves_nothing(name: str, seed: int, dx: float, dy: float) -> None:
    points = synthetic_local_map(name, rng=seed)
    here = extract(points)
    there = extract(points + np.array([dx, dy]), robot_xy=(dx, dy))
    assert there.labels == here.labels
    assert abs(there.quality - here.quality) < 1e-9


@given(patterns, offsets, seeds)
def test_noise_free_labels_are_the_pattern_labels(
    name: str, offset: tuple[float, float], seed: int
) -> None:
    points = synthetic_local_map(name, robot_xy=offset, sensor=SensorModel.noise_free(), rng=seed)
    assert extract(points).labels == pattern_labels(name)


def test_turning_labels_by_hand() -> None:
    assert _turned("W_E") == "W_N"
    assert _turned("V_NE") == "V_NW"
    assert _turned("C_SE") == "C_NE"
