"""Perception's Extraction goes straight into evidence, geometry included."""

from __future__ import annotations

import pytest

from tbmap.evidence import assign, decide
from tbmap.patterns.library import labels_from_open_sides
from tbmap.perception import extract
from tbmap.perception.synthetic import (
    PATTERN_NAMES,
    SensorModel,
    open_sides_of,
    pattern_labels,
    synthetic_local_map,
)


@pytest.mark.parametrize("name", PATTERN_NAMES)
def test_synthetic_truth_agrees_with_the_pattern_library(name: str) -> None:
    assert pattern_labels(name) == labels_from_open_sides(open_sides_of(name))


@pytest.mark.parametrize("name", PATTERN_NAMES)
def test_noise_free_extraction_decides_its_pattern(name: str) -> None:
    found = extract(synthetic_local_map(name, sensor=SensorModel.noise_free(), rng=2))
    assert decide(assign(found, quality="auto")).pattern == name


def test_narrow_corridor_walls_make_no_pair() -> None:
    # two opposite walls 0.5 m apart: each is a wall, but min_width (0.6 m) forbids the pair
    narrow = synthetic_local_map("O:NS", sensor=SensorModel.noise_free(), cell_m=0.5, rng=0)
    found = extract(narrow)
    assert found.labels == {"W_E", "W_W"}
    widths = sorted(abs(e.position_m[0]) for e in found.elements if e.position_m is not None)
    assert sum(widths) == pytest.approx(0.5, abs=0.01)
    assert decide(assign(found)).pattern != "O:NS"
    assert decide(assign(found.labels)).pattern == "O:NS"  # labels alone carry no width
