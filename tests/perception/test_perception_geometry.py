"""Corners (SPEC's quadrant rule), walls, segments, Hough lines, bad input, axis offset."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tbmap.errors import PerceptionError
from tbmap.perception import (
    HoughLine,
    PerceptionParams,
    Segment,
    classify_corner,
    estimate_axis_offset,
    extract,
    extract_segments,
    find_corners,
    find_walls,
    hough_lines,
    rotate_points,
)
from tbmap.perception.synthetic import SensorModel, synthetic_local_map

QUADRANT_SIGNS = {"NE": (1, 1), "SE": (1, -1), "SW": (-1, -1), "NW": (-1, 1)}


def _sample(start: tuple[float, float], end: tuple[float, float], n: int = 40) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(start) + t * (np.asarray(end) - np.asarray(start))


@pytest.mark.parametrize("quadrant", list(QUADRANT_SIGNS))
def test_inside_corner_is_convex_and_labelled_by_its_quadrant(quadrant: str) -> None:
    # the two walls meet at v in the given quadrant; legs run from v back past the robot
    sx, sy = QUADRANT_SIGNS[quadrant]
    v = (0.7 * sx, 0.6 * sy)
    legs = [_sample((-0.5 * sx, v[1]), v), _sample((v[0], -0.6 * sy), v)]
    found = extract(np.concatenate(legs))
    assert [(c.label, c.convex) for c in found.corners] == [(f"V_{quadrant}", True)]
    assert_allclose(found.corners[0].vertex_m, v, atol=1e-9)
    assert found.walls == ()
    assert found.labels == {f"V_{quadrant}"}


@pytest.mark.parametrize("quadrant", list(QUADRANT_SIGNS))
def test_protruding_corner_is_concave_and_labelled_by_its_block(quadrant: str) -> None:
    # a solid block whose corner v points at the robot; its faces run away from the robot
    sx, sy = QUADRANT_SIGNS[quadrant]
    v = (0.75 * sx, 0.75 * sy)
    legs = [_sample((1.3 * sx, v[1]), v), _sample((v[0], 1.3 * sy), v)]
    found = extract(np.concatenate(legs))
    assert [(c.label, c.convex) for c in found.corners] == [(f"C_{quadrant}", False)]
    assert found.labels == {f"C_{quadrant}"}


def test_quadrant_rule_by_hand() -> None:
    # r in the third quadrant of (v1, v2) at v: convex; any other quadrant: concave
    v, v1, v2 = (1.0, 1.0), (1.0, 0.0), (0.0, 1.0)
    assert classify_corner((0.0, 0.0), v, v1, v2) == (True, "V_NE")
    assert classify_corner((2.0, 0.0), v, v1, v2)[0] is False
    assert classify_corner((0.0, 2.0), v, v1, v2)[0] is False
    assert classify_corner((2.0, 2.0), v, v1, v2) == (False, "C_SW")


def test_corner_needs_end_points_near_the_intersection() -> None:
    north = Segment((-0.75, 0.75), (0.75, 0.75), 30)
    near = Segment((0.75, -1.0), (0.75, 0.55), 30)  # 0.20 m short of the vertex
    far = Segment((0.75, -1.0), (0.75, 0.45), 30)  # 0.30 m short
    assert len(find_corners([north, near])) == 1
    assert find_corners([north, far]) == ()
    assert [w.label for w in find_walls([north, far], [])] == ["W_N", "W_E"]


def test_corner_needs_near_perpendicular_segments() -> None:
    a = Segment((-0.75, 0.75), (0.75, 0.75), 30)
    angle = math.radians(90.0 - 25.0)  # 25 degrees off perpendicular
    b = Segment((0.75 - 1.5 * math.cos(angle), 0.75 - 1.5 * math.sin(angle)), (0.75, 0.75), 30)
    assert find_corners([a, b]) == ()
    assert len(find_corners([a, b], params=PerceptionParams(corner_angle_tol_rad=0.5))) == 1


def test_wall_side_depends_on_the_robot_side() -> None:
    wall = Segment((1.0, -1.0), (1.0, 1.0), 40)
    assert find_walls([wall], [], robot_xy=(0.0, 0.0))[0].label == "W_E"
    west = find_walls([wall], [], robot_xy=(2.0, 0.5))[0]
    assert (west.label, west.distance_m) == ("W_W", pytest.approx(1.0))
    assert_allclose(west.foot_m, (1.0, 0.5), atol=1e-12)


def test_elements_carry_geometry_relative_to_the_robot() -> None:
    points = synthetic_local_map("O:NS", sensor=SensorModel.noise_free(), rng=0)
    shifted = extract(points + np.array([3.0, 4.0]), robot_xy=(3.0, 4.0))
    plain = extract(points)
    assert shifted.labels == plain.labels == {"W_E", "W_W"}
    for a, b in zip(shifted.elements, plain.elements, strict=True):
        assert a.label == b.label
        assert_allclose(a.position_m, b.position_m, atol=1e-6)
    widths = [abs(e.position_m[0]) for e in plain.elements if e.position_m is not None]
    assert_allclose(sum(widths), 1.5, atol=1e-6)  # the pair distance min_width needs


def test_segments_off_the_axes_are_dropped() -> None:
    diagonal = _sample((-1.0, -0.2), (1.0, 0.6), 60)  # about 22 degrees off east
    found = extract(diagonal)
    assert found.segments == ()
    assert len(found.off_axis) == 1
    assert found.labels == frozenset()
    assert found.quality == 0.0


def test_short_or_sparse_segments_are_dropped() -> None:
    assert extract(_sample((0.75, 0.0), (0.75, 0.2), 40)).segments == ()  # 0.2 m long
    assert extract(_sample((0.75, -0.25), (0.75, 0.25), 7)).segments == ()  # 7 points
    assert len(extract(_sample((0.75, -0.25), (0.75, 0.25), 8)).segments) == 1


def test_gap_splits_a_wall() -> None:
    ys = np.concatenate([np.linspace(-1.2, -0.2, 30), np.linspace(0.15, 1.2, 30)])
    found = extract(np.column_stack([np.full(60, 0.75), ys]))
    assert len(found.segments) == 2  # a 0.35 m gap
    closer = extract(np.column_stack([np.full(60, 0.75), ys]), params=PerceptionParams(gap_m=0.4))
    assert len(closer.segments) == 1


def test_hough_lines_find_the_walls_of_a_junction() -> None:
    points = synthetic_local_map("T:ESW", sensor=SensorModel.noise_free(), rng=0)
    lines = hough_lines(points)
    strongest = lines[0]
    assert strongest.theta_rad == pytest.approx(math.pi / 2, abs=0.03)
    assert strongest.rho_m == pytest.approx(0.75, abs=0.05)
    assert all(a.votes >= b.votes for a, b in itertools.pairwise(lines))


def test_segments_are_least_squares_refits() -> None:
    rng = np.random.default_rng(0)
    ys = np.linspace(-1.0, 1.0, 200)
    points = np.column_stack([0.8 + 0.01 * rng.normal(size=200), ys])
    segments, owner = extract_segments(points, [HoughLine(0.75, 0.03, 200)])
    assert len(segments) == 1
    assert np.all(owner == 0)
    (x0, _), (x1, _) = segments[0].start_m, segments[0].end_m
    assert abs(x0 - 0.8) < 0.01
    assert abs(x1 - 0.8) < 0.01
    assert segments[0].rms_m == pytest.approx(0.01, rel=0.2)


@pytest.mark.parametrize(
    "points",
    [
        np.zeros((0, 2)),
        [],
        [[0.5, 0.5]],
        np.full((50, 2), np.nan),
        [[np.nan, 1.0], [1.0, np.inf]],
        np.ones((30, 2)),  # one point, thirty times
    ],
)
def test_bad_input_gives_no_labels_and_quality_zero(points: object) -> None:
    found = extract(points)
    assert found.labels == frozenset()
    assert found.elements == ()
    assert found.quality == 0.0


def test_nan_rows_are_dropped_not_fatal() -> None:
    points = synthetic_local_map("D:S", sensor=SensorModel.noise_free(), rng=0)
    dirty = np.concatenate([points, np.full((5, 2), np.nan)])
    assert extract(dirty).labels == {"V_NE", "V_NW"}


@pytest.mark.parametrize("points", [np.zeros((4, 3)), np.zeros(5), "abc"])
def test_wrong_shape_is_a_perception_error(points: object) -> None:
    with pytest.raises(PerceptionError, match="points"):
        extract(points)


def test_bad_parameters_are_rejected() -> None:
    with pytest.raises(PerceptionError, match="gap_m"):
        PerceptionParams(gap_m=0.0)
    with pytest.raises(PerceptionError, match="min_points"):
        PerceptionParams(min_points=0)
    with pytest.raises(PerceptionError, match="max_axis_deviation_rad"):
        PerceptionParams(max_axis_deviation_rad=1.0)
    with pytest.raises(PerceptionError, match="robot_xy"):
        extract([[0.0, 0.0], [1.0, 1.0]], robot_xy=(math.nan, 0.0))


def test_values_are_immutable() -> None:
    found = extract(synthetic_local_map("L:ES", sensor=SensorModel.noise_free(), rng=0))
    with pytest.raises(dataclasses.FrozenInstanceError):
        found.quality = 0.5  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        found.segments[0].n_points = 1  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        PerceptionParams().gap_m = 1.0  # type: ignore[misc]


def test_input_points_are_not_changed() -> None:
    points = synthetic_local_map("X:NESW", rng=0)
    before = points.copy()
    extract(points, axis_offset_rad=0.1)
    assert np.array_equal(points, before)


@pytest.mark.parametrize("degrees", [-40.0, -17.0, 0.0, 12.0, 33.0])
def test_axis_offset_is_estimated_and_undone(degrees: float) -> None:
    offset = math.radians(degrees)
    points = rotate_points(synthetic_local_map("T:ESW", rng=11), offset)
    estimate = estimate_axis_offset(points)
    assert estimate == pytest.approx(offset, abs=math.radians(1.5))
    assert extract(points, axis_offset_rad=estimate).labels == {"W_N", "C_SE", "C_SW"}
    if abs(degrees) > 25.0:  # without the offset the walls are off the axes
        unrotated = extract(points)
        assert unrotated.labels != {"W_N", "C_SE", "C_SW"}
        assert len(unrotated.off_axis) >= 3


def test_axis_offset_of_nothing_is_zero() -> None:
    assert estimate_axis_offset(np.zeros((0, 2))) == 0.0


def test_a_leg_seen_through_an_occlusion_gap_stays_one_leg() -> None:
    # a teammate 0.4 m west hides a sector of the west wall of an L-turn's convex corner
    points = synthetic_local_map("L:ES", sensor=SensorModel.noise_free(), rng=0)
    bearing = np.degrees(np.arctan2(points[:, 1], points[:, 0]))
    hidden = np.abs(np.abs(bearing) - 180.0) < 20.0
    found = extract(points[~hidden])
    assert len(found.segments) == 5  # the west wall in two pieces
    assert found.labels == {"V_NW", "C_SE"}
    # the piece south of the gap does not run beside the robot: a wall only when the
    # gap rule is off and the foot of the perpendicular may fall 0.5 m off its end
    opened = extract(points[~hidden], params=PerceptionParams(leg_gap_m=0.1))
    assert opened.labels == {"V_NW", "C_SE"}
    loose = PerceptionParams(leg_gap_m=0.1, wall_foot_margin_m=0.5)
    assert extract(points[~hidden], params=loose).labels == {"V_NW", "C_SE", "W_W"}


def test_thinning_keeps_max_points() -> None:
    # 816 points: a stride of 2 would have kept 408
    ys = np.linspace(-1.0, 1.0, 816)
    points = np.column_stack([np.full(ys.size, 0.75), ys])
    found = extract(points)
    assert found.n_points == PerceptionParams().max_points
    assert found.labels == {"W_E"}
    assert found.segments[0].length_m == pytest.approx(2.0, abs=1e-9)


def test_a_sparse_tail_of_outliers_does_not_stretch_a_wall() -> None:
    # a wall from y = -1 to 0.5, dense (1 cm), then four outliers on its line, spaced
    # 0.25, 0.09, 0.14, 0.08 m: under the 0.3 m gap; the last spacing alone is under
    # end_gap_m (0.1 m), which stopped the one-spacing trim at once (wall to y = 1.06)
    wall = np.column_stack([np.full(151, 0.75), np.linspace(-1.0, 0.5, 151)])
    tail = np.column_stack([np.full(4, 0.75), [0.75, 0.84, 0.98, 1.06]])
    segments, _ = extract_segments(
        np.concatenate([wall, tail]), [HoughLine(0.75, 0.0, 155)], params=PerceptionParams()
    )
    assert len(segments) == 1
    assert max(segments[0].start_m[1], segments[0].end_m[1]) == pytest.approx(0.5, abs=1e-9)
