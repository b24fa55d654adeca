"""Shared value types of range readings: a :class:`Pose` and a :class:`Scan`.

The simulator (:mod:`tbmap.sim`) and the log readers (:mod:`tbmap.io`) make them,
perception (:mod:`tbmap.perception`) reads them, so perception never needs the simulator.

Conventions (see the README): metres and radians; x east, y north; angles
counter-clockwise from east. A scan's pose is the pose the robot *believes* it has:
position from odometry, heading from the compass. Ray angles are in the robot's body
frame (counter-clockwise from its heading), mounting offset of the array included.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from tbmap.errors import ScanError

__all__ = ["Pose", "Scan"]


def _frozen_array(values: object, dtype: type, name: str) -> NDArray[np.generic]:
    array: NDArray[np.generic] = np.array(values, dtype=dtype, copy=True)
    if array.ndim != 1:
        msg = f"{name} must be one-dimensional, got shape {array.shape}"
        raise ScanError(msg)
    array.flags.writeable = False
    return array


@dataclass(frozen=True, slots=True)
class Pose:
    """A planar pose: position in metres, heading in radians counter-clockwise from east.

    Examples
    --------
    >>> Pose(1.0, 2.0, math.pi / 2).heading_rad
    1.5707963267948966
    """

    x_m: float
    y_m: float
    heading_rad: float

    def __post_init__(self) -> None:
        for name in ("x_m", "y_m", "heading_rad"):
            value = getattr(self, name)
            if not math.isfinite(value):
                msg = f"Pose.{name} must be finite, got {value!r}"
                raise ScanError(msg)
            object.__setattr__(self, name, float(value))


@dataclass(frozen=True, slots=True)
class Scan:
    """One robot's range readings at one instant.

    Parameters
    ----------
    time_s : float
        Time of the readings, seconds.
    pose : Pose
        The robot's believed pose (odometry position, compass heading), world frame.
    angles_rad : array_like, shape (K,)
        Ray angles in the body frame, radians counter-clockwise from the heading.
    ranges_m : array_like, shape (K,)
        Measured ranges, metres; meaningful only where ``valid``.
    valid : array_like of bool, shape (K,)
        True where the ray returned within the sensor's range.
    occluded : array_like of bool, shape (K,), optional
        True where the ray lies in a sector a teammate occludes: never evidence.
    robot : int
        The robot's index in its team (0-based).

    Examples
    --------
    >>> scan = Scan(0.0, Pose(0.0, 0.0, 0.0), [0.0, math.pi / 2], [1.0, 2.0], [True, False])
    >>> scan.endpoints().round(6).tolist()
    [[1.0, 0.0]]
    """

    time_s: float
    pose: Pose
    angles_rad: NDArray[np.float64]
    ranges_m: NDArray[np.float64]
    valid: NDArray[np.bool_]
    occluded: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, dtype=bool))
    robot: int = 0

    def __post_init__(self) -> None:
        if not math.isfinite(self.time_s):
            msg = f"Scan.time_s must be finite, got {self.time_s!r}"
            raise ScanError(msg)
        angles = _frozen_array(self.angles_rad, np.float64, "angles_rad")
        ranges = _frozen_array(self.ranges_m, np.float64, "ranges_m")
        valid = _frozen_array(self.valid, np.bool_, "valid")
        occluded_in = self.occluded
        if np.size(occluded_in) == 0 and angles.size > 0:
            occluded_in = np.zeros(angles.size, dtype=bool)
        occluded = _frozen_array(occluded_in, np.bool_, "occluded")
        sizes = {angles.size, ranges.size, valid.size, occluded.size}
        if len(sizes) != 1:
            msg = (
                "Scan arrays must have one length: angles_rad "
                f"{angles.size}, ranges_m {ranges.size}, valid {valid.size}, "
                f"occluded {occluded.size}"
            )
            raise ScanError(msg)
        if not np.all(np.isfinite(angles)):
            msg = "Scan.angles_rad must be finite"
            raise ScanError(msg)
        if np.any(valid & ~np.isfinite(ranges)):
            msg = "Scan.ranges_m must be finite where valid"
            raise ScanError(msg)
        object.__setattr__(self, "time_s", float(self.time_s))
        object.__setattr__(self, "angles_rad", angles)
        object.__setattr__(self, "ranges_m", ranges)
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "occluded", occluded)
        object.__setattr__(self, "robot", int(self.robot))

    @property
    def usable(self) -> NDArray[np.bool_]:
        """Mask of the readings that may serve as evidence: valid and not occluded."""
        return self.valid & ~self.occluded

    def endpoints(self) -> NDArray[np.float64]:
        """Return the usable readings' end-points in the world frame.

        Returns
        -------
        ndarray, shape (M, 2), metres
            One row (x, y) per valid, non-occluded reading, world (odometry) frame.
        """
        keep = self.usable
        bearing = self.pose.heading_rad + self.angles_rad[keep]
        ranges = self.ranges_m[keep]
        x = self.pose.x_m + ranges * np.cos(bearing)
        y = self.pose.y_m + ranges * np.sin(bearing)
        return np.column_stack([x, y])
