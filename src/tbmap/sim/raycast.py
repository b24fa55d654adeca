"""Vectorised ray casting against wall segments and robot disks."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["cast_rays", "cast_rays_loop"]

_EPS = 1e-12


def cast_rays(
    origins_m: ArrayLike,
    angles_rad: ArrayLike,
    segments_m: ArrayLike,
    *,
    disks_m: ArrayLike | None = None,
    owners: ArrayLike | None = None,
    max_range_m: float = np.inf,
) -> NDArray[np.float64]:
    """Return the distance from each ray's origin to the first wall or disk it hits.

    Parameters
    ----------
    origins_m : array_like, shape (R, 2)
        Ray origins (x, y), metres, world frame.
    angles_rad : array_like, shape (R,)
        Ray directions, radians counter-clockwise from east (world frame).
    segments_m : array_like, shape (S, 2 * 2)
        Wall segments ``(x0, y0, x1, y1)``, metres.
    disks_m : array_like, shape (D, 3), optional
        Disks ``(x, y, radius)`` the rays can hit (the robots).
    owners : array_like of int, shape (R,), optional
        Index in ``disks_m`` of the disk each ray starts from, which it ignores
        (``-1``: none). Rays also ignore any disk that holds their origin.
    max_range_m : float
        Distances beyond it are returned as ``inf`` (no hit within range).

    Returns
    -------
    ndarray, shape (R,), metres
        Distance to the first hit, ``inf`` where nothing is hit within ``max_range_m``.

    Examples
    --------
    A ray from the origin east to a wall at x = 2, another north that misses it:

    >>> cast_rays([[0, 0], [0, 0]], [0.0, np.pi / 2], [[2, -1, 2, 1]]).tolist()
    [2.0, inf]
    >>> cast_rays([[0, 0]], [0.0], np.zeros((0, 4)), disks_m=[[1, 0, 0.25]]).tolist()
    [0.75]
    """
    origins = np.asarray(origins_m, dtype=float).reshape(-1, 2)
    angles = np.asarray(angles_rad, dtype=float).reshape(-1)
    segments = np.asarray(segments_m, dtype=float).reshape(-1, 4)
    if origins.shape[0] != angles.shape[0]:
        msg = f"origins_m has {origins.shape[0]} rays but angles_rad has {angles.shape[0]}"
        raise ValueError(msg)
    dx = np.cos(angles)[:, None]
    dy = np.sin(angles)[:, None]
    px = origins[:, 0:1]
    py = origins[:, 1:2]
    best = np.full(origins.shape[0], np.inf)
    if segments.shape[0]:
        ax, ay = segments[:, 0], segments[:, 1]
        ex, ey = segments[:, 2] - ax, segments[:, 3] - ay
        denom = dx * ey - dy * ex  # (R, S)
        wx = ax - px
        wy = ay - py
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (wx * ey - wy * ex) / denom
            u = (wx * dy - wy * dx) / denom
        hit = (np.abs(denom) > _EPS) & (t > _EPS) & (u >= -1e-9) & (u <= 1.0 + 1e-9)
        best = np.min(np.where(hit, t, np.inf), axis=1)
    if disks_m is not None:
        disks = np.asarray(disks_m, dtype=float).reshape(-1, 3)
        if disks.shape[0]:
            cx = px - disks[:, 0]  # origin minus centre, (R, D)
            cy = py - disks[:, 1]
            b = cx * dx + cy * dy
            c = cx * cx + cy * cy - disks[:, 2] ** 2
            disc = b * b - c
            with np.errstate(invalid="ignore"):
                t = -b - np.sqrt(disc)
            hit = (disc >= 0.0) & (c > 0.0) & (t > _EPS)
            if owners is not None:
                own = np.asarray(owners, dtype=np.int64).reshape(-1)
                hit &= own[:, None] != np.arange(disks.shape[0])[None, :]
            best = np.minimum(best, np.min(np.where(hit, t, np.inf), axis=1))
    best[best > max_range_m] = np.inf
    return best


def cast_rays_loop(
    origins_m: ArrayLike,
    angles_rad: ArrayLike,
    segments_m: ArrayLike,
    *,
    disks_m: ArrayLike | None = None,
    owners: ArrayLike | None = None,
    max_range_m: float = np.inf,
) -> NDArray[np.float64]:
    """Return the same as :func:`cast_rays`, one ray and one obstacle at a time.

    The plain-Python reference that the tests and the benchmark compare against.

    Examples
    --------
    >>> cast_rays_loop([[0, 0]], [0.0], [[2, -1, 2, 1]]).tolist()
    [2.0]
    """
    import math

    origins = np.asarray(origins_m, dtype=float).reshape(-1, 2).tolist()
    angles = np.asarray(angles_rad, dtype=float).reshape(-1).tolist()
    segments = np.asarray(segments_m, dtype=float).reshape(-1, 4).tolist()
    disks = [] if disks_m is None else np.asarray(disks_m, dtype=float).reshape(-1, 3).tolist()
    own = [-1] * len(origins) if owners is None else [int(v) for v in np.ravel(owners)]
    out = []
    for (px, py), angle, owner in zip(origins, angles, own, strict=True):
        dx, dy = math.cos(angle), math.sin(angle)
        best = math.inf
        for ax, ay, bx, by in segments:
            ex, ey = bx - ax, by - ay
            denom = dx * ey - dy * ex
            if abs(denom) <= _EPS:
                continue
            wx, wy = ax - px, ay - py
            t = (wx * ey - wy * ex) / denom
            u = (wx * dy - wy * dx) / denom
            if t > _EPS and -1e-9 <= u <= 1.0 + 1e-9:
                best = min(best, t)
        for index, (x, y, r) in enumerate(disks):
            if index == owner:
                continue
            cx, cy = px - x, py - y
            b = cx * dx + cy * dy
            c = cx * cx + cy * cy - r * r
            disc = b * b - c
            if c > 0.0 and disc >= 0.0:
                t = -b - math.sqrt(disc)
                if t > _EPS:
                    best = min(best, t)
        out.append(best if best <= max_range_m else math.inf)
    return np.array(out, dtype=float)
