"""The local map: one robot's recent readings as points in its current compass frame.

SPEC section 4: the points of the robot's readings over the last window — the last
360-degree turn, or the last 2 s of motion — in the current compass frame via odometry.

The window is found walking back from the latest scan: a scan is kept while (a) the robot
has moved (translated) for at most ``motion_window_s`` since it, or it was taken within
``near_m`` of the robot's current position, (b) the robot had not
yet turned a full ``turn_rad`` since it (the heading change is measured on the unwrapped
compass heading, so compass noise does not add up), and (c) it is at most
``max_window_s`` old. So a robot turning in place sees its last full turn; a robot that
drove on after a turn keeps the turn until it is ``near_m`` from where it turned (and has
driven ``motion_window_s``); a robot driving straight sees the last ``near_m`` of its path
(at least its last ``motion_window_s`` of motion).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from tbmap.errors import PerceptionError
from tbmap.scan import Pose, Scan

__all__ = ["LocalMap", "LocalMapParams", "build_local_map"]


@dataclass(frozen=True, slots=True)
class LocalMapParams:
    """The window of a local map.

    Parameters
    ----------
    turn_rad : float
        *SPEC*: a full turn, 2 pi; scans older than the last turn of this size are left out.
    motion_window_s : float
        *SPEC*: scans older than this much time spent moving are left out (2 s) ...
    near_m : float
        ... unless they were taken within this distance of the robot's current position
        (1.05 m: the team turns 0.45 m into an opening's 1.5 m cell, see
        ``RobotsConfig.opening_advance_m``). So the last turn stays in the local map until
        the team has driven out of the turn's cell, and a robot driving sees the last
        1.05 m of its path (7 s at 0.15 m/s), not only 2 s (0.3 m), of the walls.
        SPEC's "last 2 s of motion" is kept as the least; the distance is this package's
        choice, measured in the README's Perception section.
    max_window_s : float
        No scan older than this is kept, moving or not (20 s; a 360-degree turn at
        45 deg/s takes 8 s).
    still_speed_m_s : float
        Between two scans, the robot counts as moving when its odometry speed exceeds
        this (0.01 m/s).

    Examples
    --------
    >>> LocalMapParams().motion_window_s
    2.0
    """

    turn_rad: float = 2.0 * math.pi
    motion_window_s: float = 2.0
    near_m: float = 1.05
    max_window_s: float = 20.0
    still_speed_m_s: float = 0.01

    def __post_init__(self) -> None:
        for item in fields(self):
            value = float(getattr(self, item.name))
            if not math.isfinite(value) or value <= 0.0:
                msg = f"LocalMapParams.{item.name} must be finite and > 0, got {value!r}"
                raise PerceptionError(msg)
            object.__setattr__(self, item.name, value)


@dataclass(frozen=True, slots=True)
class LocalMap:
    """A robot's local map at one instant.

    Attributes
    ----------
    points_m : ndarray, shape (N, 2), metres
        Usable readings' end-points in the current compass frame (robot at the origin),
        rotated by minus ``axis_offset_rad``; read-only.
    robot : int
        The robot's index.
    time_s : float
        Time of the latest scan used.
    start_s : float
        Time of the earliest scan used.
    pose : Pose
        The robot's believed pose at ``time_s`` (world frame).
    n_scans : int
        Scans in the window.
    axis_offset_rad : float
        The building-axis offset applied.
    """

    points_m: NDArray[np.float64]
    robot: int
    time_s: float
    start_s: float
    pose: Pose
    n_scans: int
    axis_offset_rad: float = 0.0

    def __post_init__(self) -> None:
        points = np.array(self.points_m, dtype=np.float64, copy=True).reshape(-1, 2)
        points.flags.writeable = False
        object.__setattr__(self, "points_m", points)


def _window_start(scans: Sequence[Scan], params: LocalMapParams) -> int:
    times = np.array([scan.time_s for scan in scans])
    xy = np.array([(scan.pose.x_m, scan.pose.y_m) for scan in scans])
    heading = np.unwrap(np.array([scan.pose.heading_rad for scan in scans]))
    dt = np.diff(times)
    step = np.hypot(*np.diff(xy, axis=0).T)
    with np.errstate(divide="ignore", invalid="ignore"):
        moving = np.where(dt > 0.0, step / np.where(dt > 0.0, dt, 1.0), np.inf)
    moving_s = np.where(moving > params.still_speed_m_s, dt, 0.0)
    # motion time and turn from scan k to the latest scan
    motion_back = np.concatenate([np.cumsum(moving_s[::-1])[::-1], [0.0]])
    turned_back = np.abs(heading[-1] - heading)
    # a scan is kept if the full turn was not yet completed by the scans after it
    turned_after = np.concatenate([turned_back[1:], [0.0]])
    near = np.hypot(*(xy - xy[-1]).T) <= params.near_m + 1e-9
    keep = (
        ((motion_back <= params.motion_window_s + 1e-9) | near)
        & (turned_after < params.turn_rad - 1e-9)
        & (times[-1] - times <= params.max_window_s + 1e-9)
    )
    broken = np.flatnonzero(~keep)
    return int(broken[-1]) + 1 if broken.size else 0


def build_local_map(
    scans: Sequence[Scan],
    *,
    at_s: float | None = None,
    robot: int | None = None,
    axis_offset_rad: float = 0.0,
    params: LocalMapParams | None = None,
) -> LocalMap:
    """Accumulate one robot's usable readings into its local map at time ``at_s``.

    Parameters
    ----------
    scans : sequence of Scan
        The robot's scans (any order; several robots only with ``robot`` given).
        Poses are believed poses: odometry position, compass heading.
    at_s : float, optional
        Use the scans up to this time, seconds; default the latest.
    robot : int, optional
        Keep only this robot's scans. Required when ``scans`` mixes robots.
    axis_offset_rad : float
        Building-axis offset (counter-clockwise from the compass axes): the points are
        rotated by minus it, so the building's axes become the frame's axes.
    params : LocalMapParams, optional
        The window.

    Returns
    -------
    LocalMap
        Points relative to the robot's believed position at the latest scan used.

    Raises
    ------
    PerceptionError
        If no scan is left for the robot up to ``at_s``, or the scans mix robots and
        ``robot`` is not given.

    Examples
    --------
    A robot at (2, 3) turning on the spot at 45 deg/s for 12 s, one ray ahead, in a
    round room of radius 1 m: only the last full turn (8 s) is kept.

    >>> scans = [Scan(t / 25, Pose(2.0, 3.0, math.radians(45.0) * t / 25), [0.0], [1.0],
    ...               [True]) for t in range(300)]
    >>> local = build_local_map(scans)
    >>> local.n_scans, round(local.start_s, 2), local.time_s
    (201, 3.96, 11.96)
    >>> np.hypot(*local.points_m.T).round(6).max()
    np.float64(1.0)
    """
    params = params or LocalMapParams()
    if not math.isfinite(axis_offset_rad):
        msg = f"axis_offset_rad must be finite, got {axis_offset_rad!r}"
        raise PerceptionError(msg)
    chosen = [scan for scan in scans if robot is None or scan.robot == robot]
    if at_s is not None:
        chosen = [scan for scan in chosen if scan.time_s <= at_s + 1e-9]
    if not chosen:
        where = "" if at_s is None else f" up to t = {at_s} s"
        who = "" if robot is None else f" of robot {robot}"
        msg = f"no scans{who}{where}"
        raise PerceptionError(msg)
    robots = {scan.robot for scan in chosen}
    if len(robots) > 1:
        msg = f"scans of several robots {sorted(robots)}: pass robot=K"
        raise PerceptionError(msg)
    chosen.sort(key=lambda scan: scan.time_s)
    start = _window_start(chosen, params)
    window = chosen[start:]
    latest = window[-1].pose
    parts = [scan.endpoints() for scan in window]
    points = np.concatenate(parts) - np.array([latest.x_m, latest.y_m])
    if axis_offset_rad != 0.0:
        c, s = math.cos(-axis_offset_rad), math.sin(-axis_offset_rad)
        points = points @ np.array([[c, s], [-s, c]])
    return LocalMap(
        points_m=points,
        robot=window[-1].robot,
        time_s=window[-1].time_s,
        start_s=window[0].time_s,
        pose=latest,
        n_scans=len(window),
        axis_offset_rad=float(axis_offset_rad),
    )
