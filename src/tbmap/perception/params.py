"""The thresholds of feature extraction, all in one frozen value with SPEC defaults."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from tbmap.errors import PerceptionError

__all__ = ["PerceptionParams"]


@dataclass(frozen=True, slots=True)
class PerceptionParams:
    """Every threshold of :func:`~tbmap.perception.extract`, with its default.

    Defaults marked *SPEC* are those of SPEC section 4; the others are this package's
    choices, measured on the synthetic local maps of :mod:`tbmap.perception.synthetic`
    (see the README's Perception section).

    Parameters
    ----------
    rho_step_m : float
        Hough accumulator resolution in distance, metres (0.05: about the noise at 1.3 m).
    theta_step_rad : float
        Hough accumulator resolution in angle, radians (1.5 degrees).
    max_points : int
        Local maps with more points are thinned to this many evenly spaced ones first:
        a 360-degree turn of the SAETTA array gives about 650 points, and beyond that
        density more points add time, not accuracy (800).
    hough_max_points : int
        At most this many points vote in the accumulator (an even stride over the local
        map); inliers are then taken from all points. Bounds the cost on dense maps (800).
    min_votes : int
        Smallest accumulator peak, in votes of all points (before the stride), that
        proposes a line (8).
    nms_rho_m, nms_theta_rad : float
        Non-maximum suppression: around each accepted peak, the accumulator is cleared
        within these distances (0.15 m, 8 degrees).
    max_lines : int
        At most this many Hough lines per local map (12).
    inlier_dist_m : float
        A point is an inlier of a line within this distance, metres (0.08: about 1.5
        standard deviations of the default sensor noise at 1.5 m, 3 at 1 m).
    gap_m : float
        *SPEC*: a line's inliers are split into segments where consecutive points along
        it are further apart than this (0.3 m).
    end_gap_m : float
        The points at either end of a segment are trimmed while the spacings of the
        next two points inwards average more than this, so that stray outliers near the
        line do not stretch the segment past its corner (0.1 m; one spacing, as first
        written, let a few outliers 0.05-0.2 m apart through: README, Perception).
    min_length_m : float
        *SPEC*: shorter segments are dropped (0.25 m).
    min_points : int
        *SPEC* ("too few points"): segments with fewer inliers are dropped (8).
    duplicate_dist_m : float
        A segment nearly parallel to a longer one with its midpoint this close to it is
        the longer one's stray inliers, and is absorbed (0.2 m; well below the 0.6 m
        ``min_width`` of two real opposite walls).
    leg_gap_m : float
        A segment that continues a corner's leg across a gap of at most this (a sector
        a teammate occludes, a dropout) is part of that leg, not a wall (1.1 m: a teammate
        0.4 m away hides about 0.75 m of a wall 0.95 m away; an opening is a 1.5 m cell).
    wall_foot_margin_m : float
        A wall is labelled only when the foot of the perpendicular from the robot lies
        on the segment or at most this beyond an end (0: on the segment). The pattern's
        own walls run beside the robot; a stub seen obliquely is the leg of a concave
        corner whose other leg a teammate hid, the end of the corridor wall the team
        came from, or the start of the next corridor's wall. Measured on the shipped
        scenarios, 2 robots, 6 seeds with noise (README, Perception; `tbmap sweep ...
        --param perception.wall_foot_margin_m=0,0.15,0.3`): 0 gives 0.933, 0.833, 0.928,
        0.878 oriented accuracy (paper 1-3, office loop), 0.15 m 0.931, 0.833, 0.928,
        0.876, 0.3 m 0.909, 0.823, 0.925, 0.867. Real logs' corridors have doors at the
        foot of the perpendicular: ``tbmap replay`` uses 0.3 m.
    max_axis_deviation_rad : float
        *SPEC*: segments more than this off the (building) axes are dropped (20 degrees).
    corner_angle_tol_rad : float
        *SPEC*: two segments form a corner only if their angle is within this of 90
        degrees (20 degrees).
    corner_dist_m : float
        *SPEC*: ... and each has an end-point this close to their lines' intersection
        (0.25 m).

    Examples
    --------
    >>> PerceptionParams().gap_m
    0.3
    >>> PerceptionParams(min_length_m=0.4).min_length_m
    0.4
    """

    rho_step_m: float = 0.05
    theta_step_rad: float = math.radians(1.5)
    max_points: int = 800
    hough_max_points: int = 800
    min_votes: int = 8
    nms_rho_m: float = 0.15
    nms_theta_rad: float = math.radians(8.0)
    max_lines: int = 12
    inlier_dist_m: float = 0.08
    gap_m: float = 0.3
    end_gap_m: float = 0.1
    min_length_m: float = 0.25
    min_points: int = 8
    duplicate_dist_m: float = 0.2
    leg_gap_m: float = 1.1
    wall_foot_margin_m: float = 0.0
    max_axis_deviation_rad: float = math.radians(20.0)
    corner_angle_tol_rad: float = math.radians(20.0)
    corner_dist_m: float = 0.25

    def __post_init__(self) -> None:
        for item in fields(self):
            value = getattr(self, item.name)
            if item.type == "int" or isinstance(value, bool):
                if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                    msg = f"PerceptionParams.{item.name} must be an integer >= 1, got {value!r}"
                    raise PerceptionError(msg)
                continue
            number = float(value)
            if not math.isfinite(number) or number < 0.0:
                msg = f"PerceptionParams.{item.name} must be finite and >= 0, got {value!r}"
                raise PerceptionError(msg)
            object.__setattr__(self, item.name, number)
        positive = ("rho_step_m", "theta_step_rad", "inlier_dist_m", "gap_m")
        for name in positive:
            if getattr(self, name) <= 0.0:
                msg = f"PerceptionParams.{name} must be > 0, got {getattr(self, name)!r}"
                raise PerceptionError(msg)
        for name in ("max_axis_deviation_rad", "corner_angle_tol_rad"):
            if getattr(self, name) >= math.pi / 4:
                msg = f"PerceptionParams.{name} must be < pi/4, got {getattr(self, name)!r}"
                raise PerceptionError(msg)
