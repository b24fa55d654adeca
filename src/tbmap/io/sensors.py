"""Sensor emulation on laser scans, and a virtual team that shares one laser's view.

A real log has one laser; the paper's robots each had five infrared rays over 180 degrees,
and two of them watched complementary halves. From a laser scan this module makes:

- :func:`emulate_laser`: the laser itself, optionally limited to a shorter range (a
  local view: walls 80 m away say nothing about the place the robot is in);
- :func:`emulate_ir5`: the 5-ray infrared array, taking the laser beam nearest each of
  the array's angles, clipped to the infrared range (0.2 to 1.5 m) with, if asked, the
  infrared noise model sigma = 0.01 + 0.02 d^2 and outliers (SPEC section 3);
- :func:`sector_bounds` and :func:`virtual_team`: the laser's field of view split into
  ``n`` complementary sectors, one per virtual robot, robot 0 the leftmost (for two
  robots, robot 0 watches the left half and robot 1 the right one, as in SPEC section 3).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from tbmap.errors import ScanError
from tbmap.scan import Scan

__all__ = [
    "IR_ANGLES_RAD",
    "IrParams",
    "SensorName",
    "emulate_ir5",
    "emulate_laser",
    "sector_bounds",
    "virtual_team",
]

#: The infrared array's ray angles from its axis: -90, -45, 0, 45, 90 degrees.
IR_ANGLES_RAD: tuple[float, ...] = tuple(math.radians(a) for a in (-90.0, -45.0, 0.0, 45.0, 90.0))

SensorName = Literal["ir5", "laser"]

# A ray or beam within this angle of a sector's bound belongs to the sector.
_BOUND_TOL_RAD = 1e-9


@dataclass(frozen=True, slots=True)
class IrParams:
    """The emulated infrared array (SPEC section 3 defaults).

    Parameters
    ----------
    min_range_m, max_range_m : float
        Valid range; a reading outside it is "no return" (0.2 and 1.5 m).
    noise : bool
        Add the infrared noise model (default False: the laser's own noise only).
    sigma_base_m, sigma_quad_per_m : float
        Noise sigma = sigma_base_m + sigma_quad_per_m * d^2 (0.01 m and 0.02 / m).
    outlier_prob : float
        With ``noise``, probability that a reading is a uniform random range in the valid
        interval (0.02).
    max_beam_gap_rad : float
        A ray takes the nearest laser beam only if that beam is within this angle; rays
        with no beam that near (outside the laser's field of view) are left out
        (default 1.5 degrees, more than the shared logs' beam spacing).

    Examples
    --------
    >>> IrParams().max_range_m
    1.5
    """

    min_range_m: float = 0.2
    max_range_m: float = 1.5
    noise: bool = False
    sigma_base_m: float = 0.01
    sigma_quad_per_m: float = 0.02
    outlier_prob: float = 0.02
    max_beam_gap_rad: float = math.radians(1.5)

    def __post_init__(self) -> None:
        if not (0.0 <= self.min_range_m < self.max_range_m < math.inf):
            msg = (
                "IrParams needs 0 <= min_range_m < max_range_m < inf, got "
                f"{self.min_range_m!r}, {self.max_range_m!r}"
            )
            raise ScanError(msg)
        for name in ("sigma_base_m", "sigma_quad_per_m", "max_beam_gap_rad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                msg = f"IrParams.{name} must be finite and >= 0, got {value!r}"
                raise ScanError(msg)
        if not 0.0 <= self.outlier_prob <= 1.0:
            msg = f"IrParams.outlier_prob must be in [0, 1], got {self.outlier_prob!r}"
            raise ScanError(msg)


def sector_bounds(
    n_robots: int, *, fov_rad: tuple[float, float] = (-math.pi / 2, math.pi / 2)
) -> tuple[tuple[float, float], ...]:
    """Split a field of view into ``n_robots`` equal, complementary sectors.

    Parameters
    ----------
    n_robots : int
        Number of virtual robots, >= 1.
    fov_rad : (float, float)
        The field of view (low, high), radians in the body frame; default the shared
        logs' laser, -90 to +90 degrees.

    Returns
    -------
    tuple of (low, high)
        One sector per robot, robot 0 the leftmost (highest angles).

    Examples
    --------
    >>> [tuple(round(math.degrees(a)) for a in s) for s in sector_bounds(2)]
    [(0, 90), (-90, 0)]
    """
    if n_robots < 1:
        msg = f"n_robots must be >= 1, got {n_robots}"
        raise ScanError(msg)
    low, high = (float(a) for a in fov_rad)
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        msg = f"fov_rad must be a finite (low, high) with low < high, got {fov_rad!r}"
        raise ScanError(msg)
    edges = np.linspace(high, low, n_robots + 1)
    return tuple((float(edges[k + 1]), float(edges[k])) for k in range(n_robots))


def _scan_fov(scan: Scan) -> tuple[float, float]:
    """The field of view of evenly spaced beams: from the first beam to one step past the last.

    CARMEN's beam ``i`` is at ``-90 + i * 180 / n`` degrees, so its field is [-90, 90).
    """
    angles = scan.angles_rad
    if angles.size == 0:
        msg = f"scan at {scan.time_s} s has no rays"
        raise ScanError(msg)
    low, high = float(angles.min()), float(angles.max())
    step = (high - low) / (angles.size - 1) if angles.size > 1 else 0.0
    return low, high + step if step > 0.0 else high + _BOUND_TOL_RAD


def _subset(scan: Scan, keep: NDArray[np.bool_] | NDArray[np.intp], robot: int) -> Scan:
    return Scan(
        scan.time_s,
        scan.pose,
        scan.angles_rad[keep],
        scan.ranges_m[keep],
        scan.valid[keep],
        scan.occluded[keep],
        robot=robot,
    )


def emulate_laser(
    scan: Scan,
    *,
    sector_rad: tuple[float, float] | None = None,
    max_range_m: float | None = None,
    robot: int | None = None,
) -> Scan:
    """Return the laser beams of one sector, optionally limited in range.

    Parameters
    ----------
    scan : Scan
        A laser scan.
    sector_rad : (float, float), optional
        Keep the beams with ``low <= angle < high`` (``<= high`` for a sector that ends
        at the scan's last beam); default all.
    max_range_m : float, optional
        Readings beyond it become "no return" (``valid=False``, range ``+inf``).
    robot : int, optional
        The virtual robot's index (default the scan's).

    Returns
    -------
    Scan

    Examples
    --------
    >>> from tbmap.scan import Pose
    >>> scan = Scan(0.0, Pose(0, 0, 0), [-0.5, 0.0, 0.5], [1.0, 5.0, 2.0], [True] * 3)
    >>> left = emulate_laser(scan, sector_rad=(0.0, 1.0), max_range_m=3.0, robot=1)
    >>> left.angles_rad.tolist(), left.valid.tolist(), left.robot
    ([0.0, 0.5], [False, True], 1)
    """
    who = scan.robot if robot is None else robot
    angles = scan.angles_rad
    keep = np.ones(angles.size, dtype=bool)
    if sector_rad is not None:
        low, high = sector_rad
        keep = angles >= low - _BOUND_TOL_RAD
        last_sector = angles.size == 0 or high >= float(angles.max())
        if last_sector:  # the leftmost sector keeps the scan's last beam
            keep &= angles <= high + _BOUND_TOL_RAD
        else:
            keep &= angles < high - _BOUND_TOL_RAD
    part = _subset(scan, keep, who)
    if max_range_m is None:
        return part
    if not (math.isfinite(max_range_m) and max_range_m > 0.0):
        msg = f"max_range_m must be positive and finite, got {max_range_m!r}"
        raise ScanError(msg)
    valid = part.valid & (part.ranges_m <= max_range_m)
    return Scan(
        part.time_s,
        part.pose,
        part.angles_rad,
        np.where(valid, part.ranges_m, np.inf),
        valid,
        part.occluded,
        robot=who,
    )


def emulate_ir5(
    scan: Scan,
    *,
    axis_rad: float = 0.0,
    sector_rad: tuple[float, float] | None = None,
    params: IrParams | None = None,
    rng: np.random.Generator | int | None = None,
    robot: int | None = None,
) -> Scan:
    """Emulate the paper's 5-ray infrared array from a laser scan.

    Each ray at ``axis_rad + a`` (``a`` in :data:`IR_ANGLES_RAD`) takes the laser beam
    nearest to it; rays with no beam within ``params.max_beam_gap_rad`` or outside
    ``sector_rad`` are left out. A reading is valid when the laser returned and the
    (noisy) range lies in ``[min_range_m, max_range_m]``; otherwise it is "no return".

    Parameters
    ----------
    scan : Scan
        A laser scan.
    axis_rad : float
        The array's axis in the body frame (0: straight ahead).
    sector_rad : (float, float), optional
        Keep only rays inside this sector (bounds included).
    params : IrParams, optional
        Range limits and noise.
    rng : numpy.random.Generator or int or None
        Randomness of the noise (used only when ``params.noise``).
    robot : int, optional
        The virtual robot's index (default the scan's).

    Returns
    -------
    Scan
        Up to five rays, angles those of the array (not of the beams taken).

    Examples
    --------
    >>> from tbmap.scan import Pose
    >>> angles = np.radians(np.arange(-90.0, 90.0, 1.0))
    >>> scan = Scan(0.0, Pose(0, 0, 0), angles, np.full(180, 1.0), np.ones(180, bool))
    >>> ir = emulate_ir5(scan)
    >>> np.degrees(ir.angles_rad).round().tolist(), ir.valid.tolist()
    ([-90.0, -45.0, 0.0, 45.0, 90.0], [True, True, True, True, True])
    """
    params = params or IrParams()
    who = scan.robot if robot is None else robot
    if not math.isfinite(axis_rad):
        msg = f"axis_rad must be finite, got {axis_rad!r}"
        raise ScanError(msg)
    rays = axis_rad + np.array(IR_ANGLES_RAD)
    beams = scan.angles_rad
    if beams.size == 0:
        msg = f"scan at {scan.time_s} s has no rays"
        raise ScanError(msg)
    gap = np.abs(np.angle(np.exp(1j * (rays[:, None] - beams[None, :]))))
    nearest = np.argmin(gap, axis=1)
    keep = gap[np.arange(rays.size), nearest] <= params.max_beam_gap_rad + _BOUND_TOL_RAD
    if sector_rad is not None:
        low, high = sector_rad
        keep &= (rays >= low - _BOUND_TOL_RAD) & (rays <= high + _BOUND_TOL_RAD)
    rays, nearest = rays[keep], nearest[keep]
    returned = scan.valid[nearest]
    ranges = np.where(returned, scan.ranges_m[nearest], np.inf)
    if params.noise and ranges.size:
        generator = np.random.default_rng(rng)
        finite = np.where(returned, ranges, 0.0)
        sigma = params.sigma_base_m + params.sigma_quad_per_m * finite**2
        noisy = finite + generator.normal(0.0, 1.0, ranges.size) * sigma
        outlier = generator.random(ranges.size) < params.outlier_prob
        uniform = generator.uniform(params.min_range_m, params.max_range_m, ranges.size)
        noisy = np.where(outlier, uniform, noisy)
        # an outlier can make a ray that saw nothing report a range
        returned = returned | outlier
        ranges = np.where(returned, noisy, np.inf)
    valid = returned & (ranges >= params.min_range_m) & (ranges <= params.max_range_m)
    return Scan(
        scan.time_s,
        scan.pose,
        rays,
        np.where(valid, ranges, np.inf),
        valid,
        scan.occluded[nearest],
        robot=who,
    )


def virtual_team(
    scan: Scan,
    *,
    n_robots: int = 2,
    sensor: SensorName = "laser",
    laser_range_m: float | None = None,
    ir_params: IrParams | None = None,
    rngs: Sequence[np.random.Generator] | None = None,
) -> tuple[Scan, ...]:
    """Split one laser scan into the scans of ``n_robots`` virtual robots.

    The scan's field of view is cut into complementary sectors (:func:`sector_bounds`),
    robot 0 the leftmost. With ``sensor="laser"`` each robot gets its sector's beams
    (limited to ``laser_range_m`` if given); with ``sensor="ir5"`` each robot carries an
    infrared array whose axis points at the middle of its sector, and keeps the rays
    that fall inside the sector (for one robot: all five rays over the front 180
    degrees; for two: rays at 0, 45, 90 degrees for the left robot and -90, -45, 0 for
    the right one, the two complementary halves of SPEC section 3).

    Parameters
    ----------
    scan : Scan
        A laser scan.
    n_robots : int
        Number of virtual robots, >= 1.
    sensor : {"laser", "ir5"}
        The emulated sensor.
    laser_range_m : float, optional
        Range limit of the laser sensor.
    ir_params : IrParams, optional
        The infrared array.
    rngs : sequence of numpy.random.Generator, optional
        One generator per robot for the infrared noise (see
        ``numpy.random.SeedSequence.spawn``); needed only with ``ir_params.noise``.

    Returns
    -------
    tuple of Scan
        One scan per robot, ``robot`` set to 0 .. n_robots - 1.

    Examples
    --------
    >>> from tbmap.scan import Pose
    >>> angles = np.radians(np.arange(-90.0, 90.0, 1.0))
    >>> scan = Scan(0.0, Pose(0, 0, 0), angles, np.full(180, 1.0), np.ones(180, bool))
    >>> left, right = virtual_team(scan, sensor="ir5")
    >>> np.degrees(left.angles_rad).round().tolist(), np.degrees(right.angles_rad).tolist()
    ([0.0, 45.0, 90.0], [-90.0, -45.0, 0.0])
    >>> [s.angles_rad.size for s in virtual_team(scan, sensor="laser")]
    [90, 90]
    """
    if sensor not in ("laser", "ir5"):
        msg = f"sensor must be 'laser' or 'ir5', got {sensor!r}"
        raise ScanError(msg)
    sectors = sector_bounds(n_robots, fov_rad=_scan_fov(scan))
    if sensor == "laser":
        return tuple(
            emulate_laser(scan, sector_rad=sector, max_range_m=laser_range_m, robot=k)
            for k, sector in enumerate(sectors)
        )
    params = ir_params or IrParams()
    if params.noise and (rngs is None or len(rngs) != n_robots):
        msg = "the infrared noise needs one generator per robot (rngs)"
        raise ScanError(msg)
    return tuple(
        emulate_ir5(
            scan,
            axis_rad=0.5 * (sector[0] + sector[1]),
            sector_rad=sector,
            params=params,
            rng=None if rngs is None else rngs[k],
            robot=k,
        )
        for k, sector in enumerate(sectors)
    )
