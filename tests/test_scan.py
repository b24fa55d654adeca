"""The shared scan value types validate their input and are immutable."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tbmap.errors import ScanError
from tbmap.scan import Pose, Scan


def test_endpoints_use_pose_heading_and_ray_angle() -> None:
    scan = Scan(
        1.0,
        Pose(1.0, 2.0, math.pi / 2),
        angles_rad=[0.0, -math.pi / 2, math.pi / 2],
        ranges_m=[1.0, 0.5, 3.0],
        valid=[True, True, True],
        occluded=[False, False, True],
    )
    assert_allclose(scan.endpoints(), [[1.0, 3.0], [1.5, 2.0]], atol=1e-12)


def test_scan_arrays_are_read_only_copies() -> None:
    ranges = np.array([1.0, 2.0])
    scan = Scan(0.0, Pose(0.0, 0.0, 0.0), [0.0, 1.0], ranges, [True, True])
    ranges[0] = 9.0
    assert scan.ranges_m[0] == 1.0
    with pytest.raises(ValueError, match="read-only"):
        scan.ranges_m[0] = 5.0
    assert scan.occluded.tolist() == [False, False]


@pytest.mark.parametrize(
    ("angles", "ranges", "valid", "match"),
    [
        ([0.0], [1.0, 2.0], [True, True], "one length"),
        ([0.0], [math.nan], [True], "finite where valid"),
        ([math.inf], [1.0], [True], "angles_rad must be finite"),
    ],
)
def test_scan_rejects_inconsistent_readings(
    angles: list[float], ranges: list[float], valid: list[bool], match: str
) -> None:
    with pytest.raises(ScanError, match=match):
        Scan(0.0, Pose(0.0, 0.0, 0.0), angles, ranges, valid)


def test_pose_rejects_non_finite_values() -> None:
    with pytest.raises(ScanError, match="heading_rad"):
        Pose(0.0, 0.0, math.nan)
