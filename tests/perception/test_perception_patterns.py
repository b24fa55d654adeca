"""Extraction gives each oriented pattern's labels: exactly without noise, and with
measured per-label precision and recall under the default sensor model."""

from __future__ import annotations

import dataclasses
from collections import Counter

import numpy as np
import pytest

from tbmap.patterns import ATOMIC_LABELS
from tbmap.perception import Extraction, extract
from tbmap.perception.synthetic import (
    PATTERN_NAMES,
    SensorModel,
    pattern_labels,
    synthetic_local_map,
)

# SPEC section 5, written out by hand so that the test does not trust pattern_labels
EXPECTED = {
    "O:NS": {"W_E", "W_W"},
    "O:EW": {"W_N", "W_S"},
    "D:N": {"V_SE", "V_SW"},
    "D:E": {"V_NW", "V_SW"},
    "D:S": {"V_NE", "V_NW"},
    "D:W": {"V_NE", "V_SE"},
    "L:NE": {"V_SW", "C_NE"},
    "L:ES": {"V_NW", "C_SE"},
    "L:SW": {"V_NE", "C_SW"},
    "L:NW": {"V_SE", "C_NW"},
    "T:NES": {"W_W", "C_NE", "C_SE"},
    "T:ESW": {"W_N", "C_SE", "C_SW"},
    "T:NSW": {"W_E", "C_NW", "C_SW"},
    "T:NEW": {"W_S", "C_NE", "C_NW"},
    "X:NESW": {"C_NE", "C_SE", "C_SW", "C_NW"},
}


def test_expected_table_matches_the_spec_rule() -> None:
    assert set(EXPECTED) == set(PATTERN_NAMES)
    for name, labels in EXPECTED.items():
        assert pattern_labels(name) == labels, name


@pytest.mark.parametrize("name", PATTERN_NAMES)
def test_noise_free_local_map_gives_exactly_the_pattern_labels(name: str) -> None:
    points = synthetic_local_map(name, sensor=SensorModel.noise_free(), rng=7)
    found = extract(points)
    assert found.labels == EXPECTED[name]
    assert found.quality >= 0.98  # a ray grazing a corner may leave a stray end-point
    assert len(found.elements) == len(EXPECTED[name])
    assert {element.label for element in found.elements} == found.labels


@pytest.mark.parametrize("name", PATTERN_NAMES)
def test_noise_free_unlimited_view_gives_the_pattern_labels_too(name: str) -> None:
    # "fully visible" read the other way: every wall of the cell and its neighbours in view
    sensor = dataclasses.replace(SensorModel.noise_free(), max_range_m=4.0)
    found = extract(synthetic_local_map(name, sensor=sensor, rng=5))
    assert found.labels == EXPECTED[name]


@pytest.mark.parametrize("name", ["O:NS", "D:S", "L:ES", "T:ESW", "X:NESW"])
def test_noise_free_geometry_is_exact(name: str) -> None:
    found = extract(synthetic_local_map(name, sensor=SensorModel.noise_free(), rng=3))
    for element in found.elements:
        assert element.position_m is not None
        x, y = element.position_m
        if element.kind == "W":  # foot of the perpendicular on a side of the cell
            assert sorted([abs(x), abs(y)]) == pytest.approx([0.0, 0.75], abs=0.01)
        else:  # vertex at a corner of the cell
            assert (abs(x), abs(y)) == pytest.approx((0.75, 0.75), abs=0.01)
            direction = element.direction
            assert (y > 0) == (direction[0] == "N")
            assert (x > 0) == (direction[1] == "E")


def test_noise_free_off_centre_robot_still_gives_the_labels() -> None:
    for name in PATTERN_NAMES:
        points = synthetic_local_map(
            name, robot_xy=(0.08, -0.06), sensor=SensorModel.noise_free(), rng=1
        )
        assert extract(points).labels == EXPECTED[name], name


# --- noisy local maps: per-label precision and recall ------------------------------------

MAPS_PER_PATTERN = 36  # 540 local maps in all
OFFSET_M = 0.1  # the robot stands up to this far from the cell centre, in x and in y


def _noisy_extractions() -> list[tuple[str, Extraction]]:
    seeds = np.random.SeedSequence(20261214).spawn(MAPS_PER_PATTERN * len(PATTERN_NAMES))
    results = []
    for index, seed in enumerate(seeds):
        rng = np.random.default_rng(seed)
        name = PATTERN_NAMES[index % len(PATTERN_NAMES)]
        x, y = rng.uniform(-OFFSET_M, OFFSET_M, 2)
        points = synthetic_local_map(name, robot_xy=(float(x), float(y)), rng=rng)
        results.append((name, extract(points)))
    return results


@pytest.fixture(scope="module")
def noisy() -> list[tuple[str, Extraction]]:
    return _noisy_extractions()


def _scores(results: list[tuple[str, Extraction]]) -> dict[str, tuple[float, float]]:
    tp: Counter[str] = Counter()
    fp: Counter[str] = Counter()
    fn: Counter[str] = Counter()
    for name, found in results:
        truth = EXPECTED[name]
        for label in ATOMIC_LABELS:
            if label in found.labels and label in truth:
                tp[label] += 1
            elif label in found.labels:
                fp[label] += 1
            elif label in truth:
                fn[label] += 1
    return {
        label: (
            tp[label] / max(1, tp[label] + fp[label]),
            tp[label] / max(1, tp[label] + fn[label]),
        )
        for label in ATOMIC_LABELS
    }


# Thresholds. Measured on these 540 maps (``python tests/perception/test_perception_patterns.py``
# prints them; README, "Perception"): walls precision and recall 1.00 (before walls had to
# run beside the robot, a concave corner whose legs were not found perpendicular left them
# as walls: precision 0.77-0.84), convex corners precision 0.99-1.00 and recall 1.00,
# concave corners precision 0.99-1.00 and recall 0.90-0.94; 91.9 % of the maps give
# exactly their pattern's labels. Each threshold is the lowest
# measured value less about two binomial standard errors (72 to 144 maps hold each label),
# so a real regression fails while the fixed seeds keep the test deterministic.
MIN_PRECISION = {"W": 0.97, "V": 0.97, "C": 0.97}
MIN_RECALL = {"W": 0.97, "V": 0.97, "C": 0.84}
MIN_EXACT = 0.87


def test_noisy_per_label_precision_and_recall(noisy: list[tuple[str, Extraction]]) -> None:
    assert len(noisy) >= 500
    scores = _scores(noisy)
    low = {
        label: scores[label]
        for label in ATOMIC_LABELS
        if scores[label][0] < MIN_PRECISION[label[0]] or scores[label][1] < MIN_RECALL[label[0]]
    }
    assert not low, f"precision/recall below threshold: {low}"


def test_noisy_exact_label_sets(noisy: list[tuple[str, Extraction]]) -> None:
    exact = sum(found.labels == EXPECTED[name] for name, found in noisy) / len(noisy)
    assert exact >= MIN_EXACT


def test_noisy_quality_is_high_and_in_range(noisy: list[tuple[str, Extraction]]) -> None:
    qualities = np.array([found.quality for _, found in noisy])
    assert np.all((qualities >= 0.0) & (qualities <= 1.0))
    assert qualities.mean() > 0.85  # about 2 % outliers and a few stray points per map


def test_quality_drops_with_clutter() -> None:
    rng = np.random.default_rng(5)
    clean = synthetic_local_map("T:ESW", rng=rng)
    clutter = rng.uniform(-1.5, 1.5, size=(clean.shape[0], 2))
    assert extract(np.concatenate([clean, clutter])).quality < 0.7 * extract(clean).quality


if __name__ == "__main__":  # print the measured figures quoted in the README
    results = _noisy_extractions()
    for label, (precision, recall) in _scores(results).items():
        print(f"{label}  precision {precision:.3f}  recall {recall:.3f}")
    exact = sum(found.labels == EXPECTED[name] for name, found in results) / len(results)
    quality = sum(found.quality for _, found in results) / len(results)
    print(f"exact label sets {exact:.3f}  mean quality {quality:.3f}  ({len(results)} maps)")
