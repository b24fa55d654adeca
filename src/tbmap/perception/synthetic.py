"""Seeded synthetic local maps of the 15 oriented patterns, for tests and benchmarks.

Perception never imports the simulator, yet needs local maps whose truth is known. This
module builds the walls of one grid cell (centred at the origin, side ``cell_m``) and of
its open neighbours (each a corridor leading away), casts rays from the robot over a full
turn, and applies SPEC section 3's range sensor: range 0.2 to 1.5 m, Gaussian noise of
sigma = 0.01 + 0.02 d^2 m, outliers with probability 0.02 at a uniform range, and compass
noise on each reading's bearing (sigma 2 degrees). Only what such a sensor can see ends
in the map: the nearest wall along each ray, within range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tbmap.errors import PerceptionError
from tbmap.patterns import labels_from_open_sides, oriented_frame

__all__ = [
    "PATTERN_NAMES",
    "SensorModel",
    "cell_walls",
    "open_sides_of",
    "pattern_labels",
    "ray_cast",
    "synthetic_local_map",
]

PATTERN_NAMES: tuple[str, ...] = oriented_frame().elements
"""The 15 oriented patterns of SPEC section 1 (the pattern library's frame)."""

_SIDES = "NESW"
_OUTWARD = {"N": (0.0, 1.0), "E": (1.0, 0.0), "S": (0.0, -1.0), "W": (-1.0, 0.0)}
_QUADRANTS = (("N", "E"), ("S", "E"), ("S", "W"), ("N", "W"))


@dataclass(frozen=True, slots=True)
class SensorModel:
    """An infrared range sensor (SPEC section 3 defaults) and the compass's noise.

    Parameters
    ----------
    min_range_m, max_range_m : float
        Valid range; readings outside it are "no return" (0.2, 1.5 m).
    sigma_base_m, sigma_quad_per_m : float
        Range noise sigma = sigma_base_m + sigma_quad_per_m * d^2 (0.01 m, 0.02 1/m).
    outlier_prob : float
        Probability that a reading is a uniform random range in the valid range (0.02).
    compass_sigma_rad : float
        Gaussian noise of each reading's bearing (2 degrees).

    Examples
    --------
    >>> SensorModel().sigma_m(1.5)
    0.055
    >>> SensorModel.noise_free().outlier_prob
    0.0
    """

    min_range_m: float = 0.2
    max_range_m: float = 1.5
    sigma_base_m: float = 0.01
    sigma_quad_per_m: float = 0.02
    outlier_prob: float = 0.02
    compass_sigma_rad: float = math.radians(2.0)

    @classmethod
    def noise_free(cls) -> SensorModel:
        """The same range limits without any noise or outliers."""
        return cls(sigma_base_m=0.0, sigma_quad_per_m=0.0, outlier_prob=0.0, compass_sigma_rad=0.0)

    def sigma_m(self, distance_m: float) -> float:
        """Range noise sigma at a distance, metres."""
        return round(self.sigma_base_m + self.sigma_quad_per_m * distance_m**2, 12)


def open_sides_of(pattern: str) -> str:
    """Return the open sides of a pattern name (``"T:ESW"`` or just ``"ESW"``), NESW order.

    Examples
    --------
    >>> open_sides_of("L:ES"), open_sides_of("wn")
    ('ES', 'NW')
    """
    sides = pattern.split(":")[-1].upper()
    if not sides or any(side not in _SIDES for side in sides) or len(set(sides)) != len(sides):
        msg = f"bad pattern {pattern!r}: open sides must be distinct letters of NESW"
        raise PerceptionError(msg)
    return "".join(side for side in _SIDES if side in sides)


def pattern_labels(pattern: str) -> frozenset[str]:
    """Return a pattern's atomic labels by SPEC section 5's rule (the pattern library's).

    Examples
    --------
    >>> sorted(pattern_labels("T:ESW"))
    ['C_SE', 'C_SW', 'W_N']
    """
    return labels_from_open_sides(open_sides_of(pattern))


def cell_walls(pattern: str, *, cell_m: float = 1.5) -> NDArray[np.float64]:
    """Return the wall segments of a pattern's cell, centred at the origin, and neighbours.

    A closed side is a wall along the cell's side; an open side leads into a neighbour
    cell that is a corridor going away, with walls on its two flanks.

    Returns
    -------
    ndarray, shape (M, 2, 2), metres
        ``walls[k] = [[x0, y0], [x1, y1]]``, world frame with the cell centre at 0.

    Examples
    --------
    >>> walls = cell_walls("D:S")
    >>> walls.shape, walls[0].tolist()
    ((5, 2, 2), [[0.75, 0.75], [-0.75, 0.75]])
    """
    open_sides = open_sides_of(pattern)
    h = cell_m / 2.0
    walls: list[tuple[tuple[float, float], tuple[float, float]]] = []
    for side in _SIDES:
        ox, oy = _OUTWARD[side]
        px, py = -oy, ox  # along the side
        if side not in open_sides:
            walls.append(((ox * h - px * h, oy * h - py * h), (ox * h + px * h, oy * h + py * h)))
            continue
        for flank in (-1.0, 1.0):
            fx, fy = flank * px * h, flank * py * h
            walls.append(((ox * h + fx, oy * h + fy), (ox * 3 * h + fx, oy * 3 * h + fy)))
    return np.array(walls, dtype=np.float64)


def ray_cast(
    origin: tuple[float, float], bearings_rad: NDArray[np.float64], walls: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Return the distance along each ray to the nearest wall (``inf`` when none).

    Parameters
    ----------
    origin : tuple of float
        The rays' start, metres.
    bearings_rad : ndarray, shape (K,)
        Ray directions, radians counter-clockwise from east.
    walls : ndarray, shape (M, 2, 2)
        Wall segments.

    Examples
    --------
    >>> ray_cast((0.0, 0.0), np.array([0.0, np.pi]), cell_walls("O:NS")).tolist()
    [0.75, 0.75]
    """
    dx, dy = np.cos(bearings_rad)[:, None], np.sin(bearings_rad)[:, None]
    ax, ay = walls[None, :, 0, 0] - origin[0], walls[None, :, 0, 1] - origin[1]
    ex, ey = (
        walls[None, :, 1, 0] - walls[None, :, 0, 0],
        walls[None, :, 1, 1] - walls[None, :, 0, 1],
    )
    det = ex * dy - ey * dx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ex * ay - ey * ax) / det  # distance along the ray
        u = (dx * ay - dy * ax) / det  # position along the wall, 0..1
    hit = (np.abs(det) > 1e-12) & (t > 1e-9) & (u >= 0.0) & (u <= 1.0)
    distance = np.where(hit, t, np.inf)
    result: NDArray[np.float64] = distance.min(axis=1)
    return result


def synthetic_local_map(
    pattern: str,
    *,
    robot_xy: tuple[float, float] = (0.0, 0.0),
    n_readings: int = 1000,
    sensor: SensorModel | None = None,
    cell_m: float = 1.5,
    rng: np.random.Generator | int | None = None,
) -> NDArray[np.float64]:
    """Return the local map a robot builds turning once on the spot inside a pattern.

    Parameters
    ----------
    pattern : str
        An oriented pattern name such as ``"T:ESW"``.
    robot_xy : tuple of float
        The robot's position relative to the cell centre, metres.
    n_readings : int
        Readings over the turn, evenly spread with a random phase (a SAETTA turn: 8 s,
        25 Hz, 5 rays = 1000).
    sensor : SensorModel, optional
        Default :class:`SensorModel` (noisy); :meth:`SensorModel.noise_free` for none.
    cell_m : float
        Side of a cell, metres.
    rng : numpy.random.Generator or int or None
        Seed or generator of the noise and the phase.

    Returns
    -------
    ndarray, shape (N, 2), metres
        Valid readings' end-points in the compass frame, robot at the origin.

    Examples
    --------
    >>> pts = synthetic_local_map("O:NS", sensor=SensorModel.noise_free(), rng=0)
    >>> pts.shape[0] > 500, bool(np.allclose(np.abs(pts[:, 0]), 0.75))
    (True, True)
    """
    sensor = sensor or SensorModel()
    rng = np.random.default_rng(rng)
    walls = cell_walls(pattern, cell_m=cell_m)
    if n_readings < 1:
        msg = f"n_readings must be >= 1, got {n_readings}"
        raise PerceptionError(msg)
    phase = rng.uniform(0.0, 2.0 * math.pi / n_readings)
    bearings = phase + np.arange(n_readings, dtype=np.float64) * (2.0 * math.pi / n_readings)
    true = ray_cast(robot_xy, bearings, walls)
    finite = np.isfinite(true)
    sigma = sensor.sigma_base_m + sensor.sigma_quad_per_m * np.where(finite, true, 0.0) ** 2
    measured = true + rng.normal(size=n_readings) * sigma
    outlier = rng.random(n_readings) < sensor.outlier_prob
    measured = np.where(
        outlier, rng.uniform(sensor.min_range_m, sensor.max_range_m, n_readings), measured
    )
    valid = np.isfinite(measured) & (measured >= sensor.min_range_m)
    valid &= measured <= sensor.max_range_m
    believed = bearings + rng.normal(size=n_readings) * sensor.compass_sigma_rad
    r = measured[valid]
    return np.column_stack([r * np.cos(believed[valid]), r * np.sin(believed[valid])])
