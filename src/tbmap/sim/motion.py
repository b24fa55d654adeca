"""The formation's nominal motion along a route: drive legs and pivots, sampled in time.

The route's cell centres are joined into straight legs. The formation drives each leg at
``speed_m_s`` and, where the direction changes, pivots in place about its centroid at
``turn_rate_deg_s`` (counter-clockwise when it turns back). The 360-degree scans of the
turn rule are inserted by the runner (:mod:`tbmap.sim.run`); this module knows nothing of
sensing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tbmap.sim.config import Scenario

__all__ = ["DRIVE", "PIVOT", "SCAN", "MotionPlan", "plan_motion"]

DRIVE, PIVOT, SCAN = 0, 1, 2
"""Codes of the team's mode: driving a leg, pivoting between legs, 360-degree scan."""


@dataclass(frozen=True, slots=True)
class MotionPlan:
    """The route as phases of motion time (scans not included).

    Attributes
    ----------
    kind : ndarray of int, shape (P,)
        ``DRIVE`` or ``PIVOT``.
    start_s, duration_s : ndarray, shape (P,)
        Motion time at which each phase starts, and how long it lasts.
    point_m : ndarray, shape (P, 2)
        The centroid where the phase starts, world frame.
    heading_rad : ndarray, shape (P,)
        Travel heading at the start of the phase.
    turn_rad : ndarray, shape (P,)
        Heading change of a pivot (0 for a drive).
    distance_m : ndarray, shape (P,)
        Distance driven before the phase starts.
    speed_m_s, turn_rate_rad_s : float
    """

    kind: NDArray[np.int64]
    start_s: NDArray[np.float64]
    duration_s: NDArray[np.float64]
    point_m: NDArray[np.float64]
    heading_rad: NDArray[np.float64]
    turn_rad: NDArray[np.float64]
    distance_m: NDArray[np.float64]
    speed_m_s: float
    turn_rate_rad_s: float

    @property
    def total_s(self) -> float:
        """Motion time of the whole route."""
        return float(self.start_s[-1] + self.duration_s[-1])

    def sample(
        self, times_s: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
        """Evaluate the plan at motion times (clamped to the route's end).

        Parameters
        ----------
        times_s : ndarray, shape (M,)

        Returns
        -------
        centroid_m : ndarray, shape (M, 2)
        heading_rad : ndarray, shape (M,)
            Travel heading, not wrapped.
        mode : ndarray of int, shape (M,)
        distance_m : ndarray, shape (M,)
            Distance driven so far.
        """
        t = np.clip(np.asarray(times_s, dtype=float), 0.0, self.total_s)
        ends = self.start_s + self.duration_s
        index = np.minimum(np.searchsorted(ends, t, side="right"), len(ends) - 1)
        local = np.clip(t - self.start_s[index], 0.0, self.duration_s[index])
        kind = self.kind[index]
        heading0 = self.heading_rad[index]
        drive = kind == DRIVE
        step = np.where(drive, self.speed_m_s * local, 0.0)
        centroid = self.point_m[index] + step[:, None] * np.column_stack(
            [np.cos(heading0), np.sin(heading0)]
        )
        turn = self.turn_rad[index]
        swept = np.where(
            drive, 0.0, np.sign(turn) * np.minimum(self.turn_rate_rad_s * local, np.abs(turn))
        )
        return centroid, heading0 + swept, kind, self.distance_m[index] + step


def plan_motion(scenario: Scenario) -> MotionPlan:
    """Return the formation's nominal motion along the scenario's route.

    Examples
    --------
    >>> from tbmap.sim.config import Scenario
    >>> from tbmap.sim.grid import GridMap
    >>> grid = GridMap.from_text("###\\n#..\\n#.#")
    >>> plan = plan_motion(Scenario("l", grid, route=[(2, 1), (1, 1), (1, 2)]))
    >>> plan.kind.tolist(), plan.duration_s.round(3).tolist()
    ([0, 1, 0], [10.0, 2.0, 10.0])
    """
    grid, robots = scenario.grid, scenario.robots
    centres = np.array([grid.cell_centre(r, c) for r, c in scenario.route])
    steps = np.diff(centres, axis=0)
    legs: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
    for index, step in enumerate(steps):
        if legs and np.allclose(_unit(legs[-1][1] - legs[-1][0]), _unit(step)):
            legs[-1] = (legs[-1][0], centres[index + 1])
        else:
            legs.append((centres[index], centres[index + 1]))
    rate = math.radians(robots.turn_rate_deg_s)
    kind, start, duration, point, heading, turn, distance = [], [], [], [], [], [], []
    t = s = 0.0
    current = None
    for a, b in legs:
        direction = math.atan2(b[1] - a[1], b[0] - a[0])
        if current is not None:
            delta = (direction - current + math.pi) % (2 * math.pi) - math.pi
            if abs(abs(delta) - math.pi) < 1e-9:
                delta = math.pi  # turning back: counter-clockwise
            kind.append(PIVOT)
            start.append(t)
            duration.append(abs(delta) / rate)
            point.append(a)
            heading.append(current)
            turn.append(delta)
            distance.append(s)
            t += abs(delta) / rate
            direction = current + delta  # keep the heading continuous
        length = float(np.hypot(*(b - a)))
        kind.append(DRIVE)
        start.append(t)
        duration.append(length / robots.speed_m_s)
        point.append(a)
        heading.append(direction)
        turn.append(0.0)
        distance.append(s)
        t += length / robots.speed_m_s
        s += length
        current = direction
    return MotionPlan(
        kind=np.array(kind, dtype=np.int64),
        start_s=np.array(start),
        duration_s=np.array(duration),
        point_m=np.array(point, dtype=float).reshape(-1, 2),
        heading_rad=np.array(heading),
        turn_rad=np.array(turn),
        distance_m=np.array(distance),
        speed_m_s=robots.speed_m_s,
        turn_rate_rad_s=rate,
    )


def _unit(vector: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(vector / np.hypot(*vector))
