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
from tbmap.errors import TbmapError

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
