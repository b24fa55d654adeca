"""The team's geometry and sensing: formation, array mountings, occlusion, range noise."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tbmap.sim.config import RobotsConfig, SensorConfig

__all__ = [
    "formation_offsets",
    "mounting_offsets",
    "noisy_ranges",
    "occluded_rays",
    "wrap_angle",
]


def wrap_angle(angles_rad: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles to [-pi, pi).

    Examples
    --------
    >>> wrap_angle([3 * np.pi / 2, -np.pi]).round(6).tolist()
    [-1.570796, -3.141593]
    """
    return np.asarray((np.asarray(angles_rad, dtype=float) + np.pi) % (2 * np.pi) - np.pi)


def formation_offsets(robots: RobotsConfig, *, cell_m: float) -> NDArray[np.float64]:
    """Return each robot's place in the formation frame, centroid at the origin.

    The formation frame has x along the direction of travel and y to its left. Robots go
    line abreast, robot 0 leftmost, ``spacing_m`` apart, while the line fits a corridor
    one cell wide (``(N - 1) spacing + 2 radius + 2 clearance <= cell``); otherwise they
    go in ranks of as many as fit (balanced), front rank first.

    Returns
    -------
    ndarray, shape (N, 2), metres

    Examples
    --------
    >>> formation_offsets(RobotsConfig(), cell_m=1.5).tolist()
    [[0.0, 0.2], [0.0, -0.2]]
    >>> formation_offsets(RobotsConfig(count=4), cell_m=1.5).round(3).tolist()
    [[0.2, 0.2], [0.2, -0.2], [-0.2, 0.2], [-0.2, -0.2]]
    """
    n = robots.count
    room = cell_m - 2 * robots.radius_m - 2 * robots.clearance_m
    per_rank = max(1, min(n, math.floor(room / robots.spacing_m + 1e-9) + 1))
    offsets = np.zeros((n, 2))
    n_ranks = math.ceil(n / per_rank)
    per_rank = math.ceil(n / n_ranks)  # balanced ranks: 4 robots go 2 by 2
    for index in range(n):
        rank, place = divmod(index, per_rank)
        in_rank = min(per_rank, n - rank * per_rank)
        offsets[index, 0] = ((n_ranks - 1) / 2 - rank) * robots.spacing_m
        offsets[index, 1] = ((in_rank - 1) / 2 - place) * robots.spacing_m
    offsets -= offsets.mean(axis=0)
    offsets[np.abs(offsets) < 1e-12] = 0.0
    return offsets


def mounting_offsets(robots: RobotsConfig, *, cell_m: float) -> NDArray[np.float64]:
    """Return each robot's array axis from the direction of travel, radians.

    Given ``mounting_offsets_deg``, those. Otherwise the N directions
    ``90 + 360 k / N`` degrees are shared out so that each array looks away from the
    formation's centroid as far as possible (the cyclic assignment of directions to
    robots, sorted by their bearing from the centroid, with the least total deviation).
    Ties go to robot 0 keeping +90. Two robots get +90 (robot 0, on the left) and -90
    degrees; a team of one keeps +90.

    Returns
    -------
    ndarray, shape (N,), radians, in [-pi, pi)

    Examples
    --------
    >>> np.degrees(mounting_offsets(RobotsConfig(), cell_m=1.5)).round(3).tolist()
    [90.0, -90.0]
    >>> np.degrees(mounting_offsets(RobotsConfig(count=4), cell_m=1.5)).round(3).tolist()
    [90.0, 0.0, -180.0, -90.0]
    """
    if robots.mounting_offsets_deg is not None:
        return wrap_angle(np.radians(robots.mounting_offsets_deg))
    n = robots.count
    directions = wrap_angle(np.radians(90.0 + 360.0 * np.arange(n) / n))
    offsets = formation_offsets(robots, cell_m=cell_m)
    norms = np.hypot(offsets[:, 0], offsets[:, 1])
    if n == 1 or np.any(norms < 1e-9):
        return directions
    bearings = np.arctan2(offsets[:, 1], offsets[:, 0])
    order = np.argsort(bearings, kind="stable")
    sorted_dirs = np.sort(directions)
    best_key, best = (math.inf, True), directions
    for shift in range(n):
        assigned = np.empty(n)
        assigned[order] = np.roll(sorted_dirs, -shift)
        cost = round(float(np.abs(wrap_angle(assigned - bearings)).sum()), 9)
        key = (cost, abs(assigned[0] - math.pi / 2) > 1e-9)  # ties: robot 0 keeps +90
        if key < best_key:
            best_key, best = key, assigned
    return best


def occluded_rays(
    positions_m: NDArray[np.float64],
    headings_rad: NDArray[np.float64],
    body_angles_rad: NDArray[np.float64],
    *,
    radius_m: float,
    margin_rad: float,
) -> NDArray[np.bool_]:
    """Mark the rays that point into a teammate's occluded sector.

    A teammate j at distance d and bearing b (seen from robot i) occludes the sector
    ``b +- (asin(radius / d) + margin)``; robots know it from the formation geometry.

    Parameters
    ----------
    positions_m : ndarray, shape (..., N, 2)
        Robot positions, metres, world frame.
    headings_rad : ndarray, shape (..., N)
        Robot headings, world frame.
    body_angles_rad : ndarray, shape (N, K)
        Each robot's ray angles in its body frame.
    radius_m : float
        Robot disk radius.
    margin_rad : float
        Extra half-width of each sector.

    Returns
    -------
    ndarray of bool, shape (..., N, K)

    Examples
    --------
    Robot 0 at the origin facing east, robot 1 0.4 m east: robot 0's ray at 0 is
    occluded, its ray at 90 degrees is not; robot 1's ray at 180 degrees is.

    >>> occluded_rays(np.array([[0.0, 0.0], [0.4, 0.0]]), np.zeros(2),
    ...               np.radians([[0.0, 90.0], [180.0, 90.0]]),
    ...               radius_m=0.08, margin_rad=0.1).tolist()
    [[True, False], [True, False]]
    """
    pos = np.asarray(positions_m, dtype=float)
    heading = np.asarray(headings_rad, dtype=float)
    n = pos.shape[-2]
    rel = pos[..., None, :, :] - pos[..., :, None, :]  # (..., i, j, 2): j seen from i
    dist = np.hypot(rel[..., 0], rel[..., 1])
    bearing = np.arctan2(rel[..., 1], rel[..., 0]) - heading[..., :, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        half = np.arcsin(np.clip(radius_m / dist, 0.0, 1.0)) + margin_rad
    not_self = ~np.eye(n, dtype=bool)
    diff = wrap_angle(body_angles_rad[:, None, :] - bearing[..., :, :, None])  # (..., i, j, K)
    inside = (np.abs(diff) <= half[..., None]) & not_self[:, :, None]
    return np.asarray(inside.any(axis=-2))


def noisy_ranges(
    true_m: NDArray[np.float64],
    sensor: SensorConfig,
    rng: np.random.Generator | int | None = None,
    *,
    noise: bool = True,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Turn true distances into infrared readings: noise, outliers and range limits.

    A reading is ``d + N(0, sigma(d))`` with ``sigma(d) = noise_sigma_m +
    noise_sigma_per_m * d**2``; with probability ``outlier_probability`` it is replaced by
    a uniform range in ``[min_range_m, max_range_m]`` (even where nothing was hit). A
    reading outside the valid range is "no return".

    Parameters
    ----------
    true_m : ndarray, any shape
        True distances, metres; ``inf`` where nothing is hit.
    sensor : SensorConfig
    rng : numpy.random.Generator or int or None
        Source of the noise; three arrays of ``true_m``'s shape are drawn (normal,
        outlier flag, outlier range), in that order.
    noise : bool
        False: exact readings, no outliers (nothing drawn).

    Returns
    -------
    ranges_m : ndarray, same shape, metres
        The readings; ``inf`` where not valid.
    valid : ndarray of bool, same shape

    Examples
    --------
    >>> ranges, valid = noisy_ranges(np.array([0.1, 0.5, np.inf]), SensorConfig(), noise=False)
    >>> ranges.tolist(), valid.tolist()
    ([inf, 0.5, inf], [False, True, False])
    """
    true = np.asarray(true_m, dtype=float)
    if noise:
        rng = np.random.default_rng(rng)
        normal = rng.standard_normal(true.shape)
        flag = rng.random(true.shape)
        uniform = rng.uniform(sensor.min_range_m, sensor.max_range_m, true.shape)
        with np.errstate(invalid="ignore"):
            sigma = sensor.noise_sigma_m + sensor.noise_sigma_per_m * true * true
            measured = true + sigma * normal
        measured = np.where(flag < sensor.outlier_probability, uniform, measured)
    else:
        measured = true.copy()
    valid = np.isfinite(measured) & (measured >= sensor.min_range_m)
    valid &= measured <= sensor.max_range_m
    return np.where(valid, measured, np.inf), valid
