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

from tbmap import __version__
from tbmap.belief import (
    MassFunction,
    cautious,
    conjunctive,
    dempster,
    disjunctive,
    pignistic,
)
from tbmap.errors import InvalidMassError, TbmapError, TotalConflictError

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


def _cmd_demo(args: argparse.Namespace) -> int:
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
    demo = sub.add_parser("demo", help="combine the bundled example assignments, print a table")
    demo.add_argument(
        "--examples", default=str(_EXAMPLES), metavar="DIR", help="folder of example JSON files"
    )
    demo.set_defaults(handler=_cmd_demo)


# --- patterns and evidence (tbmap.patterns, tbmap.evidence) ----------------------------


# --- simulation (tbmap.sim) -------------------------------------------------------------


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
