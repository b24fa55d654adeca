"""The ``tbmap`` command line: parses arguments, loads inputs, calls the library.

Every command is a function ``_cmd_NAME(args) -> int``. A :class:`~tbmap.errors.TbmapError`
(a user's mistake: a bad file, a bad value) becomes one line on stderr and exit code 2,
never a traceback.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from tbmap import __version__
from tbmap.belief import MassFunction, conjunctive
from tbmap.errors import ScenarioError, TbmapError

__all__ = ["build_parser", "main"]

logger = logging.getLogger(__name__)

Handler = Callable[[argparse.Namespace], int]


# --- belief (tbmap.belief) -------------------------------------------------------------


def _read_mass_file(path: str) -> MassFunction:
    text = sys.stdin.read() if path == "-" else Path(path).read_text(encoding="utf-8")
    try:
        return MassFunction.from_json(text)
    except TbmapError as exc:
        where = "standard input" if path == "-" else path
        msg = f"{where}: {exc}"
        raise type(exc)(msg) from exc


def _cmd_combine(args: argparse.Namespace) -> int:
    masses = [_read_mass_file(path) for path in args.files]
    rules = {"conjunctive": conjunctive}
    print(rules[args.rule](*masses).to_json(indent=2))
    return 0


def _add_belief_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    combine = sub.add_parser("combine", help="combine mass functions given as JSON files")
    combine.add_argument("files", nargs="+", metavar="FILE", help="JSON file, - for stdin")
    combine.add_argument("--rule", choices=["conjunctive"], default="conjunctive")
    combine.set_defaults(handler=_cmd_combine)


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
    from tbmap.sim import load_scenario
    from tbmap.sim.drawing import draw_scenario, format_pattern_grid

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
    from tbmap.sim import load_scenario, run_simulation, save_run
    from tbmap.sim.drawing import draw_readings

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


# --- fusion (tbmap.fusion) --------------------------------------------------------------


# --- experiments (tbmap.experiments, tbmap.topomap) -------------------------------------


# --- network and logs (tbmap.net, tbmap.io) ---------------------------------------------


def _cmd_convert(args: argparse.Namespace) -> int:
    from tbmap.io import read_carmen, write_rosbag

    log = read_carmen(args.log, max_range_m=args.max_range_m)
    count = write_rosbag(args.out, log.scans, storage=args.storage, range_max_m=args.max_range_m)
    print(log.report.summary())
    print(f"wrote {count} scans (LaserScan /scan, Odometry /odom, {args.storage}) to {args.out}")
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
    # fusion
    # experiments
    # network and logs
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
