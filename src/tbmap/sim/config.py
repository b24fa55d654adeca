"""Scenario files (TOML) loaded into frozen configuration objects.

A scenario (SPEC section 2) holds ``name``, ``cell`` (metres), ``map`` (the grid as a
multi-line string), ``route`` (a list of ``[row, col]`` free cells, each a 4-neighbour of
the one before) and optional tables ``[robots]``, ``[sensor]``, ``[evidence]`` and
``[fusion]`` whose keys carry their units (``speed_m_s``, ``max_range_m``,
``compass_sigma_deg``). Every fault raises :class:`~tbmap.errors.ScenarioError` naming
the file, the key and what is wrong.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tbmap.errors import ScenarioError
from tbmap.sim.grid import SIDE_STEPS, GridMap

__all__ = [
    "EvidenceConfig",
    "FusionConfig",
    "RobotsConfig",
    "Scenario",
    "SensorConfig",
    "format_pattern_grid",
    "load_scenario",
    "parse_scenario",
]


class _FieldError(ScenarioError):
    """A bad value of one key; the loader re-raises it with the file's name."""

    def __init__(self, key: str, problem: str) -> None:
        super().__init__(f"{key}: {problem}")
        self.key = key
        self.problem = problem


def _number(
    obj: object,
    key: str,
    *,
    low: float,
    high: float = math.inf,
    open_low: bool = False,
    open_high: bool = False,
) -> float:
    value = getattr(obj, key)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _FieldError(key, f"must be a number, got {value!r}")
    value = float(value)
    too_low = value <= low if open_low else value < low
    too_high = value >= high if open_high else value > high
    if not math.isfinite(value) or too_low or too_high:
        left = "(" if open_low else "["
        right = ")" if open_high or math.isinf(high) else "]"
        raise _FieldError(key, f"must be in {left}{low:g}, {high:g}{right}, got {value!r}")
    object.__setattr__(obj, key, value)
    return value


def _choice(obj: object, key: str, choices: tuple[str, ...]) -> None:
    value = getattr(obj, key)
    if value not in choices:
        raise _FieldError(key, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")


@dataclass(frozen=True, slots=True)
class RobotsConfig:
    """The team and its motion (SPEC section 3); the ``[robots]`` table.

    Parameters
    ----------
    count : int
        Team size N (default 2).
    radius_m : float
        Robot disk radius (0.08 m).
    spacing_m : float
        Distance between neighbours in the formation (0.4 m).
    speed_m_s : float
        Driving speed (0.15 m/s).
    turn_rate_deg_s : float
        Turning rate in place (45 deg/s).
    cycle_s : float
        High-level decision cycle (0.2 s).
    sample_rate_hz : float
        Infrared sampling rate of the low-level board (25 Hz); ``cycle_s * sample_rate_hz``
        must be a whole number of samples per cycle.
    mounting_offsets_deg : tuple of float or None
        Sensor array axis of each robot from the direction of travel; ``None``: +90 and
        -90 for two robots, ``90 + 360 k / N`` for N, +90 for a team of one.
    clearance_m : float
        Room kept between a robot's disk and a corridor wall: the team goes line abreast
        while ``(N - 1) spacing + 2 radius + 2 clearance <= cell``, else in ranks (0.1 m).
    obstacle_ahead_m : float
        Turn rule: a reading on the direction of travel closer than this stops the team
        (1.25 m: the team turns as soon as the wall closing a dead-end, an L-turn or a
        T-junction's top is sensed, about 0.25 m into that cell, instead of 0.7 m in at
        0.8 m, which left it blind in the cell for 4 s. With noise the rule fires a
        cycle or two early; at 1.3 m that left an L-turn's far convex corner just out of
        range of the inner robot. Measured from 0.8 to 1.45 m in the README,
        Simulation).
    discontinuity_m : float
        Turn rule: a lateral reading growing by more than this from one cycle to the next
        (0.5 m).
    opening_advance_m : float
        After a lateral discontinuity the team drives this much further before it stops,
        so that it turns in the opening rather than at its edge (0.45 m; 0 stops at
        once, where a crossing's far corners are beyond range). Measured from 0 to
        0.75 m in the README, Simulation: 0.45 m is the best on the office loop and the
        crossing, and the figure is bumpy between.
    rearm_m : float
        Debounce: after a 360-degree turn the rule sleeps until the team has driven this
        far (1.0 m).
    odometry_drift_m_per_sqrt_m : float
        Odometry random walk: standard deviation of the position error per axis after
        driving 1 m (grows with the square root of the distance); 0 is exact (default).
    """

    count: int = 2
    radius_m: float = 0.08
    spacing_m: float = 0.4
    speed_m_s: float = 0.15
    turn_rate_deg_s: float = 45.0
    cycle_s: float = 0.2
    sample_rate_hz: float = 25.0
    mounting_offsets_deg: tuple[float, ...] | None = None
    clearance_m: float = 0.1
    obstacle_ahead_m: float = 1.25
    discontinuity_m: float = 0.5
    opening_advance_m: float = 0.45
    rearm_m: float = 1.0
    odometry_drift_m_per_sqrt_m: float = 0.0

    def __post_init__(self) -> None:
        if isinstance(self.count, bool) or not isinstance(self.count, int):
            raise _FieldError("count", f"must be an integer, got {self.count!r}")
        if not 1 <= self.count <= 64:
            raise _FieldError("count", f"must be in [1, 64], got {self.count}")
        _number(self, "radius_m", low=0.0, high=1.0, open_low=True)
        _number(self, "spacing_m", low=0.0, high=10.0, open_low=True)
        if self.spacing_m < 2 * self.radius_m:
            raise _FieldError(
                "spacing_m", f"must be at least twice radius_m ({2 * self.radius_m:g})"
            )
        _number(self, "speed_m_s", low=0.0, high=10.0, open_low=True)
        _number(self, "turn_rate_deg_s", low=0.0, high=3600.0, open_low=True)
        _number(self, "cycle_s", low=0.0, high=60.0, open_low=True)
        _number(self, "sample_rate_hz", low=0.0, high=10000.0, open_low=True)
        per_cycle = self.cycle_s * self.sample_rate_hz
        if abs(per_cycle - round(per_cycle)) > 1e-9 or round(per_cycle) < 1:
            raise _FieldError(
                "sample_rate_hz",
                f"cycle_s * sample_rate_hz must be a whole number >= 1, got {per_cycle:g}",
            )
        if self.mounting_offsets_deg is not None:
            offsets = self.mounting_offsets_deg
            if not isinstance(offsets, list | tuple) or len(offsets) != self.count:
                raise _FieldError(
                    "mounting_offsets_deg", f"must be a list of {self.count} numbers (count)"
                )
            for value in offsets:
                if isinstance(value, bool) or not isinstance(value, int | float):
                    raise _FieldError("mounting_offsets_deg", f"must hold numbers, got {value!r}")
                if not math.isfinite(value):
                    raise _FieldError("mounting_offsets_deg", f"must be finite, got {value!r}")
            object.__setattr__(self, "mounting_offsets_deg", tuple(float(v) for v in offsets))
        _number(self, "clearance_m", low=0.0, high=10.0)
        _number(self, "obstacle_ahead_m", low=0.0, high=100.0, open_low=True)
        _number(self, "discontinuity_m", low=0.0, high=100.0, open_low=True)
        _number(self, "opening_advance_m", low=0.0, high=100.0)
        _number(self, "rearm_m", low=0.0, high=1000.0)
        _number(self, "odometry_drift_m_per_sqrt_m", low=0.0, high=10.0)

    @property
    def samples_per_cycle(self) -> int:
        """Infrared samples per high-level cycle (5 by default)."""
        return round(self.cycle_s * self.sample_rate_hz)


@dataclass(frozen=True, slots=True)
class SensorConfig:
    """The infrared array and the compass (SPEC section 3); the ``[sensor]`` table.

    Parameters
    ----------
    ray_angles_deg : tuple of float
        Ray directions from the array's axis (-90, -45, 0, 45, 90).
    min_range_m, max_range_m : float
        Valid range (0.2 to 1.5 m); outside it the ray is "no return".
    noise_sigma_m : float
        Constant term a of the range noise sigma = a + b d^2 (0.01 m).
    noise_sigma_per_m : float
        Quadratic term b, in 1/m (0.02).
    outlier_probability : float
        Chance that a reading is replaced by a uniform range in the valid interval (0.02).
    compass_sigma_deg : float
        Compass heading noise (2 degrees).
    occlusion_margin_deg : float
        Added on each side of the sector a teammate's disk covers (10 degrees).
    """

    ray_angles_deg: tuple[float, ...] = (-90.0, -45.0, 0.0, 45.0, 90.0)
    min_range_m: float = 0.2
    max_range_m: float = 1.5
    noise_sigma_m: float = 0.01
    noise_sigma_per_m: float = 0.02
    outlier_probability: float = 0.02
    compass_sigma_deg: float = 2.0
    occlusion_margin_deg: float = 10.0

    def __post_init__(self) -> None:
        angles = self.ray_angles_deg
        if not isinstance(angles, list | tuple) or not angles:
            raise _FieldError("ray_angles_deg", "must be a non-empty list of numbers")
        for value in angles:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise _FieldError("ray_angles_deg", f"must hold numbers, got {value!r}")
            if not -360.0 <= value <= 360.0:
                raise _FieldError("ray_angles_deg", f"must be in [-360, 360], got {value!r}")
        object.__setattr__(self, "ray_angles_deg", tuple(float(v) for v in angles))
        _number(self, "min_range_m", low=0.0, high=100.0)
        _number(self, "max_range_m", low=0.0, high=100.0, open_low=True)
        if self.min_range_m >= self.max_range_m:
            raise _FieldError("min_range_m", f"must be below max_range_m ({self.max_range_m:g})")
        _number(self, "noise_sigma_m", low=0.0, high=10.0)
        _number(self, "noise_sigma_per_m", low=0.0, high=10.0)
        _number(self, "outlier_probability", low=0.0, high=1.0)
        _number(self, "compass_sigma_deg", low=0.0, high=180.0)
        _number(self, "occlusion_margin_deg", low=0.0, high=90.0)


@dataclass(frozen=True, slots=True)
class EvidenceConfig:
    """Parameters of the basic belief assignment (SPEC section 6); ``[evidence]``.

    Parameters
    ----------
    eta : float
        Mass of the compatible set A (0.6).
    zeta : float
        Mass of Omega when fixed (0.1).
    zeta_from_quality : bool
        Set zeta from the extraction's quality instead (False).
    zeta_min, zeta_max : float
        zeta = zeta_min + (zeta_max - zeta_min) * (1 - quality) (0.02 and 0.2, as
        :mod:`tbmap.evidence`).
    min_width_m : float
        Two opposite walls pair only when at least this far apart (0.6 m).
    """

    eta: float = 0.6
    zeta: float = 0.1
    zeta_from_quality: bool = False
    zeta_min: float = 0.02
    zeta_max: float = 0.2
    min_width_m: float = 0.6

    def __post_init__(self) -> None:
        _number(self, "eta", low=0.0, high=1.0)
        _number(self, "zeta", low=0.0, high=1.0)
        if not isinstance(self.zeta_from_quality, bool):
            raise _FieldError(
                "zeta_from_quality", f"must be true or false, got {self.zeta_from_quality!r}"
            )
        _number(self, "zeta_min", low=0.0, high=1.0)
        _number(self, "zeta_max", low=0.0, high=1.0)
        if self.eta + self.zeta > 1.0 + 1e-12:
            raise _FieldError("eta", f"eta + zeta must be at most 1, got {self.eta + self.zeta:g}")
        if self.zeta_min > self.zeta_max:
            raise _FieldError("zeta_min", f"must not exceed zeta_max ({self.zeta_max:g})")
        if self.eta + self.zeta_max > 1.0 + 1e-12:
            raise _FieldError(
                "zeta_max", f"eta + zeta_max must be at most 1, got {self.eta + self.zeta_max:g}"
            )
        _number(self, "min_width_m", low=0.0, high=100.0)


@dataclass(frozen=True, slots=True)
class FusionConfig:
    """How the team combines its assignments (SPEC section 8); ``[fusion]``.

    Parameters
    ----------
    strategy : str
        ``"broadcast"`` (default), ``"flooding"`` or ``"consensus"``.
    graph : str
        Communication graph: ``"complete"`` (default) or ``"disk"``.
    range_m : float or None
        Radio range of the ``"disk"`` graph (required there), metres.
    loss : float
        Per-message loss probability (0).
    latency_s : float
        Delivery latency of a message (0).
    rounds : int or None
        Round limit of flooding and consensus (None: the algorithm's own).
    """

    strategy: str = "broadcast"
    graph: str = "complete"
    range_m: float | None = None
    loss: float = 0.0
    latency_s: float = 0.0
    rounds: int | None = None

    def __post_init__(self) -> None:
        _choice(self, "strategy", ("broadcast", "flooding", "consensus"))
        _choice(self, "graph", ("complete", "disk"))
        if self.range_m is not None:
            _number(self, "range_m", low=0.0, high=1e6, open_low=True)
        elif self.graph == "disk":
            raise _FieldError("range_m", "is required when graph is 'disk'")
        _number(self, "loss", low=0.0, high=1.0, open_high=True)
        _number(self, "latency_s", low=0.0, high=1e6)
        if self.rounds is not None and (
            isinstance(self.rounds, bool) or not isinstance(self.rounds, int) or self.rounds < 1
        ):
            raise _FieldError("rounds", f"must be a positive integer, got {self.rounds!r}")


@dataclass(frozen=True, slots=True)
class Scenario:
    """A loaded scenario: the map, the route and every table's configuration.

    Parameters
    ----------
    name : str
        Short name of the scenario.
    grid : GridMap
        The map (its ``cell_m`` is the file's ``cell``).
    route : tuple of (int, int)
        Free cells, each a 4-neighbour of the one before, that the formation drives.
    robots, sensor, evidence, fusion
        The tables, defaults filled in.
    source : str
        Where it was read from (a path, or ``"<string>"``).
    """

    name: str
    grid: GridMap
    route: tuple[tuple[int, int], ...]
    robots: RobotsConfig = field(default_factory=RobotsConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    evidence: EvidenceConfig = field(default_factory=EvidenceConfig)
    fusion: FusionConfig = field(default_factory=FusionConfig)
    source: str = "<string>"

    def __post_init__(self) -> None:
        route = tuple((int(r), int(c)) for r, c in self.route)
        object.__setattr__(self, "route", route)
        _check_route(self.grid, route)
        _check_formation(self.robots, self.grid.cell_m)

    def with_robots(self, count: int) -> Scenario:
        """Return this scenario with a team of ``count`` robots (default mountings)."""
        robots = dataclasses.replace(self.robots, count=count, mounting_offsets_deg=None)
        return dataclasses.replace(self, robots=robots)

    def to_toml(self) -> str:
        """Return the scenario as TOML text that :func:`parse_scenario` reads back equal.

        Tables list only the values that differ from the defaults.

        Examples
        --------
        >>> s = parse_scenario('name = "c"\\nmap = "#...#"\\nroute = [[0, 1], [0, 2]]')
        >>> parse_scenario(s.to_toml()) == s
        True
        >>> print(s.with_robots(3).to_toml().splitlines()[-2:])
        ['[robots]', 'count = 3']
        """
        lines = [
            f"name = {_toml_value(self.name)}",
            f"cell = {_toml_value(self.grid.cell_m)}",
            'map = """',
            *self.grid.rows,
            '"""',
            "route = [" + ", ".join(f"[{r}, {c}]" for r, c in self.route) + "]",
        ]
        for table in _TABLES:
            config = getattr(self, table)
            default = type(config)()
            changed = [
                f.name
                for f in dataclasses.fields(config)
                if getattr(config, f.name) != getattr(default, f.name)
                and getattr(config, f.name) is not None
            ]
            if changed:
                lines.append("")
                lines.append(f"[{table}]")
                lines.extend(f"{key} = {_toml_value(getattr(config, key))}" for key in changed)
        return "\n".join(lines) + "\n"

    @property
    def route_patterns(self) -> tuple[str | None, ...]:
        """Ground-truth pattern of every route cell, in order."""
        return tuple(self.grid.pattern(r, c) for r, c in self.route)


def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    msg = f"cannot write {value!r} as TOML"  # pragma: no cover - configs hold no others
    raise TypeError(msg)


def _check_formation(robots: RobotsConfig, cell_m: float) -> None:
    from tbmap.sim.team import formation_offsets  # team imports this module

    offsets = formation_offsets(robots, cell_m=cell_m)
    reach = float(np.hypot(offsets[:, 0], offsets[:, 1]).max()) + robots.radius_m
    if reach > cell_m / 2:
        raise _FieldError(
            "robots.count",
            f"a formation of {robots.count} robots {robots.spacing_m:g} m apart reaches "
            f"{reach:.2f} m from its centroid, more than half a cell ({cell_m / 2:g} m): "
            "it cannot pivot inside a corridor",
        )


def _check_route(grid: GridMap, route: tuple[tuple[int, int], ...]) -> None:
    if len(route) < 2:
        raise _FieldError("route", f"must hold at least 2 cells, got {len(route)}")
    steps = set(SIDE_STEPS.values())
    for index, (row, col) in enumerate(route):
        if not grid.is_free(row, col):
            where = (
                "outside the map"
                if not (0 <= row < grid.shape[0] and 0 <= col < grid.shape[1])
                else "a solid cell"
            )
            raise _FieldError(f"route[{index}]", f"[{row}, {col}] is {where}")
        if index and (row - route[index - 1][0], col - route[index - 1][1]) not in steps:
            prev = route[index - 1]
            raise _FieldError(
                f"route[{index}]",
                f"[{row}, {col}] is not a 4-neighbour of [{prev[0]}, {prev[1]}]",
            )


_TOP_KEYS = ("name", "cell", "map", "route", "robots", "sensor", "evidence", "fusion")
_TABLES: dict[str, type[Any]] = {
    "robots": RobotsConfig,
    "sensor": SensorConfig,
    "evidence": EvidenceConfig,
    "fusion": FusionConfig,
}


def _build_table(name: str, cls: type[Any], table: object) -> Any:
    if not isinstance(table, Mapping):
        raise _FieldError(name, f"must be a table, got {table!r}")
    known = [f.name for f in dataclasses.fields(cls)]
    for key in table:
        if key not in known:
            raise _FieldError(f"{name}.{key}", f"unknown key; known: {', '.join(known)}")
    try:
        return cls(**table)
    except _FieldError as exc:
        raise _FieldError(f"{name}.{exc.key}", exc.problem) from exc


def _parse_route(value: object) -> tuple[tuple[int, int], ...]:
    if not isinstance(value, list):
        raise _FieldError("route", f"must be a list of [row, col] pairs, got {value!r}")
    cells = []
    for index, item in enumerate(value):
        if (
            not isinstance(item, list)
            or len(item) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in item)
        ):
            raise _FieldError(
                f"route[{index}]", f"must be a [row, col] pair of integers, got {item!r}"
            )
        cells.append((item[0], item[1]))
    return tuple(cells)


def parse_scenario(text: str, *, source: str = "<string>") -> Scenario:
    """Parse a scenario from TOML text.

    Parameters
    ----------
    text : str
        The TOML document.
    source : str
        Name used in error messages (the file's path).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        On bad TOML, unknown keys, a ragged or malformed map, a bad route or a value out
        of range; the message names ``source``, the key and the fault.

    Warns
    -----
    OpenHallWarning
        When the map holds a 2x2 block of free cells.

    Examples
    --------
    >>> scenario = parse_scenario('''
    ... name = "tiny"
    ... cell = 1.5
    ... map = \"\"\"
    ... #####
    ... #...#
    ... #####
    ... \"\"\"
    ... route = [[1, 1], [1, 2], [1, 3]]
    ... [robots]
    ... speed_m_s = 0.2
    ... ''')
    >>> scenario.name, scenario.robots.speed_m_s, scenario.route_patterns
    ('tiny', 0.2, ('D:E', 'O:EW', 'D:W'))
    >>> parse_scenario('name = "x"\\nspeed = 1', source="x.toml")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tbmap.errors.ScenarioError: x.toml: speed: unknown key; known: name, cell, map, ...
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = f"{source}: not valid TOML: {exc}"
        raise ScenarioError(msg) from exc
    try:
        for key in data:
            if key not in _TOP_KEYS:
                raise _FieldError(key, f"unknown key; known: {', '.join(_TOP_KEYS)}")
        for key in ("name", "map", "route"):
            if key not in data:
                raise _FieldError(key, "is missing")
        name = data["name"]
        if not isinstance(name, str) or not name.strip():
            raise _FieldError("name", f"must be a non-empty string, got {name!r}")
        cell = data.get("cell", 1.5)
        if isinstance(cell, bool) or not isinstance(cell, int | float):
            raise _FieldError("cell", f"must be a number of metres, got {cell!r}")
        if not (math.isfinite(cell) and 0.1 <= cell <= 100.0):
            raise _FieldError("cell", f"must be in [0.1, 100] metres, got {cell!r}")
        map_text = data["map"]
        if not isinstance(map_text, str):
            raise _FieldError("map", "must be a (multi-line) string")
        try:
            grid = GridMap.from_text(map_text, cell_m=float(cell))
        except ScenarioError as exc:
            raise _FieldError("map", str(exc)) from exc
        route = _parse_route(data["route"])
        tables = {key: _build_table(key, cls, data.get(key, {})) for key, cls in _TABLES.items()}
        scenario = Scenario(
            name=name,
            grid=grid,
            route=route,
            source=source,
            **tables,
        )
    except _FieldError as exc:
        msg = f"{source}: {exc.key}: {exc.problem}"
        raise ScenarioError(msg) from exc
    except TypeError as exc:  # pragma: no cover - a table's value of an unexpected type
        msg = f"{source}: {exc}"
        raise ScenarioError(msg) from exc
    grid.warn_open_halls(source=source)
    return scenario


def load_scenario(path: str | Path) -> Scenario:
    """Load a scenario file (TOML).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        See :func:`parse_scenario`; also when the file cannot be read.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        msg = f"{path}: cannot read the scenario: {exc.strerror or exc}"
        raise ScenarioError(msg) from exc
    except UnicodeDecodeError as exc:
        msg = f"{path}: not UTF-8 text: {exc}"
        raise ScenarioError(msg) from exc
    return parse_scenario(text, source=str(path))


def format_pattern_grid(scenario: Scenario) -> str:
    """Return the map as text with each free cell's pattern type letter (route cells marked).

    Examples
    --------
    >>> from tbmap.sim.grid import GridMap
    >>> print(format_pattern_grid(Scenario("s", GridMap.from_text("####\\n#..#\\n####"),
    ...                                    [(1, 1), (1, 2)])))
    ####
    #dd#
    ####
    """
    grid = scenario.grid
    on_route = set(scenario.route)
    lines = []
    for row in range(grid.shape[0]):
        chars = []
        for col in range(grid.shape[1]):
            if not grid.is_free(row, col):
                chars.append("#")
                continue
            name = grid.pattern(row, col)
            letter = name[0] if name else "?"
            chars.append(letter.lower() if (row, col) in on_route else letter)
        lines.append("".join(chars))
    return "\n".join(lines)
