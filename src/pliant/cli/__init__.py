"""Command line: ``pliant info | list | validate | run | drive | view | figures | export | bench | campaign | collide |
warmup``.

A scenario is a shipped name (``pliant list``) or the path of a YAML scenario file (docs/scenarios.md):
a name has no ``.yaml``/``.yml`` suffix and no path separator.

Exit codes: 0 = the checks passed (or the command did its job), 1 = a check failed, 2 = bad input or
usage (one line on stderr that names the problem), 3 = an internal error. ``--debug`` also prints the
traceback.
"""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Sequence

from pliant.cli._common import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_INTERNAL,
    EXIT_OK,
    SCENARIO_HELP,
    _print_report,
    check_out_file,
    int_at_least,
    load_log,
)
from pliant.cli.parser import COMMANDS, _Parser
from pliant.errors import PliantError

__all__ = [
    "COMMANDS",
    "EXIT_BAD_INPUT",
    "EXIT_FAILED",
    "EXIT_INTERNAL",
    "EXIT_OK",
    "SCENARIO_HELP",
    "_print_report",
    "build_parser",
    "check_out_file",
    "int_at_least",
    "load_log",
    "main",
]


def build_parser() -> argparse.ArgumentParser:
    """The ``pliant`` parser: ``--version``, ``--debug`` and one subparser per entry of :data:`COMMANDS`."""
    from pliant import __version__

    parser = _Parser(prog="pliant", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"pliant {__version__}")
    parser.add_argument("--debug", action="store_true", help="print the traceback of an error")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for register in COMMANDS:
        p = register(sub)
        # after the command too (SUPPRESS: an absent flag does not reset the top-level one)
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="print the traceback")
    return parser


def _one_line(exc: BaseException) -> str:
    """An error message on one line (a multi-line validation error joins its lines with '; ')."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    if not lines:
        return type(exc).__name__
    head, rest = lines[0], lines[1:]
    return head + (" " + "; ".join(rest) if rest else "")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (argparse exits with 2 itself on a usage error)."""
    args = build_parser().parse_args(argv)
    debug = bool(getattr(args, "debug", False))
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        return 130
    except Exception as exc:
        if isinstance(exc, PliantError | OSError):  # bad input: a config, a path, a file
            code, text = EXIT_BAD_INPUT, f"error: {_one_line(exc)}"
        else:
            code = EXIT_INTERNAL
            text = f"internal error: {type(exc).__name__}: {_one_line(exc)} (rerun with --debug for the traceback)"
        if debug:
            traceback.print_exception(exc)
        print(f"pliant {args.command}: {text}", file=sys.stderr)
        return code
