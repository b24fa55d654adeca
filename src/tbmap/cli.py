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
    # simulation
    _add_sim_commands(sub)
    # perception
    # fusion
    # experiments
    # network and logs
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
