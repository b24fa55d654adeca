"""Monte-Carlo sweeps: a grid of scenarios x team sizes x parameter values x seeds.

Every cell of the grid is one :func:`~tbmap.experiments.run_scenario` call. Cells run in
parallel worker processes (or on a Dask distributed cluster); the results are sorted by
their place in the grid, so ``results.csv`` does not depend on how many workers ran it.

Parameters are swept with ``TABLE.KEY=v1,v2,...`` specifications (:func:`parse_parameter`)
that override one field of a scenario's ``[robots]``, ``[sensor]``, ``[evidence]`` or
``[fusion]`` table; the table's dataclass validates the value. One more key is derived:
``sensor.noise=k`` multiplies every noise term of the sensor model (``noise_sigma_m``,
``noise_sigma_per_m``, ``outlier_probability`` and ``compass_sigma_deg``) by ``k``, so
``1`` is the scenario's own sensor and ``0`` a noise-free one.

Confidence intervals are Student t-intervals of the mean over seeds (:func:`mean_interval`).
"""

from __future__ import annotations

import csv
import dataclasses
import importlib
import itertools
import json
import math
import multiprocessing
import os
import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tbmap.errors import PerceptionError, ScenarioError, SweepError
from tbmap.experiments.runner import Decision, RunResult, run_scenario
from tbmap.perception import LocalMapParams, PerceptionParams
from tbmap.sim import EvidenceConfig, FusionConfig, RobotsConfig, Scenario, SensorConfig

__all__ = [
    "METRICS",
    "NOISE_TERMS",
    "CellSummary",
    "Interval",
    "SweepParameter",
    "SweepResult",
    "SweepTask",
    "Worker",
    "apply_settings",
    "default_jobs",
    "difference_interval",
    "expand_grid",
    "format_gains",
    "format_summary",
    "mean_interval",
    "parse_parameter",
    "run_sweep",
    "run_task",
    "summarise",
    "t_quantile",
    "write_sweep",
]

_CONFIGS: dict[str, type[Any]] = {
    "robots": RobotsConfig,
    "sensor": SensorConfig,
    "evidence": EvidenceConfig,
    "fusion": FusionConfig,
}
_RUN_CONFIGS: dict[str, type[Any]] = {
    "perception": PerceptionParams,
    "local_map": LocalMapParams,
}
"""Tables that are not a scenario's but the runner's: perception thresholds, local map."""
TABLES = (*_CONFIGS, *_RUN_CONFIGS)
NOISE_TERMS = ("noise_sigma_m", "noise_sigma_per_m", "outlier_probability", "compass_sigma_deg")
"""The :class:`~tbmap.sim.SensorConfig` fields that ``sensor.noise=k`` multiplies by k."""

METRICS = ("accuracy_type", "accuracy_oriented", "accuracy_two_step", "mean_conflict")
"""Summary fields given a mean and a 95% interval per grid cell."""

_METRIC_TITLES = {
    "accuracy_type": "type (step 1)",
    "accuracy_oriented": "oriented, joint",
    "accuracy_two_step": "oriented, two-step",
    "mean_conflict": "mean conflict",
}
_KEY_COLUMNS = ("scenario", "robots", "seed")
_TIMING_KEYS = ("simulate", "perceive", "fuse", "total", "cpu")

Progress = Callable[[int, int], None]


# --- parameters ----------------------------------------------------------------------


def _parse_value(text: str) -> Any:
    """Read one swept value: ``true``/``false``, ``none``, an integer, a number or text."""
    lowered = text.lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    if lowered == "none":
        return None
    if re.fullmatch(r"[+-]?\d+", text):
        return int(text)
    try:
        return float(text)
    except ValueError:
        return text


@dataclass(frozen=True, slots=True)
class SweepParameter:
    """One swept field: ``table.key`` and the values it takes.

    Parameters
    ----------
    table : str
        ``"robots"``, ``"sensor"``, ``"evidence"`` or ``"fusion"`` (a scenario's tables),
        or ``"perception"`` or ``"local_map"`` (the runner's
        :class:`~tbmap.perception.PerceptionParams` and
        :class:`~tbmap.perception.LocalMapParams`).
    key : str
        A field of that table's dataclass, or ``"noise"`` in ``sensor`` (the multiplier
        of :data:`NOISE_TERMS`).
    texts : tuple of str
        The values as written; they name the value in ``results.csv``.
    """

    table: str
    key: str
    texts: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "texts", tuple(self.texts))
        if self.table not in TABLES:
            msg = f"{self.name}: unknown table {self.table!r}; known: {', '.join(TABLES)}"
            raise SweepError(msg)
        config = _config_class(self.table)
        known = [f.name for f in dataclasses.fields(config)]
        if self.table == "sensor":
            known.append("noise")
        if self.key not in known:
            msg = f"{self.name}: unknown key {self.key!r}; known: {', '.join(known)}"
            raise SweepError(msg)
        if self.name == "robots.count":
            msg = "robots.count: sweep team sizes with --robots, not --param"
            raise SweepError(msg)
        if self.name in ("robots.mounting_offsets_deg", "sensor.ray_angles_deg"):
            msg = f"{self.name}: a list-valued key cannot be swept"
            raise SweepError(msg)
        if not self.texts or any(not t for t in self.texts):
            msg = f"{self.name}: needs a comma-separated list of values, got {self.texts!r}"
            raise SweepError(msg)
        if len(set(self.texts)) != len(self.texts):
            msg = f"{self.name}: a value is repeated in {','.join(self.texts)}"
            raise SweepError(msg)
        if self.key == "noise":
            for text in self.texts:
                value = _parse_value(text)
                if isinstance(value, bool) or not isinstance(value, int | float):
                    msg = f"sensor.noise={text}: the noise multiplier must be a number"
                    raise SweepError(msg)
                if not (math.isfinite(value) and value >= 0.0):
                    msg = f"sensor.noise={text}: the noise multiplier must be >= 0"
                    raise SweepError(msg)

    @property
    def name(self) -> str:
        """``table.key``, the column of ``results.csv``."""
        return f"{self.table}.{self.key}"

    @property
    def values(self) -> tuple[Any, ...]:
        """The parsed values (bool, None, int, float or str)."""
        return tuple(_parse_value(t) for t in self.texts)


def _config_class(table: str) -> type[Any]:
    return _CONFIGS[table] if table in _CONFIGS else _RUN_CONFIGS[table]


def _run_params(
    settings: Sequence[tuple[str, Any]],
) -> tuple[PerceptionParams | None, LocalMapParams | None]:
    """Build the runner's perception and local-map thresholds from ``settings``."""
    built: dict[str, Any] = {}
    for table, config in _RUN_CONFIGS.items():
        changes = {n.partition(".")[2]: v for n, v in settings if n.partition(".")[0] == table}
        if not changes:
            built[table] = None
            continue
        try:
            built[table] = config(**changes)
        except (PerceptionError, TypeError) as exc:
            shown = ", ".join(f"{table}.{k}={v!r}" for k, v in changes.items())
            msg = f"--param {shown}: {exc}"
            raise SweepError(msg) from exc
    return built["perception"], built["local_map"]


def parse_parameter(text: str) -> SweepParameter:
    """Parse a ``TABLE.KEY=v1,v2,...`` specification.

    Parameters
    ----------
    text : str
        For example ``"evidence.zeta=0,0.05,0.1"`` or ``"sensor.noise=0,1,2"``.

    Returns
    -------
    SweepParameter

    Raises
    ------
    SweepError
        On a malformed specification, an unknown table or key, or no values.

    Examples
    --------
    >>> p = parse_parameter("evidence.zeta=0,0.05,0.1")
    >>> p.name, p.texts, p.values
    ('evidence.zeta', ('0', '0.05', '0.1'), (0, 0.05, 0.1))
    >>> parse_parameter("fusion.strategy=broadcast,consensus").values
    ('broadcast', 'consensus')
    >>> parse_parameter("evidence.theta=1")
    Traceback (most recent call last):
    ...
    tbmap.errors.SweepError: evidence.theta: unknown key 'theta'; known: eta, zeta, zeta_from_quality, zeta_min, zeta_max, min_width_m
    """  # noqa: E501
    name, sep, values = text.partition("=")
    table, dot, key = name.strip().partition(".")
    if not sep or not dot or not table or not key:
        msg = f"--param {text!r}: expected TABLE.KEY=v1,v2,... (e.g. evidence.zeta=0,0.1)"
        raise SweepError(msg)
    texts = tuple(v.strip() for v in values.split(","))
    return SweepParameter(table=table, key=key.strip(), texts=texts)


def apply_settings(scenario: Scenario, settings: Iterable[tuple[str, Any]]) -> Scenario:
    """Return ``scenario`` with every ``(table.key, value)`` of ``settings`` applied.

    ``sensor.noise`` multiplies :data:`NOISE_TERMS` of the scenario's sensor. Each table's
    dataclass checks the new value, and the scenario re-checks its formation.

    Raises
    ------
    ScenarioError
        When a value is refused: the message names the setting and the fault.

    Examples
    --------
    >>> from tbmap.sim import parse_scenario
    >>> s = parse_scenario('name = "c"\\nmap = "#...#"\\nroute = [[0, 1], [0, 2]]')
    >>> quiet = apply_settings(s, [("sensor.noise", 0.5), ("evidence.zeta", 0.2)])
    >>> quiet.sensor.noise_sigma_m, quiet.sensor.compass_sigma_deg, quiet.evidence.zeta
    (0.005, 1.0, 0.2)
    >>> apply_settings(s, [("evidence.zeta", 2)])
    Traceback (most recent call last):
    ...
    tbmap.errors.ScenarioError: evidence.zeta=2: zeta: must be in [0, 1], got 2.0
    """
    for name, value in settings:
        table, _, key = name.partition(".")
        if table not in _CONFIGS:
            msg = f"{name}={value!r}: {table!r} is not a table of the scenario"
            raise ScenarioError(msg)
        config = getattr(scenario, table)
        try:
            if name == "sensor.noise":
                changes = {term: getattr(config, term) * value for term in NOISE_TERMS}
            else:
                changes = {key: value}
            scenario = dataclasses.replace(
                scenario, **{table: dataclasses.replace(config, **changes)}
            )
        except ScenarioError as exc:
            msg = f"{name}={value!r}: {exc}"
            raise ScenarioError(msg) from exc
        except TypeError as exc:  # a value of a type the dataclass cannot compare
            msg = f"{name}={value!r}: {exc}"
            raise ScenarioError(msg) from exc
    return scenario


# --- the grid ------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class SweepTask:
    """One cell of the grid: a scenario (settings and team size applied) and a seed.

    Attributes
    ----------
    index : int
        Place in the grid; results are sorted by it.
    scenario : Scenario
        Ready to run.
    robots : int
        Team size.
    seed : int
    settings : tuple of (str, str)
        ``(table.key, value as written)`` of every swept parameter.
    noise : bool
    strategy : str or None
    period_s : float
    scenario_index : int
        Which of the sweep's scenarios (two files may share a name).
    perception, local_map : optional
        The runner's thresholds when ``perception.*`` or ``local_map.*`` is swept.
    """

    index: int
    scenario: Scenario
    robots: int
    seed: int
    settings: tuple[tuple[str, str], ...]
    noise: bool = True
    strategy: str | None = None
    period_s: float = 1.0
    scenario_index: int = 0
    perception: PerceptionParams | None = None
    local_map: LocalMapParams | None = None

    def run(
        self,
        *,
        decision: Decision = "both",
        progress: Progress | None = None,
    ) -> RunResult:
        """Run this cell: :func:`~tbmap.experiments.run_scenario` with its settings."""
        return run_scenario(
            self.scenario,
            robots=self.robots,
            seed=self.seed,
            noise=self.noise,
            strategy=self.strategy,
            period_s=self.period_s,
            perception=self.perception,
            local_map=self.local_map,
            decision=decision,
            progress=progress,
        )

    @property
    def cell(self) -> tuple[Any, ...]:
        """The grid cell without the seed: seeds of one cell are pooled in summaries."""
        return (self.scenario_index, self.robots, self.settings)


def expand_grid(
    scenarios: Sequence[Scenario],
    *,
    robots: Sequence[int] | None = None,
    seeds: int = 20,
    parameters: Sequence[SweepParameter] = (),
    noise: bool = True,
    strategy: str | None = None,
    period_s: float = 1.0,
) -> list[SweepTask]:
    """Return the Cartesian grid scenarios x team sizes x parameter values x seeds.

    Every scenario, team size and setting is checked here, before anything runs.

    Parameters
    ----------
    scenarios : sequence of Scenario
    robots : sequence of int, optional
        Team sizes (default: each scenario's own).
    seeds : int
        Seeds ``0 .. seeds - 1`` of every cell.
    parameters : sequence of SweepParameter
        Swept fields; their values combine in a Cartesian product, the last varying fastest.
    noise, strategy, period_s
        Passed to :func:`~tbmap.experiments.run_scenario`.

    Returns
    -------
    list of SweepTask
        Ordered by scenario, team size, parameter values, seed.

    Raises
    ------
    SweepError
        On no scenario, a bad team size, seed count, period, strategy or a repeated
        parameter.
    ScenarioError
        When a setting or a team size does not fit a scenario.

    Examples
    --------
    >>> from tbmap.sim import parse_scenario
    >>> s = parse_scenario('name = "c"\\nmap = "#....#"\\nroute = [[0, 1], [0, 2]]')
    >>> grid = expand_grid([s], robots=[1, 2], seeds=2,
    ...                    parameters=[parse_parameter("evidence.zeta=0,0.1")])
    >>> len(grid), [(t.robots, t.settings[0][1], t.seed) for t in grid[:3]]
    (8, [(1, '0', 0), (1, '0', 1), (1, '0.1', 0)])
    >>> grid[2].scenario.evidence.zeta
    0.1
    """
    if not scenarios:
        raise SweepError("a sweep needs at least one scenario")
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        msg = f"seeds must be a positive integer, got {seeds!r}"
        raise SweepError(msg)
    if robots is not None:
        if not robots or any(isinstance(n, bool) or not isinstance(n, int) for n in robots):
            msg = f"robots must be a non-empty list of team sizes, got {robots!r}"
            raise SweepError(msg)
        if any(n < 1 for n in robots) or len(set(robots)) != len(robots):
            msg = f"team sizes must be positive and distinct, got {list(robots)}"
            raise SweepError(msg)
    if not (isinstance(period_s, int | float) and math.isfinite(period_s) and period_s > 0):
        msg = f"period_s must be a positive number of seconds, got {period_s!r}"
        raise SweepError(msg)
    if strategy is not None:
        try:
            FusionConfig(strategy=strategy)
        except ScenarioError as exc:
            msg = f"strategy: {exc}"
            raise SweepError(msg) from exc
    names = [p.name for p in parameters]
    if len(set(names)) != len(names):
        msg = f"a parameter is swept twice: {', '.join(names)}"
        raise SweepError(msg)
    if "sensor.noise" in names and any(f"sensor.{term}" in names for term in NOISE_TERMS):
        msg = "sensor.noise multiplies the sensor's noise terms: sweep it or them, not both"
        raise SweepError(msg)
    combos = list(itertools.product(*(zip(p.texts, p.values, strict=True) for p in parameters)))
    tasks: list[SweepTask] = []
    for s_index, base in enumerate(scenarios):
        teams = list(robots) if robots is not None else [base.robots.count]
        for team in teams:
            try:
                sized = base.with_robots(team) if team != base.robots.count else base
            except ScenarioError as exc:
                msg = f"{base.source}: --robots {team}: {exc}"
                raise ScenarioError(msg) from exc
            for combo in combos:
                values = [(name, value) for name, (_, value) in zip(names, combo, strict=True)]
                on_scenario = [(n, v) for n, v in values if n.partition(".")[0] in _CONFIGS]
                perception, local_map = _run_params(values)
                try:
                    scenario = apply_settings(sized, on_scenario)
                except ScenarioError as exc:
                    msg = f"{base.source}: --param {exc}"
                    raise ScenarioError(msg) from exc
                settings = tuple((name, text) for name, (text, _) in zip(names, combo, strict=True))
                for seed in range(seeds):
                    tasks.append(
                        SweepTask(
                            index=len(tasks),
                            scenario=scenario,
                            robots=team,
                            seed=seed,
                            settings=settings,
                            noise=noise,
                            strategy=strategy,
                            period_s=period_s,
                            scenario_index=s_index,
                            perception=perception,
                            local_map=local_map,
                        )
                    )
    return tasks


# --- running -------------------------------------------------------------------------


def _scalar(value: Any) -> bool:
    return value is None or isinstance(value, bool | int | float | str)


def run_task(task: SweepTask) -> tuple[int, dict[str, Any], dict[str, float]]:
    """Run one grid cell; return its index, its ``results.csv`` row and its wall times.

    The row holds the grid's keys (scenario, robots, seed, every swept parameter) and the
    scalar fields of the run's summary; wall times (seconds per phase, and ``cpu``: the
    run's processor time) are kept apart so that rows do not depend on the machine.
    """
    cpu_started = time.process_time()
    result = task.run()
    summary = result.summary()
    row: dict[str, Any] = {
        "scenario": task.scenario.name,
        "robots": task.robots,
        "seed": task.seed,
    }
    row.update(dict(task.settings))
    for key, value in summary.items():
        if key not in row and key != "elapsed_s" and _scalar(value):
            row[key] = value
    elapsed = dict(result.elapsed_s)
    elapsed["cpu"] = time.process_time() - cpu_started
    return task.index, row, elapsed


@dataclass(frozen=True, slots=True)
class SweepResult:
    """The rows of a finished sweep, in grid order, and how long it took.

    Attributes
    ----------
    tasks : tuple of SweepTask
    rows : tuple of dict
        One per task, same order: the ``results.csv`` rows.
    elapsed_s : tuple of dict
        Each run's wall time per phase (``simulate``, ``perceive``, ``fuse``, ``total``)
        and its processor time (``cpu``), seconds.
    parameters : tuple of str
        Names of the swept parameters (``table.key``).
    wall_s : float
        Wall time of the whole sweep.
    jobs : int
        Worker processes used (0 with a cluster).
    cluster : str or None
        The Dask scheduler's address, if one ran the sweep.
    """

    tasks: tuple[SweepTask, ...]
    rows: tuple[dict[str, Any], ...]
    elapsed_s: tuple[dict[str, float], ...]
    parameters: tuple[str, ...]
    wall_s: float
    jobs: int
    cluster: str | None = None


def default_jobs() -> int:
    """Return the number of cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _expected_cost(task: SweepTask) -> float:
    """A run's length in robot-cells of route: a rough measure of its cost."""
    return float(len(task.scenario.route) * task.robots)


Worker = Callable[[SweepTask], tuple[int, dict[str, Any], dict[str, float]]]
"""What runs one grid cell: :func:`run_task`, or another module-level function (it must
pickle) returning ``(task.index, row, wall times)``."""


def _run_local(
    tasks: Sequence[SweepTask], jobs: int, report: Callable[[Any], None], worker: Worker
) -> None:
    if jobs == 1:
        for task in tasks:
            report(worker(task))
        return
    # spawn: workers start clean (no inherited threads or state), on every platform
    context = multiprocessing.get_context("spawn")
    # longest runs first, so that no worker is left with a long one at the end
    order = sorted(tasks, key=_expected_cost, reverse=True)
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        pending: set[Future[Any]] = {pool.submit(worker, task) for task in order}
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    report(future.result())
        except BaseException:
            for future in pending:
                future.cancel()
            raise


def _run_cluster(
    tasks: Sequence[SweepTask],
    address: str,
    timeout_s: float,
    report: Callable[[Any], None],
    worker: Worker,
) -> None:
    try:
        distributed = importlib.import_module("dask.distributed")
    except ImportError as exc:
        msg = "--cluster needs Dask: pip install 'tbmap[cluster]'"
        raise SweepError(msg) from exc
    try:
        # checked first: a Client that fails on a malformed address hangs at exit
        distributed.comm.get_address_host_port(address)
    except ValueError as exc:
        msg = f"--cluster {address!r}: not a scheduler address (tcp://HOST:PORT): {exc}"
        raise SweepError(msg) from exc
    try:
        client = distributed.Client(address, timeout=f"{timeout_s}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        msg = f"cannot reach the Dask scheduler at {address}: {exc}"
        raise SweepError(msg) from exc
    try:
        with client.as_current():
            order = sorted(tasks, key=_expected_cost, reverse=True)
            futures = client.map(worker, order, pure=False)
            for future in distributed.as_completed(futures):
                report(future.result())
    finally:
        client.close()


def run_sweep(
    tasks: Sequence[SweepTask],
    *,
    jobs: int | None = None,
    cluster: str | None = None,
    timeout_s: float = 30.0,
    progress: Progress | None = None,
    worker: Worker = run_task,
) -> SweepResult:
    """Run every task, in parallel processes or on a Dask cluster.

    Parameters
    ----------
    tasks : sequence of SweepTask
        From :func:`expand_grid`.
    jobs : int, optional
        Worker processes (default: every core this process may use); ``1`` runs in this
        process. Ignored with ``cluster``.
    cluster : str, optional
        Address of a Dask distributed scheduler (``tcp://host:port``); needs the
        ``cluster`` extra.
    timeout_s : float
        How long to wait for the scheduler to answer.
    progress : callable (done, total), optional
        Called after every finished run.
    worker : callable, optional
        What runs one task (default :func:`run_task`: a ``results.csv`` row of the run's
        summary); :mod:`tbmap.experiments.failures` counts failure cases instead.

    Returns
    -------
    SweepResult
        Rows in grid order whatever the order the runs finished in.

    Raises
    ------
    SweepError
        On a bad ``jobs``, a cluster that cannot be reached, or no Dask.
    """
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        msg = f"jobs must be a positive integer, got {jobs!r}"
        raise SweepError(msg)
    workers = 0 if cluster is not None else min(jobs or default_jobs(), max(1, len(tasks)))
    results: dict[int, tuple[dict[str, Any], dict[str, float]]] = {}

    def report(outcome: tuple[int, dict[str, Any], dict[str, float]]) -> None:
        index, row, elapsed = outcome
        results[index] = (row, elapsed)
        if progress is not None:
            progress(len(results), len(tasks))

    started = time.perf_counter()
    if cluster is not None:
        _run_cluster(tasks, cluster, timeout_s, report, worker)
    else:
        _run_local(tasks, workers, report, worker)
    wall = time.perf_counter() - started
    order = sorted(range(len(tasks)), key=lambda i: tasks[i].index)
    ordered = [tasks[i] for i in order]
    names = tuple(name for name, _ in ordered[0].settings) if ordered else ()
    return SweepResult(
        tasks=tuple(ordered),
        rows=tuple(results[t.index][0] for t in ordered),
        elapsed_s=tuple(results[t.index][1] for t in ordered),
        parameters=names,
        wall_s=wall,
        jobs=workers,
        cluster=cluster,
    )


# --- statistics ----------------------------------------------------------------------


def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the regularised incomplete beta function (modified Lentz)."""
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 500):
        m2 = 2 * m
        for numerator in (
            m * (b - m) * x / ((a + m2 - 1) * (a + m2)),
            -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1)),
        ):
            d = 1.0 + numerator * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + numerator / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < 1e-15:
            break
    return h


def _betainc(a: float, b: float, x: float) -> float:
    """Regularised incomplete beta function I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    log_front = (
        math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    )
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(log_front) * _betacf(a, b, x) / a
    return 1.0 - math.exp(log_front) * _betacf(b, a, 1.0 - x) / b


def _t_cdf(t: float, df: float) -> float:
    tail = 0.5 * _betainc(df / 2.0, 0.5, df / (df + t * t))
    return 1.0 - tail if t >= 0 else tail


def t_quantile(p: float, df: float) -> float:
    """Return the ``p`` quantile of Student's t distribution with ``df`` degrees of freedom.

    Solved by bisection on the distribution function (the regularised incomplete beta
    function), to about 1e-12.

    Examples
    --------
    >>> round(t_quantile(0.975, 19), 6), round(t_quantile(0.975, 1), 4)
    (2.093024, 12.7062)
    """
    if not 0.0 < p < 1.0:
        msg = f"p must be in (0, 1), got {p!r}"
        raise ValueError(msg)
    if not df > 0.0:
        msg = f"df must be positive, got {df!r}"
        raise ValueError(msg)
    if p < 0.5:
        return -t_quantile(1.0 - p, df)
    low, high = 0.0, 1.0
    while _t_cdf(high, df) < p:
        high *= 2.0
    for _ in range(200):
        mid = 0.5 * (low + high)
        if _t_cdf(mid, df) < p:
            low = mid
        else:
            high = mid
        if high - low < 1e-12 * max(1.0, high):
            break
    return 0.5 * (low + high)


@dataclass(frozen=True, slots=True)
class Interval:
    """A sample mean and its confidence interval.

    Attributes
    ----------
    n : int
        Values used (missing ones left out).
    mean : float
        NaN when ``n == 0``.
    low, high : float
        The interval; NaN when ``n < 2``.
    """

    n: int
    mean: float
    low: float
    high: float

    def format(self, digits: int = 3) -> str:
        """Return ``"mean [low, high]"`` (``"-"`` for no value)."""
        if self.n == 0:
            return "-"
        if math.isnan(self.low):
            return f"{self.mean:.{digits}f}"
        return f"{self.mean:.{digits}f} [{self.low:.{digits}f}, {self.high:.{digits}f}]"


def mean_interval(
    values: Iterable[float | None],
    *,
    level: float = 0.95,
    bounds: tuple[float, float] | None = None,
) -> Interval:
    """Return the mean of ``values`` and its Student t confidence interval.

    ``mean ± t(1 - (1 - level) / 2, n - 1) * s / sqrt(n)`` with ``s`` the sample standard
    deviation (n - 1 in the denominator). ``None`` and NaN values are left out.

    Parameters
    ----------
    values : iterable of float or None
    level : float
        Confidence level (0.95).
    bounds : (float, float), optional
        The range the quantity can take (``(0, 1)`` for an accuracy): the interval is
        clipped to it.

    Examples
    --------
    >>> iv = mean_interval([0.8, 0.9, 1.0, None])
    >>> iv.n, round(iv.mean, 6), round(iv.low, 4), round(iv.high, 4)
    (3, 0.9, 0.6516, 1.1484)
    >>> mean_interval([0.8, 0.9, 1.0], bounds=(0.0, 1.0)).format()
    '0.900 [0.652, 1.000]'
    """
    if not 0.0 < level < 1.0:
        msg = f"level must be in (0, 1), got {level!r}"
        raise ValueError(msg)
    data = [float(v) for v in values if v is not None and not math.isnan(float(v))]
    n = len(data)
    if n == 0:
        return Interval(0, math.nan, math.nan, math.nan)
    mean = math.fsum(data) / n
    if n < 2:
        return Interval(n, mean, math.nan, math.nan)
    variance = math.fsum((v - mean) ** 2 for v in data) / (n - 1)
    half = t_quantile(1.0 - (1.0 - level) / 2.0, n - 1) * math.sqrt(variance / n)
    low, high = mean - half, mean + half
    if bounds is not None:
        low, high = max(low, bounds[0]), min(high, bounds[1])
    return Interval(n, mean, low, high)


def difference_interval(
    values: Iterable[float | None],
    baseline: Iterable[float | None],
    *,
    level: float = 0.95,
) -> Interval:
    """Return the difference of two sample means and its Welch t confidence interval.

    ``d = mean(values) - mean(baseline)``, ``se = sqrt(s1^2 / n1 + s2^2 / n2)``, with the
    Welch-Satterthwaite degrees of freedom; ``n`` of the result is ``min(n1, n2)``. When
    both samples are constant the interval is ``[d, d]``; NaN when a sample has fewer
    than 2 values.

    Examples
    --------
    >>> iv = difference_interval([0.9, 0.95, 1.0], [0.5, 0.6, 0.7])
    >>> round(iv.mean, 6), round(iv.low, 3), round(iv.high, 3)
    (0.35, 0.142, 0.558)
    """
    a = [float(v) for v in values if v is not None and not math.isnan(float(v))]
    b = [float(v) for v in baseline if v is not None and not math.isnan(float(v))]
    n = min(len(a), len(b))
    if n == 0:
        return Interval(0, math.nan, math.nan, math.nan)
    mean_a, mean_b = math.fsum(a) / len(a), math.fsum(b) / len(b)
    diff = mean_a - mean_b
    if n < 2:
        return Interval(n, diff, math.nan, math.nan)
    va = math.fsum((v - mean_a) ** 2 for v in a) / (len(a) - 1) / len(a)
    vb = math.fsum((v - mean_b) ** 2 for v in b) / (len(b) - 1) / len(b)
    if va + vb == 0.0:
        return Interval(n, diff, diff, diff)
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    half = t_quantile(1.0 - (1.0 - level) / 2.0, df) * math.sqrt(va + vb)
    return Interval(n, diff, diff - half, diff + half)


@dataclass(frozen=True, slots=True)
class CellSummary:
    """Mean and 95% interval of every metric over the seeds of one grid cell.

    Attributes
    ----------
    scenario : str
    robots : int
    settings : tuple of (str, str)
    runs : int
    metrics : dict of str to Interval
        Keyed by :data:`METRICS`.
    """

    scenario: str
    robots: int
    settings: tuple[tuple[str, str], ...]
    runs: int
    metrics: Mapping[str, Interval]


def summarise(
    result: SweepResult, *, metrics: Sequence[str] = METRICS, level: float = 0.95
) -> list[CellSummary]:
    """Pool the seeds of every grid cell: mean and t-interval of each metric.

    Returns
    -------
    list of CellSummary
        In grid order.
    """
    cells: dict[tuple[Any, ...], list[int]] = {}
    for i, task in enumerate(result.tasks):
        cells.setdefault(task.cell, []).append(i)
    summaries = []
    for members in cells.values():
        first = result.tasks[members[0]]
        rows = [result.rows[i] for i in members]
        summaries.append(
            CellSummary(
                scenario=first.scenario.name,
                robots=first.robots,
                settings=first.settings,
                runs=len(rows),
                metrics={
                    m: mean_interval([r.get(m) for r in rows], level=level, bounds=(0.0, 1.0))
                    for m in metrics
                },
            )
        )
    return summaries


# --- files ---------------------------------------------------------------------------


def _csv_text(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _columns(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    columns: list[str] = []
    for row in rows:
        columns.extend(key for key in row if key not in columns)
    return columns


def _write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> Path:
    columns = _columns(rows)
    with path.open("w", encoding="utf-8", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_csv_text(row.get(c)) for c in columns])
    return path


def format_summary(summaries: Sequence[CellSummary], *, metrics: Sequence[str] = METRICS) -> str:
    """Return the cells' means and intervals as a Markdown table."""
    names = [name for name, _ in summaries[0].settings] if summaries else []
    header = ["scenario", "robots", *names, "runs", *(_METRIC_TITLES.get(m, m) for m in metrics)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for cell in summaries:
        row = [
            cell.scenario,
            str(cell.robots),
            *(text for _, text in cell.settings),
            str(cell.runs),
            *(cell.metrics[m].format() for m in metrics),
        ]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def _summary_markdown(result: SweepResult, summaries: Sequence[CellSummary]) -> str:
    seeds = sorted({t.seed for t in result.tasks})
    task = result.tasks[0] if result.tasks else None
    lines = [
        "# Sweep summary",
        "",
        f"{len(result.tasks)} runs: {len(summaries)} grid cells x {len(seeds)} seed(s) "
        f"(0..{seeds[-1] if seeds else 0}); noise {'on' if task is None or task.noise else 'off'}"
        f", extraction period {task.period_s if task else 1.0:g} s.",
        "",
        "Each figure is the mean over the cell's seeds and its 95% Student t-interval "
        "(mean ± t(0.975, n-1) s/√n, clipped to [0, 1]); runs without a scored step are "
        "left out of an accuracy. Accuracies are scored as SPEC section 11 says; an "
        "ambiguous estimate is not correct.",
        "",
        format_summary(summaries),
        "",
    ]
    gains = format_gains(result)
    if gains:
        lines += [
            "## Team against a single robot",
            "",
            "Difference of the mean accuracy of each team size and of one robot in the same "
            "scenario and settings, with its 95% Welch t-interval.",
            "",
            gains,
            "",
        ]
    return "\n".join(lines)


def format_gains(result: SweepResult, *, metric: str = "accuracy_oriented") -> str:
    """Return a Markdown table of each team's gain in ``metric`` over one robot.

    One row per scenario, settings and team size above one; empty when the sweep ran no
    single robot.
    """
    groups: dict[tuple[Any, ...], dict[int, list[Any]]] = {}
    names: dict[tuple[Any, ...], str] = {}
    for task, row in zip(result.tasks, result.rows, strict=True):
        key = (task.scenario_index, task.settings)
        groups.setdefault(key, {}).setdefault(task.robots, []).append(row.get(metric))
        names[key] = task.scenario.name
    rows = []
    for key, teams in groups.items():
        if 1 not in teams:
            continue
        for team in sorted(t for t in teams if t > 1):
            gain = difference_interval(teams[team], teams[1])
            settings = [text for _, text in key[1]]
            rows.append([names[key], str(team), *settings, gain.format()])
    if not rows:
        return ""
    header = ["scenario", "robots", *result.parameters, f"{metric}: team - 1 robot"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def write_sweep(result: SweepResult, out_dir: str | Path, *, plots: bool = True) -> dict[str, Path]:
    """Write a sweep's files into ``out_dir``.

    - ``results.csv``: one row per run, in grid order; the same whatever ran it.
    - ``timings.csv``: each run's wall time per phase and its processor time, seconds.
    - ``summary.md``: mean and 95% interval of every metric per grid cell.
    - ``sweep.json``: the grid, the workers and the sweep's wall time.
    - ``plots/*.png``: accuracy against team size and against each swept parameter, per
      scenario (unless ``plots`` is False).

    Returns
    -------
    dict of str to Path
        The files written, by short name.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"results": _write_csv(out / "results.csv", result.rows)}
    timing_rows = []
    for task, row, elapsed in zip(result.tasks, result.rows, result.elapsed_s, strict=True):
        keys = {k: row[k] for k in (*_KEY_COLUMNS, *(n for n, _ in task.settings))}
        keys.update({f"{k}_s": round(elapsed.get(k, math.nan), 4) for k in _TIMING_KEYS})
        timing_rows.append(keys)
    paths["timings"] = _write_csv(out / "timings.csv", timing_rows)
    summaries = summarise(result)
    paths["summary"] = out / "summary.md"
    paths["summary"].write_text(_summary_markdown(result, summaries), encoding="utf-8")
    run_s = math.fsum(e.get("total", 0.0) for e in result.elapsed_s)
    info = {
        "runs": len(result.tasks),
        "scenarios": sorted({t.scenario.name for t in result.tasks}),
        "robots": sorted({t.robots for t in result.tasks}),
        "seeds": len({t.seed for t in result.tasks}),
        "parameters": {
            name: list(dict.fromkeys(dict(t.settings)[name] for t in result.tasks))
            for name in result.parameters
        },
        "noise": result.tasks[0].noise if result.tasks else True,
        "period_s": result.tasks[0].period_s if result.tasks else 1.0,
        "jobs": result.jobs,
        "cluster": result.cluster,
        "wall_s": round(result.wall_s, 3),
        "run_s_total": round(run_s, 3),
        "phase_s_total": {
            k: round(math.fsum(e.get(k, 0.0) for e in result.elapsed_s), 3) for k in _TIMING_KEYS
        },
    }
    paths["sweep"] = out / "sweep.json"
    paths["sweep"].write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
    if plots:
        from tbmap.experiments.sweep_plots import draw_sweep

        for name, path in draw_sweep(result, out / "plots").items():
            paths[f"plot:{name}"] = path
    return paths
