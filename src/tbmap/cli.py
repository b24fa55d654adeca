"""The ``tbmap`` command line: parses arguments, loads inputs, calls the library.

Every command is a function ``_cmd_NAME(args) -> int``. A :class:`~tbmap.errors.TbmapError`
(a user's mistake: a bad file, a bad value) becomes one line on stderr and exit code 2,
never a traceback.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from tbmap import __version__
from tbmap.belief import (
    MassFunction,
    cautious,
    conjunctive,
    dempster,
    disjunctive,
    pignistic,
)
from tbmap.errors import InvalidMassError, ScenarioError, TbmapError, TotalConflictError

__all__ = ["build_parser", "main"]

logger = logging.getLogger(__name__)

Handler = Callable[[argparse.Namespace], int]


# --- belief (tbmap.belief) -------------------------------------------------------------

_RULES: dict[str, Callable[..., MassFunction]] = {
    "conjunctive": conjunctive,
    "dempster": dempster,
    "disjunctive": disjunctive,
}


def _read_mass_file(path: str) -> MassFunction:
    where = "standard input" if path == "-" else path
    try:
        text = sys.stdin.read() if path == "-" else Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        msg = f"{where}: not UTF-8 text ({exc.reason})"
        raise InvalidMassError(msg) from exc
    try:
        return MassFunction.from_json(text)
    except TbmapError as exc:
        msg = f"{where}: {exc}"
        raise type(exc)(msg) from exc


def _mass_json(m: MassFunction) -> str:
    """The JSON of ``m``, one focal set a line."""
    data = m.to_json_dict()
    entries = ",\n".join(f"    {json.dumps(entry)}" for entry in data["masses"])
    return f'{{\n  "frame": {json.dumps(data["frame"])},\n  "masses": [\n{entries}\n  ]\n}}'


def _cmd_combine(args: argparse.Namespace) -> int:
    masses = [_read_mass_file(path) for path in args.files]
    print(_mass_json(_RULES[args.rule](*masses)))
    return 0


def _cmd_pignistic(args: argparse.Namespace) -> int:
    m = _read_mass_file(args.file)
    print(json.dumps(pignistic(m), indent=2))
    return 0


_EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

# The demo's cases: a title, a rule and the example files it combines.
_DEMO_CASES: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("two robots: wall + corner", "conjunctive", ("robot1_wall", "robot2_corner_wall")),
    ("paper Fig. 10: wrong convex corner", "conjunctive", ("robot1_concave", "robot2_convex")),
    ("paper Fig. 11: with m(P) > 0", "conjunctive", ("robot1_concave", "robot2_convex_open")),
    ("textbook a,b,c,d", "conjunctive", ("abcd_m1", "abcd_m2")),
    ("textbook a,b,c,d", "dempster", ("abcd_m1", "abcd_m2")),
    ("textbook a,b,c,d", "disjunctive", ("abcd_m1", "abcd_m2")),
    ("two classes, three sources", "conjunctive", ("classes_m1", "classes_m2", "classes_m3")),
    ("Zadeh's two doctors", "conjunctive", ("zadeh_doctor1", "zadeh_doctor2")),
    ("Zadeh's two doctors", "dempster", ("zadeh_doctor1", "zadeh_doctor2")),
    ("Denoeux 2008", "cautious", ("cautious_m1", "cautious_m2")),
)


def _belief_demo(examples: Path) -> str:
    """Combine the bundled example assignments; return the table of results as text."""
    rules: dict[str, Callable[..., MassFunction]] = {**_RULES, "cautious": cautious}
    header = ("case", "rule", "conflict", "largest focal sets", "BetP decision")
    rows = [header]
    for title, rule, names in _DEMO_CASES:
        masses = [_read_mass_file(str(examples / f"{name}.json")) for name in names]
        result = rules[rule](*masses)
        largest = sorted(result.focal.items(), key=lambda item: -item[1])
        shown = " ".join(f"{result.frame.format(k)}={v:.4g}" for k, v in largest[:3] if k != 0)
        try:
            betp = pignistic(result)
            best = max(betp, key=betp.__getitem__)
            decision = f"{best} ({betp[best]:.3f})"
        except TotalConflictError:
            decision = "none (total conflict)"
        rows.append((title, rule, f"{result.conflict:.4g}", shown, decision))
    widths = [max(len(row[i]) for row in rows) for i in range(len(header))]
    lines = [
        "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
        for row in rows
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    files = ", ".join(sorted(p.name for p in examples.glob("*.json")))
    return "\n".join([f"Example assignments in {examples}: {files}", "", *lines, ""])


def _cmd_examples(args: argparse.Namespace) -> int:
    examples = Path(args.examples)
    if not examples.is_dir():
        msg = f"the examples folder {examples} does not exist (give one with --examples)"
        raise InvalidMassError(msg)
    print(_belief_demo(examples), end="")
    return 0


def _add_belief_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    combine = sub.add_parser(
        "combine",
        help="combine mass functions given as JSON files",
        description="Combine mass functions (JSON files, - for standard input) and print "
        'the result as JSON: {"frame": [...], "masses": [{"set": [...], "mass": x}]}.',
    )
    combine.add_argument("files", nargs="+", metavar="FILE", help="JSON file, - for stdin")
    combine.add_argument(
        "--rule",
        choices=sorted(_RULES),
        default="conjunctive",
        help="conjunctive (TBM, unnormalised; default), dempster (normalised), disjunctive",
    )
    combine.set_defaults(handler=_cmd_combine)
    betp = sub.add_parser("pignistic", help="print the pignistic probability of a mass function")
    betp.add_argument("file", metavar="FILE", help="JSON file, - for stdin")
    betp.set_defaults(handler=_cmd_pignistic)
    examples = sub.add_parser(
        "examples", help="combine the bundled example assignments, print a table"
    )
    examples.add_argument(
        "--examples", default=str(_EXAMPLES), metavar="DIR", help="folder of example JSON files"
    )
    examples.set_defaults(handler=_cmd_examples)


# --- patterns and evidence (tbmap.patterns, tbmap.evidence) ----------------------------


def _format_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    table = [list(header), *map(list, rows)]
    widths = [max(len(row[i]) for row in table) for i in range(len(header))]
    table.insert(1, ["-" * w for w in widths])
    return "\n".join(
        "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
        for row in table
    )


def _cmd_patterns(args: argparse.Namespace) -> int:
    from tbmap.patterns import default_library, load_library

    library = default_library() if args.library is None else load_library(args.library)
    frame = args.frame
    rows = []
    for name in library.frame(frame):
        if frame == "oriented":
            second = library.type_of(name)
        else:
            second = " ".join(library.orientations(name))
        rows.append(
            [
                name,
                second,
                " ".join(library.labels(name, frame=frame)),
                str(len(library.features(name, frame=frame))),
                " ".join(library.pairs(name, frame=frame)),
            ]
        )
    first, second = ("pattern", "type") if frame == "oriented" else ("type", "orientations")
    print(_format_table([first, second, "labels", "|F|", "pair features"], rows))
    return 0


def _cmd_evidence(args: argparse.Namespace) -> int:
    from tbmap.evidence import assign
    from tbmap.patterns import load_library

    labels = [label for item in args.labels for label in item.replace(",", " ").split()]
    m = assign(
        labels,
        frame=args.frame,
        eta=args.eta,
        zeta=args.zeta,
        quality=args.quality,
        zeta_min=args.zeta_min,
        zeta_max=args.zeta_max,
        min_width_m=args.min_width_m,
        library=None if args.library is None else load_library(args.library),
    )
    print(m.to_json(indent=2))
    return 0


def _cmd_fuse(args: argparse.Namespace) -> int:
    import json

    from tbmap.evidence import (
        TeamDecision,
        assign,
        decide_joint,
        decide_two_step,
        observed_elements,
    )
    from tbmap.patterns import FrameName, load_library

    robots = [[str(label) for label in observed_elements(text)] for text in args.robot]
    library = None if args.library is None else load_library(args.library)

    def evidence(observation: list[str], frame: FrameName) -> MassFunction:
        return assign(
            observation,
            frame=frame,
            eta=args.eta,
            zeta=args.zeta,
            quality=args.quality,
            zeta_min=args.zeta_min,
            zeta_max=args.zeta_max,
            min_width_m=args.min_width_m,
            library=library,
        )

    def decision(procedure: Callable[..., TeamDecision]) -> TeamDecision:
        return procedure(
            robots,
            eta=args.eta,
            zeta=args.zeta,
            quality=args.quality,
            zeta_min=args.zeta_min,
            zeta_max=args.zeta_max,
            min_width_m=args.min_width_m,
            library=library,
        )

    masses = [evidence(labels, args.frame) for labels in robots]
    combination = conjunctive(*masses)
    joint = decision(decide_joint)
    two_step = decision(decide_two_step)
    if args.json:
        out = {
            "frame": args.frame,
            "robots": [
                {"labels": labels, "assignment": m.to_json_dict()}
                for labels, m in zip(robots, masses, strict=True)
            ],
            "combination": combination.to_json_dict(),
            "joint": joint.to_json_dict(),
            "two_step": two_step.to_json_dict(),
        }
        print(json.dumps(out, indent=2))
        return 0
    print(f"frame: {args.frame}")
    for i, (labels, m) in enumerate(zip(robots, masses, strict=True), start=1):
        print(f"robot {i} [{' '.join(labels) or 'no features'}]: {m.format()}")
    print(f"combination: {combination.format()}")
    print(f"conflict: {combination.conflict:.4g}")
    print(f"joint: {joint.summary()}")
    print(f"two-step: {two_step.summary()}")
    return 0


def _add_evidence_options(parser: argparse.ArgumentParser) -> None:
    from tbmap.evidence import DEFAULT_ETA, DEFAULT_ZETA, DEFAULT_ZETA_MAX, DEFAULT_ZETA_MIN
    from tbmap.patterns import DEFAULT_MIN_WIDTH_M

    parser.add_argument("--frame", choices=["oriented", "type"], default="oriented")
    parser.add_argument("--eta", type=float, default=DEFAULT_ETA, help="mass of A (eq. 2)")
    parser.add_argument("--zeta", type=float, default=DEFAULT_ZETA, help="mass of Omega")
    parser.add_argument(
        "--quality",
        type=float,
        default=None,
        help="extraction quality in [0, 1]; when given, zeta follows it",
    )
    parser.add_argument("--zeta-min", type=float, default=DEFAULT_ZETA_MIN)
    parser.add_argument("--zeta-max", type=float, default=DEFAULT_ZETA_MAX)
    parser.add_argument("--min-width-m", type=float, default=DEFAULT_MIN_WIDTH_M)
    parser.add_argument("--library", metavar="TOML", help="a pattern library of your own")


def _add_patterns_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    patterns = sub.add_parser("patterns", help="show the pattern library as a table")
    patterns.add_argument("--frame", choices=["oriented", "type"], default="oriented")
    patterns.add_argument("--library", metavar="TOML", help="a pattern library of your own")
    patterns.set_defaults(handler=_cmd_patterns)
    evidence = sub.add_parser("evidence", help="one robot's assignment (eq. 2-3) as JSON")
    _add_evidence_options(evidence)
    evidence.add_argument("labels", nargs="*", metavar="LABEL", help="atomic labels, e.g. W_N")
    evidence.set_defaults(handler=_cmd_evidence)
    fuse = sub.add_parser(
        "fuse", help="combine robots' observations, decide jointly and in two steps"
    )
    _add_evidence_options(fuse)
    fuse.add_argument(
        "--robot",
        action="append",
        required=True,
        metavar="LABELS",
        help='one robot\'s labels, e.g. "C_SE C_SW" ("" for none); once per robot',
    )
    fuse.add_argument("--json", action="store_true", help="print JSON instead of text")
    fuse.set_defaults(handler=_cmd_fuse)


# --- simulation (tbmap.sim) -------------------------------------------------------------


def _cmd_scenario_show(args: argparse.Namespace) -> int:
    from tbmap.experiments.plots import draw_scenario
    from tbmap.sim import format_pattern_grid, load_scenario

    scenario = load_scenario(args.file)
    n_rows, n_cols = scenario.grid.shape
    print(f"{scenario.name}: {n_rows} x {n_cols} cells of {scenario.grid.cell_m:g} m")
    print(f"route: {len(scenario.route)} cells; team of {scenario.robots.count}")
    print("cells (type letter of the ground-truth pattern; lower case on the route):")
    print(format_pattern_grid(scenario))
    places: list[str] = []
    for name in scenario.route_patterns:
        if name is not None and (not places or places[-1] != name):
            places.append(name)
    print("places along the route: " + " -> ".join(places))
    if args.out:
        print(f"wrote {draw_scenario(scenario, args.out)}")
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from tbmap.experiments.plots import draw_readings
    from tbmap.sim import load_scenario, run_simulation, save_run

    scenario = load_scenario(args.file)
    if args.robots is not None and not 1 <= args.robots <= 64:
        msg = f"--robots must be in [1, 64], got {args.robots}"
        raise ScenarioError(msg)
    run = run_simulation(scenario, seed=args.seed, robots=args.robots, noise=not args.no_noise)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = Path(args.file).stem
    run_path = save_run(run, out / f"{stem}.npz")
    picture = draw_readings(run, out / f"{stem}-readings.png")
    scanning = run.mode == 2
    scans = int(scanning[0]) + int((scanning[1:] & ~scanning[:-1]).sum())
    print(
        f"{scenario.name}: {len(run)} cycles ({run.time_s[-1] + scenario.robots.cycle_s:.1f} s), "
        f"{run.robots} robots, {scans} 360-degree scans, seed {args.seed}, "
        f"noise {'off' if args.no_noise else 'on'}"
    )
    print(f"wrote {run_path}")
    print(f"wrote {picture}")
    return 0


def _add_sim_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    scenario = sub.add_parser("scenario", help="inspect scenario files")
    scenario_sub = scenario.add_subparsers(
        dest="scenario_command", required=True, metavar="COMMAND"
    )
    show = scenario_sub.add_parser(
        "show", help="print a scenario's map, patterns and route; draw them with --out"
    )
    show.add_argument("file", metavar="FILE", help="scenario TOML file")
    show.add_argument("--out", metavar="PNG", help="write a picture of the scenario")
    show.set_defaults(handler=_cmd_scenario_show)
    simulate = sub.add_parser(
        "simulate", help="run a scenario; write the run (.npz) and a picture of its readings"
    )
    simulate.add_argument("file", metavar="FILE", help="scenario TOML file")
    simulate.add_argument("--out", metavar="DIR", required=True, help="output directory")
    simulate.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    simulate.add_argument("--robots", type=int, metavar="N", help="team size (default: file's)")
    simulate.add_argument("--no-noise", action="store_true", help="exact sensing")
    simulate.set_defaults(handler=_cmd_simulate)


# --- perception (tbmap.perception) ------------------------------------------------------


def _cmd_perceive(args: argparse.Namespace) -> int:
    import json
    import math

    from tbmap.errors import PerceptionError
    from tbmap.experiments.perception_plots import draw_local_map
    from tbmap.perception import LocalMapParams
    from tbmap.sim import load_run

    run = load_run(args.file)
    if not 0 <= args.robot < run.robots:
        msg = f"--robot must be in [0, {run.robots - 1}] for this run, got {args.robot}"
        raise PerceptionError(msg)
    first, last = float(run.sample_time_s.min()), float(run.sample_time_s.max())
    at_s = last if args.at is None else float(args.at)
    if not first <= at_s <= last + 1e-9:
        msg = f"--at must be in [{first:g}, {last:g}] s for this run, got {at_s:g}"
        raise PerceptionError(msg)
    window = LocalMapParams()
    scans = run.scans_of(args.robot, start_s=at_s - window.max_window_s - 1.0, stop_s=at_s + 1e-9)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"{Path(args.file).stem}-robot{args.robot}-t{at_s:.2f}"
    local, extraction, _ = draw_local_map(
        scans,
        at_s=at_s,
        robot=args.robot,
        path=out / f"{stem}.png",
        axis_offset_rad=math.radians(args.axis_offset_deg),
        window=window,
    )
    cycle = run.cycle_at(local.time_s)
    truth = str(run.truth[cycle]) or None
    report = {
        "file": str(args.file),
        "robot": local.robot,
        "time_s": local.time_s,
        "window_start_s": local.start_s,
        "points": int(local.points_m.shape[0]),
        "truth": truth,
        "labels": sorted(extraction.labels),
        "quality": extraction.quality,
        "elements": [
            {"label": e.label, "position_m": e.position_m, "length_m": e.length_m}
            for e in extraction.elements
        ],
        "segments": [
            {"start_m": s.start_m, "end_m": s.end_m, "points": s.n_points, "rms_m": s.rms_m}
            for s in extraction.segments
        ],
        "corners": [
            {"label": c.label, "convex": c.convex, "vertex_m": c.vertex_m, "legs": c.legs}
            for c in extraction.corners
        ],
    }
    json_path = out / f"{stem}.json"
    json_path.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    labels = ", ".join(sorted(extraction.labels)) or "no labels"
    print(
        f"robot {local.robot} at t = {local.time_s:.2f} s (window from {local.start_s:.2f} s, "
        f"{local.points_m.shape[0]} points; truth {truth or '-'}): {labels}, "
        f"quality {extraction.quality:.2f}"
    )
    print(f"wrote {out / f'{stem}.png'}")
    print(f"wrote {json_path}")
    return 0


def _add_perception_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    perceive = sub.add_parser(
        "perceive",
        help="draw one robot's local map at a time of a saved run, with what perception found",
    )
    perceive.add_argument("file", metavar="FILE", help="simulation run (.npz) from simulate")
    perceive.add_argument(
        "--robot", type=int, default=0, metavar="K", help="robot index, from 0 (default 0)"
    )
    perceive.add_argument(
        "--at", type=float, metavar="T", help="time in seconds (default: the run's end)"
    )
    perceive.add_argument("--out", metavar="DIR", required=True, help="output directory")
    perceive.add_argument(
        "--axis-offset-deg",
        type=float,
        default=0.0,
        metavar="DEG",
        help="building axes counter-clockwise from the compass's (default 0)",
    )
    perceive.set_defaults(handler=_cmd_perceive)


# --- fusion (tbmap.fusion) --------------------------------------------------------------


# --- experiments (tbmap.experiments, tbmap.topomap) -------------------------------------


def _progress_bar(total_label: str) -> tuple[Callable[[int, int], None], Callable[[], None]]:
    """Return (update, close) for a tqdm bar that appears only for runs over a second."""
    from tqdm import tqdm

    bar: list[Any] = []

    def update(done: int, total: int) -> None:
        if not bar:
            bar.append(
                tqdm(
                    total=total, desc=total_label, unit="step", delay=1.0, leave=False, disable=None
                )
            )
        bar[0].n = done
        bar[0].refresh() if done == total else bar[0].update(0)

    def close() -> None:
        if bar:
            bar[0].close()

    return update, close


def _cmd_run(args: argparse.Namespace) -> int:
    import dataclasses

    from tbmap.errors import SweepError
    from tbmap.experiments import format_table, write_run
    from tbmap.experiments.sweep import expand_grid, parse_parameter
    from tbmap.sim import load_scenario

    parameters = [parse_parameter(text) for text in args.param]
    for text, parameter in zip(args.param, parameters, strict=True):
        if len(parameter.values) != 1:
            msg = f"--param {text!r}: tbmap run takes one value; tbmap sweep takes several"
            raise SweepError(msg)
    scenario = load_scenario(args.scenario)
    # the sweep's one way to apply settings, checked before anything runs: a one-cell grid
    (task,) = expand_grid(
        [scenario],
        robots=None if args.robots is None else [args.robots],
        seeds=1,
        parameters=parameters,
        noise=not args.no_noise,
        strategy=args.strategy,
        period_s=args.period,
    )
    task = dataclasses.replace(task, seed=args.seed)
    update, close = _progress_bar(scenario.name)
    try:
        result = task.run(progress=update)
    finally:
        close()
    paths = write_run(result, args.out, plots=not args.no_plots)
    print(format_table([result.summary()]))
    print(f"wrote {', '.join(sorted(p.name for p in paths.values()))} to {args.out}")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from tbmap.experiments import DEMO_SCENARIOS, format_table, run_demo
    from tbmap.sim import Scenario, load_scenario

    folder = Path(args.scenarios)
    names = args.only or list(DEMO_SCENARIOS)
    scenarios = [load_scenario(folder / f"{name}.toml") for name in names]
    closers: list[Callable[[], None]] = []

    def on_run(scenario: Scenario, robots: int) -> Callable[[int, int], None]:
        for close in closers:
            close()
        update, close = _progress_bar(f"{scenario.name}, {robots} robot(s)")
        closers.append(close)
        return update

    try:
        rows = run_demo(
            scenarios,
            args.out,
            teams=args.teams,
            seed=args.seed,
            noise=not args.no_noise,
            on_run=on_run,
        )
    finally:
        for close in closers:
            close()
    print(format_table([row.summary for row in rows]))
    print(f"report: {Path(args.out) / 'report.md'}")
    return 0


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        msg = f"expected a positive whole number, got {text!r}"
        raise argparse.ArgumentTypeError(msg)
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value > 0.0 or value == float("inf"):
        msg = f"expected a positive number, got {text!r}"
        raise argparse.ArgumentTypeError(msg)
    return value


def _team_sizes(text: str) -> list[int]:
    return [_positive_int(part) for part in text.split(",") if part.strip()]


def _add_run_options(parser: argparse.ArgumentParser) -> None:
    """Add the options that ``run`` and ``sweep`` share: noise, strategy, period."""
    parser.add_argument("--no-noise", action="store_true", help="exact sensors, compass, odometry")
    parser.add_argument(
        "--strategy",
        choices=["broadcast", "flooding", "consensus"],
        help="fusion strategy (default: the scenario's, else broadcast)",
    )
    parser.add_argument(
        "--period",
        type=_positive_float,
        default=1.0,
        metavar="S",
        help="extraction period, seconds (1)",
    )


def _add_experiments_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    run = sub.add_parser(
        "run", help="drive a team through a scenario: perceive, assign, fuse, decide, map"
    )
    run.add_argument("scenario", metavar="SCENARIO.toml")
    run.add_argument("--robots", type=_positive_int, help="team size (default: the scenario's)")
    run.add_argument("--seed", type=int, default=0, help="root of every random draw (0)")
    run.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="TABLE.KEY=VALUE",
        help="set a field of the scenario's [robots], [sensor], [evidence] or [fusion] "
        "table, or of the runner's perception or local_map thresholds (repeatable), e.g. "
        "perception.corner_dist_m=0.35; the names and checks of tbmap sweep --param",
    )
    _add_run_options(run)
    run.add_argument("--no-plots", action="store_true", help="skip timeline.png and map.png")
    run.add_argument("--out", required=True, metavar="DIR")
    run.set_defaults(handler=_cmd_run)
    demo = sub.add_parser(
        "demo", help="the paper's scenarios and the office loop, a team and a single robot"
    )
    demo.add_argument("--out", default="out/demo", metavar="DIR", help="(out/demo)")
    demo.add_argument(
        "--scenarios",
        default="scenarios",
        metavar="DIR",
        help="folder of the shipped scenarios (scenarios)",
    )
    demo.add_argument("--only", nargs="+", metavar="NAME", help="run only these scenarios")
    demo.add_argument(
        "--teams", type=_team_sizes, default=[2, 1], metavar="N,N", help="team sizes to run (2,1)"
    )
    demo.add_argument("--seed", type=int, default=0)
    demo.add_argument("--no-noise", action="store_true")
    demo.set_defaults(handler=_cmd_demo)


def _sweep_with_bar(tasks: Sequence[Any], desc: str, **kwargs: Any) -> Any:
    """``run_sweep(tasks, **kwargs)`` with a tqdm bar of finished runs on a terminal."""
    from tqdm import tqdm

    from tbmap.experiments.sweep import run_sweep

    bar = tqdm(total=len(tasks), desc=desc, unit="run", disable=None)

    def update(done: int, total: int) -> None:
        bar.update(done - bar.n)

    try:
        return run_sweep(tasks, progress=update, **kwargs)
    finally:
        bar.close()


def _cmd_sweep(args: argparse.Namespace) -> int:
    from tbmap.experiments.sweep import (
        expand_grid,
        format_summary,
        parse_parameter,
        summarise,
        write_sweep,
    )
    from tbmap.sim import load_scenario

    parameters = [parse_parameter(text) for text in args.param]
    scenarios = [load_scenario(path) for path in args.scenarios]
    tasks = expand_grid(
        scenarios,
        robots=args.robots,
        seeds=args.seeds,
        parameters=parameters,
        noise=not args.no_noise,
        strategy=args.strategy,
        period_s=args.period,
    )
    result = _sweep_with_bar(tasks, "sweep", jobs=args.jobs, cluster=args.cluster)
    paths = write_sweep(result, args.out, plots=not args.no_plots)
    print(format_summary(summarise(result)))
    where = f"on {args.cluster}" if args.cluster else f"with {result.jobs} process(es)"
    print(f"{len(tasks)} runs {where} in {result.wall_s:.1f} s")
    print(f"wrote {len(paths)} files to {args.out} (results.csv, summary.md, plots/)")
    return 0


def _add_sweep_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    sweep = sub.add_parser(
        "sweep",
        help="Monte-Carlo over scenarios x team sizes x parameter values x seeds",
        description="Run every cell of the grid scenarios x team sizes x parameter values "
        "x seeds (0..S-1), in parallel; write results.csv (one row per run, the same "
        "whatever the number of jobs), timings.csv, summary.md (mean and 95% Student "
        "t-interval per cell) and plots/ (accuracy against team size and each parameter).",
    )
    sweep.add_argument("scenarios", nargs="+", metavar="SCENARIO.toml")
    sweep.add_argument(
        "--robots",
        type=_team_sizes,
        metavar="N,N,...",
        help="team sizes (default: each scenario's own)",
    )
    sweep.add_argument(
        "--seeds", type=_positive_int, default=20, metavar="S", help="seeds 0..S-1 per cell (20)"
    )
    sweep.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="TABLE.KEY=V1,V2,...",
        help="sweep a field of the [robots], [sensor], [evidence] or [fusion] table, or "
        "of the runner's perception or local_map thresholds (repeatable), e.g. "
        "evidence.zeta=0,0.05,0.1 or perception.min_points=6,8; sensor.noise=K multiplies "
        "every noise term of the sensor (range sigma terms, outlier probability, compass "
        "sigma) by K: 0 is noise-free, 1 the scenario's own",
    )
    _add_run_options(sweep)
    sweep.add_argument(
        "--jobs", type=_positive_int, metavar="N", help="worker processes (default: all cores)"
    )
    sweep.add_argument(
        "--cluster",
        metavar="ADDRESS",
        help="run on a Dask distributed scheduler (tcp://host:port; extra 'cluster')",
    )
    sweep.add_argument("--no-plots", action="store_true", help="skip plots/")
    sweep.add_argument("--out", required=True, metavar="DIR")
    sweep.set_defaults(handler=_cmd_sweep)


def _cmd_failures(args: argparse.Namespace) -> int:
    import functools

    from tbmap.experiments.failures import (
        count_failures,
        failure_table,
        format_failures,
        write_failures,
    )
    from tbmap.experiments.sweep import expand_grid, parse_parameter
    from tbmap.sim import load_scenario

    pattern = args.pattern.upper()
    if pattern not in ("D", "O", "L", "T", "X"):
        msg = f"--pattern must be one of D, O, L, T, X, got {args.pattern!r}"
        raise TbmapError(msg)
    scenario = load_scenario(args.scenario)
    if not any(
        (scenario.grid.pattern(row, col) or "?")[0] == pattern for row, col in scenario.route
    ):
        msg = f"{scenario.name}: the route never enters a cell of type {pattern}"
        raise TbmapError(msg)
    parameters = [
        parse_parameter(f"evidence.zeta={args.zeta}"),
        parse_parameter("evidence.zeta_from_quality=false"),
    ]
    if args.noise != 1.0:
        parameters.append(parse_parameter(f"sensor.noise={args.noise}"))
    tasks = expand_grid([scenario], robots=args.robots, seeds=args.seeds, parameters=parameters)
    worker = functools.partial(count_failures, pattern=pattern)
    result = _sweep_with_bar(tasks, "failures", jobs=args.jobs, worker=worker)
    paths = write_failures(result, args.out, pattern=pattern, plots=not args.no_plots)
    print(format_failures(failure_table(result), pattern=pattern))
    print(f"{len(tasks)} runs in {result.wall_s:.1f} s; wrote {len(paths)} files to {args.out}")
    return 0


def _add_failures_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    failures = sub.add_parser(
        "failures",
        help="failure cases at junctions (one robot wrong) for each zeta and team size",
        description="Run the scenario for every zeta x team size x seed with zeta fixed "
        "(not set from quality), and count, over the scored steps in cells of the given "
        "pattern, the steps where one robot's features fit no pattern holding the truth, "
        "and what the team then decided (the paper's Figs. 8-11). Writes failures.csv "
        "(one row per run), failures.md and failures.png.",
    )
    failures.add_argument("scenario", metavar="SCENARIO.toml")
    failures.add_argument(
        "--zeta", default="0,0.05,0.1,0.2", metavar="Z,Z,...", help="zeta values (0,0.05,0.1,0.2)"
    )
    failures.add_argument(
        "--robots", type=_team_sizes, default=[2, 3], metavar="N,N", help="team sizes (2,3)"
    )
    failures.add_argument(
        "--seeds", type=_positive_int, default=20, metavar="S", help="seeds 0..S-1 (20)"
    )
    failures.add_argument(
        "--noise",
        type=_non_negative_float,
        default=1.0,
        metavar="K",
        help="multiply every sensor noise term by K (1: the scenario's own)",
    )
    failures.add_argument(
        "--pattern", default="X", metavar="P", help="pattern type whose cells count (X)"
    )
    failures.add_argument(
        "--jobs", type=_positive_int, metavar="N", help="worker processes (default: all cores)"
    )
    failures.add_argument("--no-plots", action="store_true", help="skip failures.png")
    failures.add_argument("--out", required=True, metavar="DIR")
    failures.set_defaults(handler=_cmd_failures)


# --- network and logs (tbmap.net, tbmap.io) ---------------------------------------------

# net


def _cmd_robot(args: argparse.Namespace) -> int:
    import dataclasses

    from tbmap.experiments.runner import evidence_params
    from tbmap.net.messages import load_team_key
    from tbmap.net.robot import RobotStep, Timing, plan_robot, run_robot, write_robot_run
    from tbmap.net.zenoh_transport import ZenohTransport
    from tbmap.sim import load_scenario

    key = load_team_key(args.key_file)
    scenario = load_scenario(args.scenario)
    if args.robots is not None and args.robots != scenario.robots.count:
        scenario = scenario.with_robots(args.robots)
    count = scenario.robots.count
    if not 0 <= args.id < count:
        msg = f"--id must be in 0..{count - 1} for a team of {count}, got {args.id}"
        raise TbmapError(msg)
    timing = Timing(
        join_timeout_s=args.join_timeout,
        step_timeout_s=args.step_timeout,
        absent_wait_s=args.absent_wait,
        pace_s=args.pace,
    )
    steps = plan_robot(scenario, args.id, seed=args.seed, noise=not args.no_noise)
    transport = ZenohTransport(
        team=args.team, robot=args.id, listen=args.listen, connect=args.connect
    )

    def on_step(step: RobotStep) -> None:
        missing = " ".join(map(str, step.missing)) or "-"
        print(
            f"step {step.planned.index} joint {step.estimate_joint} "
            f"two-step {step.estimate_two_step} missing {missing}",
            flush=True,
        )

    try:
        run = run_robot(
            steps,
            transport=transport,
            key=key,
            team=args.team,
            robot=args.id,
            count=count,
            evidence=evidence_params(scenario.evidence),
            timing=timing,
            on_step=on_step,
            resume=args.resume,
        )
    finally:
        transport.close()
    run = dataclasses.replace(
        run,
        extra={"scenario": scenario.name, "seed": args.seed, "noise": not args.no_noise},
    )
    paths = write_robot_run(run, args.out, scenario=scenario)
    print(f"rejected: {dict(run.rejected)}; wrote {paths['steps']} and {paths['summary']}")
    return 0


def _cmd_team(args: argparse.Namespace) -> int:
    import os

    from tbmap.net.messages import KEY_ENV, load_team_key
    from tbmap.net.team import run_team

    key = load_team_key(args.key_file) if args.key_file or os.environ.get(KEY_ENV) else None
    summary = run_team(
        args.scenario,
        robots=args.robots,
        out_dir=args.out,
        key=key,
        seed=args.seed,
        noise=not args.no_noise,
        timeout_s=args.timeout,
        extra_args=["--step-timeout", str(args.step_timeout)],
    )
    print(
        f"{summary['finished']}/{summary['robots']} robots finished; estimates agree: "
        f"{summary['estimates_agree']}; steps with a teammate missing: "
        f"{summary['steps_with_missing']}; rejected: {summary['rejected']}"
    )
    print(f"wrote {Path(args.out) / 'summary.json'}")
    return 0


def _non_negative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value >= 0.0 or value == float("inf"):
        msg = f"expected a non-negative number, got {text!r}"
        raise argparse.ArgumentTypeError(msg)
    return value


def _add_net_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    robot = sub.add_parser("robot", help="run one robot of a team as its own process, over Zenoh")
    robot.add_argument("--team", required=True, help="team name (the Zenoh key tbmap/TEAM/...)")
    robot.add_argument("--id", type=int, required=True, help="this robot's id, from 0")
    robot.add_argument("--scenario", required=True, metavar="FILE", help="scenario TOML")
    robot.add_argument("--robots", type=_positive_int, help="team size (default: the scenario's)")
    robot.add_argument("--seed", type=int, default=0, help="the team's shared seed (0)")
    robot.add_argument("--no-noise", action="store_true", help="exact sensors")
    robot.add_argument(
        "--listen", action="append", default=[], metavar="ENDPOINT", help="e.g. tcp/0.0.0.0:7447"
    )
    robot.add_argument(
        "--connect",
        nargs="+",
        action="extend",
        default=[],
        metavar="ENDPOINT",
        help="teammates' endpoints",
    )
    robot.add_argument("--out", required=True, help="directory for steps.csv and summary.json")
    robot.add_argument("--key-file", help="the team key (default: $TBMAP_TEAM_KEY)")
    robot.add_argument(
        "--join-timeout", type=_non_negative_float, default=30.0, help="first step's wait (30 s)"
    )
    robot.add_argument(
        "--step-timeout", type=_non_negative_float, default=2.0, help="wait per step (2 s)"
    )
    robot.add_argument(
        "--absent-wait",
        type=_non_negative_float,
        default=0.05,
        help="wait for a teammate missing at the previous step (0.05 s)",
    )
    robot.add_argument(
        "--pace", type=_non_negative_float, default=0.0, help="least seconds per step (0)"
    )
    robot.add_argument(
        "--resume",
        action="store_true",
        help="a restarted robot: join the team at the step it is on",
    )
    robot.set_defaults(handler=_cmd_robot)
    team = sub.add_parser("team", help="run N robot processes on loopback and gather them")
    team.add_argument("scenario", metavar="SCENARIO.toml")
    team.add_argument("--robots", type=_positive_int, default=2, help="team size (2)")
    team.add_argument("--transport", choices=["zenoh"], default="zenoh")
    team.add_argument("--out", required=True, help="output directory")
    team.add_argument("--seed", type=int, default=0)
    team.add_argument("--no-noise", action="store_true")
    team.add_argument("--key-file", help="the team key (default: $TBMAP_TEAM_KEY, else random)")
    team.add_argument(
        "--timeout", type=_positive_float, default=300.0, help="wall-time budget (300 s)"
    )
    team.add_argument(
        "--step-timeout", type=_non_negative_float, default=2.0, help="robots' wait per step"
    )
    team.set_defaults(handler=_cmd_team)


def _cmd_convert(args: argparse.Namespace) -> int:
    from tbmap.io import read_carmen, write_rosbag

    log = read_carmen(args.log, max_range_m=args.max_range_m)
    count = write_rosbag(args.out, log.scans, storage=args.storage, range_max_m=args.max_range_m)
    print(log.report.summary())
    print(f"wrote {count} scans (LaserScan /scan, Odometry /odom, {args.storage}) to {args.out}")
    return 0


def _cmd_replay(args: argparse.Namespace) -> int:
    import json
    import math

    import numpy as np

    from tbmap.errors import ScanError
    from tbmap.experiments.plots import draw_scan_map
    from tbmap.io import IrParams, read_log
    from tbmap.io.replay import ReplayConfig, replay, scan_map_points
    from tbmap.perception import LocalMapParams

    log = read_log(args.log, format=args.format, max_range_m=args.max_range_m)
    logger.info("%s", log.report)
    scans = list(log.scans)
    if args.start_s is not None or args.duration_s is not None:
        start = scans[0].time_s + (args.start_s or 0.0)
        stop = start + (args.duration_s if args.duration_s is not None else math.inf)
        scans = [scan for scan in scans if start <= scan.time_s < stop]
    if args.max_scans is not None:
        scans = scans[: args.max_scans]
    if not scans:
        msg = f"{args.log}: no scan in the chosen slice"
        raise ScanError(msg)
    config = ReplayConfig(
        sensor=args.sensor,
        n_robots=args.robots,
        step_s=args.step_s,
        laser_range_m=args.laser_range_m,
        ir=IrParams(noise=args.ir_noise),
        axis_offset_rad=None
        if args.axis_offset_deg is None
        else math.radians(args.axis_offset_deg),
        seed=args.seed,
        fusion=args.fusion,
        local_map=LocalMapParams(
            motion_window_s=args.window_s, max_window_s=max(20.0, args.window_s)
        ),
    )
    result = replay(scans, config=config, source=args.log, progress=not args.quiet)
    out = Path(args.out)
    result.write(out)
    summary = result.summary()
    summary["format"] = log.format
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    graph = result.topomap.graph
    draw_scan_map(
        scan_map_points(scans, max_range_m=20.0, max_points=300_000),
        np.array([(s.pose.x_m, s.pose.y_m) for s in result.steps]),
        result.topomap,
        out / "map.png",
        title=f"{Path(args.log).name}: {graph.number_of_nodes()} places, building axis "
        f"{math.degrees(result.axis_offset_rad):+.1f} deg",
    )
    shares = ", ".join(f"{k} {v:.1%}" for k, v in result.shares().items())
    print(
        f"{len(scans)} scans, {len(result.steps)} steps, building axis "
        f"{summary['axis_offset_deg']:+.2f} deg, {summary['nodes']} places, "
        f"{result.scans_per_s:.0f} scans/s"
    )
    print(f"two-step estimates: {shares}")
    print(f"wrote {out / 'steps.csv'}, summary.json, map.json, map.graphml, map.png")
    return 0


def _add_io_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from tbmap.io import DEFAULT_MAX_RANGE_M

    convert = sub.add_parser("convert", help="convert a CARMEN log to a ROS 2 bag")
    convert.add_argument("log", metavar="LOG", help="CARMEN log, plain or gzip")
    convert.add_argument("--to", choices=["rosbag"], required=True, help="output format")
    convert.add_argument("out", metavar="OUT", help="bag directory to create")
    convert.add_argument("--storage", choices=["sqlite3", "mcap"], default="sqlite3")
    convert.add_argument(
        "--max-range-m",
        type=float,
        default=DEFAULT_MAX_RANGE_M,
        help="readings at or beyond it are no return",
    )
    convert.set_defaults(handler=_cmd_convert)
    play = sub.add_parser(
        "replay", help="replay a CARMEN log or ROS 2 bag through the pipeline with a virtual team"
    )
    play.add_argument("log", metavar="LOG", help="CARMEN log (plain or gzip) or ROS 2 bag")
    play.add_argument(
        "--format",
        choices=["carmen", "rosbag"],
        default=None,
        help="default: rosbag for a directory, .db3 or .mcap, else carmen",
    )
    play.add_argument("--sensor", choices=["laser", "ir5"], default="laser")
    play.add_argument("--robots", type=int, default=2, help="virtual robots (sectors)")
    play.add_argument("--out", required=True, metavar="DIR", help="output directory")
    play.add_argument("--step-s", type=float, default=1.0, help="log time between steps")
    play.add_argument(
        "--laser-range-m", type=float, default=3.0, help="range limit of the laser sensor"
    )
    play.add_argument("--ir-noise", action="store_true", help="add the infrared noise model")
    play.add_argument(
        "--window-s",
        type=float,
        default=2.0,
        help="local map: the last this many seconds of motion (SPEC: 2 s)",
    )
    play.add_argument(
        "--axis-offset-deg",
        type=float,
        default=None,
        help="building-axis offset; default: estimated from the log",
    )
    play.add_argument("--start-s", type=float, default=None, help="skip this much log time")
    play.add_argument("--duration-s", type=float, default=None, help="replay this much")
    play.add_argument("--max-scans", type=int, default=None, help="replay at most this many")
    play.add_argument(
        "--max-range-m",
        type=float,
        default=DEFAULT_MAX_RANGE_M,
        help="CARMEN readings at or beyond it are no return",
    )
    play.add_argument("--seed", type=int, default=0, help="seed of the infrared noise")
    play.add_argument(
        "--fusion",
        choices=["broadcast", "conjunctive"],
        default="broadcast",
        help="broadcast over a complete radio graph (bytes counted), or combine directly",
    )
    play.set_defaults(handler=_cmd_replay)


# --- the parser --------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of every ``tbmap`` command."""
    parser = argparse.ArgumentParser(
        prog="tbmap",
        description="Collaborative topological map-building with a distributed TBM.",
    )
    parser.add_argument("--version", action="version", version=f"tbmap {__version__}")
    verbosity = parser.add_mutually_exclusive_group()
    verbosity.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    verbosity.add_argument("-q", "--quiet", action="store_true", help="log only errors")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    # belief
    _add_belief_commands(sub)
    # patterns and evidence
    _add_patterns_commands(sub)
    # simulation
    _add_sim_commands(sub)
    # perception
    _add_perception_commands(sub)
    # fusion
    # experiments
    _add_experiments_commands(sub)
    _add_sweep_command(sub)
    _add_failures_command(sub)
    # network and logs
    _add_net_commands(sub)
    _add_io_commands(sub)
    return parser


def _configure_logging(args: argparse.Namespace) -> None:
    level = logging.INFO
    if args.verbose:
        level = logging.DEBUG
    elif args.quiet:
        level = logging.ERROR
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``tbmap`` with ``argv`` (default: the process's arguments); return the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits on --help, --version and usage errors
        return exc.code if isinstance(exc.code, int) else 2
    _configure_logging(args)
    handler: Handler = args.handler
    try:
        return handler(args)
    except TbmapError as exc:
        print(f"tbmap: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f": {exc.filename}" if exc.filename else ""
        print(f"tbmap: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("tbmap: interrupted", file=sys.stderr)
        return 130
