"""The simulated world: office maps, scenarios, SAETTA-like robots and their team.

Implements SPEC sections 2 and 3. A :class:`Scenario` (from a TOML file,
:func:`load_scenario`) holds a :class:`GridMap` and a route; :func:`simulate` drives a
rigid formation along it and yields one :class:`Step` per 0.2 s cycle with every robot's
:class:`~tbmap.scan.Scan` readings; :func:`run_simulation` returns the whole run as a
:class:`SimulationRun`, which :func:`save_run` and :func:`load_run` write and read
(``.npz``).
"""

from __future__ import annotations

from tbmap.sim.config import (
    EvidenceConfig,
    FusionConfig,
    RobotsConfig,
    Scenario,
    SensorConfig,
    format_pattern_grid,
    load_scenario,
    parse_scenario,
)
from tbmap.sim.grid import PATTERN_NAMES, GridMap, OpenHallWarning, pattern_name
from tbmap.sim.raycast import cast_rays, cast_rays_loop
from tbmap.sim.run import (
    MODES,
    TRIGGERS,
    SimulationRun,
    Step,
    load_run,
    run_simulation,
    save_run,
    simulate,
)
from tbmap.sim.team import formation_offsets, mounting_offsets, noisy_ranges, occluded_rays

__all__ = [
    "MODES",
    "PATTERN_NAMES",
    "TRIGGERS",
    "EvidenceConfig",
    "FusionConfig",
    "GridMap",
    "OpenHallWarning",
    "RobotsConfig",
    "Scenario",
    "SensorConfig",
    "SimulationRun",
    "Step",
    "cast_rays",
    "cast_rays_loop",
    "format_pattern_grid",
    "formation_offsets",
    "load_run",
    "load_scenario",
    "mounting_offsets",
    "noisy_ranges",
    "occluded_rays",
    "parse_scenario",
    "pattern_name",
    "run_simulation",
    "save_run",
    "simulate",
]
