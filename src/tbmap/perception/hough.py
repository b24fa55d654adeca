"""A Hough transform over points, (rho, theta), with non-maximum suppression.

A line is ``x cos(theta) + y sin(theta) = rho``: ``theta`` is its normal's direction,
``rho`` its signed distance from the origin of the points' frame. The accumulator is
vectorised numpy: one matrix product gives every point's rho for every theta, one
``bincount`` the votes.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tbmap.errors import PerceptionError
from tbmap.perception.params import PerceptionParams

__all__ = ["HoughLine", "as_points", "hough_accumulator", "hough_lines"]

THETA_MIN_RAD = -math.pi / 4
"""Accumulator angles cover [-pi/4, 3pi/4): the axis directions 0 and pi/2 lie inside."""


@dataclass(frozen=True, slots=True)
class HoughLine:
    """One line proposed by the Hough transform: ``x cos(theta) + y sin(theta) = rho``.

    Parameters
    ----------
    rho_m : float
        Signed distance of the line from the frame's origin, metres.
    theta_rad : float
        Direction of the line's normal, radians, in [-pi/4, 3pi/4).
    votes : int
        Accumulator votes of its peak (points within half a bin of the line).

    Examples
    --------
    >>> HoughLine(0.75, 0.0, 40).distance_to([[0.75, 1.0], [1.0, 0.0]]).round(3).tolist()
    [0.0, 0.25]
    """

    rho_m: float
    theta_rad: float
    votes: int = 0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rho_m) and math.isfinite(self.theta_rad)):
            msg = f"HoughLine needs finite rho and theta, got {self.rho_m!r}, {self.theta_rad!r}"
            raise PerceptionError(msg)
        object.__setattr__(self, "rho_m", float(self.rho_m))
        object.__setattr__(self, "theta_rad", float(self.theta_rad))
        object.__setattr__(self, "votes", int(self.votes))

    @property
    def normal(self) -> tuple[float, float]:
        """Unit normal (cos theta, sin theta)."""
        return (math.cos(self.theta_rad), math.sin(self.theta_rad))

    def distance_to(self, points: object) -> NDArray[np.float64]:
        """Return the unsigned distance of each point to the line, metres, shape (N,)."""
        array = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        nx, ny = self.normal
        return np.abs(array[:, 0] * nx + array[:, 1] * ny - self.rho_m)


def as_points(points: object, *, name: str = "points") -> NDArray[np.float64]:
    """Return ``points`` as a float (N, 2) array without its non-finite rows.

    Parameters
    ----------
    points : array_like, shape (N, 2) or (0,)
        Metres. Rows holding a NaN or an infinity are dropped (a real log may hold a few).

    Raises
    ------
    PerceptionError
        If ``points`` is not empty and not of shape (N, 2).

    Examples
    --------
    >>> as_points([[0.0, 1.0], [float("nan"), 2.0]]).tolist()
    [[0.0, 1.0]]
    >>> as_points([]).shape
    (0, 2)
    """
    try:
        array = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        msg = f"{name} must be an (N, 2) array of numbers: {exc}"
        raise PerceptionError(msg) from exc
    if array.size == 0:
        return np.zeros((0, 2))
    if array.ndim != 2 or array.shape[1] != 2:
        msg = f"{name} must have shape (N, 2), got {array.shape}"
        raise PerceptionError(msg)
    finite = np.isfinite(array).all(axis=1)
    return array if finite.all() else array[finite]


@functools.lru_cache(maxsize=16)
def _angles(theta_step_rad: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    count = max(1, round(math.pi / theta_step_rad))
    thetas = THETA_MIN_RAD + np.arange(count, dtype=np.float64) * (math.pi / count)
    basis = np.vstack([np.cos(thetas), np.sin(thetas)])
    thetas.flags.writeable = False
    basis.flags.writeable = False
    return thetas, basis


def hough_accumulator(
    points: NDArray[np.float64], *, rho_step_m: float, theta_step_rad: float
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """Return the Hough vote accumulator of ``points``.

    Parameters
    ----------
    points : ndarray, shape (N, 2), metres
        Finite points in any frame; ``rho`` is measured from that frame's origin.
    rho_step_m, theta_step_rad : float
        Bin sizes. The angle bins divide [-pi/4, 3pi/4) evenly (about ``theta_step_rad``).

    Returns
    -------
    accumulator : ndarray of int, shape (T, R)
        ``accumulator[i, j]`` counts the points whose rho at ``thetas[i]`` rounds to
        ``rhos[j]``.
    thetas : ndarray, shape (T,), radians
    rhos : ndarray, shape (R,), metres

    Examples
    --------
    >>> pts = np.column_stack([np.full(11, 0.75), np.linspace(-0.5, 0.5, 11)])
    >>> acc, thetas, rhos = hough_accumulator(pts, rho_step_m=0.05, theta_step_rad=np.pi / 20)
    >>> i, j = np.unravel_index(acc.argmax(), acc.shape)
    >>> int(acc[i, j]), round(float(thetas[i]), 3), round(float(rhos[j]), 3)
    (11, 0.0, 0.75)
    """
    thetas, basis = _angles(float(theta_step_rad))
    if points.shape[0] == 0:
        return np.zeros((thetas.size, 1), dtype=np.int64), thetas, np.zeros(1)
    reach = float(np.sqrt((points**2).sum(axis=1).max()))
    half = math.ceil(reach / rho_step_m) + 1
    rhos = np.arange(-half, half + 1, dtype=np.float64) * rho_step_m
    bins = _bins(points, basis, rho_step_m, half, rhos.size)
    votes = np.bincount(bins.ravel(), minlength=thetas.size * rhos.size).astype(np.int64)
    return votes.reshape(thetas.size, rhos.size), thetas, rhos


def _bins(
    points: NDArray[np.float64], basis: NDArray[np.float64], rho_step_m: float, half: int, size: int
) -> NDArray[np.intp]:
    # |rho| < half * rho_step_m, so the shifted value is positive and truncation rounds it
    scaled = (points * (1.0 / rho_step_m)) @ basis
    scaled += half + 0.5
    bins = scaled.astype(np.intp)
    bins += np.arange(basis.shape[1], dtype=np.intp) * size
    return bins


def hough_lines(points: object, *, params: PerceptionParams | None = None) -> tuple[HoughLine, ...]:
    """Return the lines of the strongest Hough peaks of ``points``, strongest first.

    Peaks are taken greedily: the accumulator's maximum is accepted; then the votes of
    the points within ``inlier_dist_m`` of its line are withdrawn from every bin (so a
    long wall leaves no side lobes that would outvote a short one) and the peak's
    neighbourhood (``nms_rho_m``, ``nms_theta_rad``) is cleared (non-maximum
    suppression); and so on, until ``max_lines`` lines or no peak of ``min_votes`` votes
    is left. When there are more than ``hough_max_points`` points, an even stride of them
    votes and the threshold is scaled to match.

    Parameters
    ----------
    points : array_like, shape (N, 2), metres
        Any frame; non-finite rows are ignored.
    params : PerceptionParams, optional
        Thresholds; the defaults of :class:`PerceptionParams` when omitted.

    Returns
    -------
    tuple of HoughLine
        In the points' frame (``rho`` from its origin).

    Examples
    --------
    >>> ys = np.linspace(-1.0, 1.0, 41)
    >>> pts = np.concatenate([np.column_stack([np.full(41, 0.75), ys]),
    ...                       np.column_stack([np.full(41, -0.75), ys])])
    >>> [(round(line.rho_m, 2), round(line.theta_rad, 2)) for line in hough_lines(pts)]
    [(-0.75, 0.0), (0.75, 0.0)]
    """
    params = params or PerceptionParams()
    array = as_points(points)
    if array.shape[0] < 2:
        return ()
    centre = 0.5 * (array.min(axis=0) + array.max(axis=0))
    stride = max(1, math.ceil(array.shape[0] / params.hough_max_points))
    voters = array[::stride] - centre
    thetas, basis = _angles(float(params.theta_step_rad))
    reach = float(np.sqrt((voters**2).sum(axis=1).max()))
    half = math.ceil(reach / params.rho_step_m) + 1
    rhos = np.arange(-half, half + 1) * params.rho_step_m
    size = thetas.size * rhos.size
    bins = _bins(voters, basis, params.rho_step_m, half, rhos.size)
    work = np.bincount(bins.ravel(), minlength=size).reshape(thetas.size, rhos.size)
    voting = np.ones(voters.shape[0], dtype=bool)
    threshold = max(1.0, params.min_votes / stride)
    theta_step = thetas[1] - thetas[0] if thetas.size > 1 else math.pi
    reach_t = round(params.nms_theta_rad / theta_step)
    reach_r = round(params.nms_rho_m / params.rho_step_m)
    lines: list[HoughLine] = []
    count_t = thetas.size
    while len(lines) < params.max_lines:
        flat = int(work.argmax())
        i, j = divmod(flat, work.shape[1])
        votes = int(work[i, j])
        if votes < threshold:
            break
        theta = float(thetas[i])
        rho = float(rhos[j]) + float(centre[0] * math.cos(theta) + centre[1] * math.sin(theta))
        lines.append(HoughLine(rho, theta, votes * stride))
        near = voting & (np.abs(voters @ basis[:, i] - float(rhos[j])) <= params.inlier_dist_m)
        if near.any():
            voting &= ~near
            work -= np.bincount(bins[near].ravel(), minlength=size).reshape(work.shape)
        rows = np.arange(i - reach_t, i + reach_t + 1)
        inside = (rows >= 0) & (rows < count_t)
        # across the theta wrap (theta + pi is theta with rho negated) clear the mirror
        mirror_rows = np.mod(rows[~inside], count_t)
        work[rows[inside], max(0, j - reach_r) : j + reach_r + 1] = 0
        if mirror_rows.size:
            jm = rhos.size - 1 - j
            work[mirror_rows, max(0, jm - reach_r) : jm + reach_r + 1] = 0
    return tuple(lines)
