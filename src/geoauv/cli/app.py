"""The ``geoauv`` parser and :func:`main`: every command's module adds its subparser,
and errors become exit codes with one line on stderr."""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import sys
import warnings
from collections.abc import Sequence

from .._console import EXIT_INTERRUPTED, MESSAGE, SafeText, end, exit_now, is_early
from .._version import __version__
from ..errors import GeoauvError, InfeasibleError, MissingDependencyError
from . import analyze, atlas, connection, demo, montecarlo, plan, run, show, simulate, vehicles
from .common import (
    EXIT_BAD_INPUT,
    EXIT_INFEASIBLE,
    EXIT_INTERNAL,
    EXIT_OK,
    Parser,
    add_verbosity_flags,
)

__all__ = ["COMMANDS", "build_parser", "main"]

#: the command modules, in the order of ``geoauv --help``
COMMANDS = (vehicles, show, simulate, connection, analyze, plan, run, demo, montecarlo,
            atlas)


def build_parser() -> argparse.ArgumentParser:
    """The ``geoauv`` parser with every command.

    Returns
    -------
    argparse.ArgumentParser
        A :class:`~geoauv.cli.common.Parser` whose subcommands set ``func``.
    """
    parser = Parser(
        prog="geoauv",
        description="Geometric control of underwater vehicles: model, analyse, plan, "
                    "actuate and simulate on SE(3).",
        epilog="Examples:\n  geoauv demo\n  geoauv vehicles\n  geoauv show odin\n"
               "  geoauv analyze odin --axes 3,4,5\n"
               "  geoauv plan --vehicle odin --axes 3,4,5 --goal 1.25,0,2.2,0,0,90\n"
               "  geoauv run examples/missions/odin-pitch-heave.toml --out out\n"
               "  geoauv montecarlo examples/missions/odin-heave.toml --samples 1000\n"
               "  geoauv atlas bluerov2-heavy --out atlas\n"
               "  geoauv simulate odin --start 0,0,0,0,10,0 --duration 20\n",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"geoauv {__version__}")
    add_verbosity_flags(parser, default=0)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for module in COMMANDS:
        module.add_parser(sub)
    for command_parser in sub.choices.values():   # `geoauv run -q` as `geoauv -q run`
        add_verbosity_flags(command_parser, default=argparse.SUPPRESS)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code.

    Python warnings (numpy's floating-point RuntimeWarnings and the like) never reach
    stderr: a problem they point at shows up as a result or an error of its own.  With
    ``-v`` they are shown.  Control characters in what is printed (an ANSI escape in a
    vehicle's name) are shown escaped, never sent raw to the terminal.  Ctrl-C ends any
    command with "geoauv: interrupted" and exit code 130.

    Parameters
    ----------
    argv : the command-line words (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 ok, 1 infeasible or not ok, 2 bad input (one line on stderr), 3 internal
        error, 130 interrupted.
    """
    early = is_early()
    if early:                  # from here on Ctrl-C unwinds, so the output rules clean up
        signal.signal(signal.SIGINT, signal.default_int_handler)
    out, err = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = SafeText(out), SafeText(err)
    code = EXIT_INTERRUPTED
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            code = _main(argv)
    except KeyboardInterrupt:            # one arriving while an error was being reported
        sys.stderr.write(MESSAGE)
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        sys.stdout, sys.stderr = out, err
        if early:              # a second Ctrl-C while Python shuts down: no traceback
            signal.signal(signal.SIGINT, exit_now)
    if early and code == EXIT_INTERRUPTED:
        end(EXIT_INTERRUPTED)            # cleaned up: Python's own exit would say SIGINT
    return code


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    verbose = 0
    try:
        words = list(sys.argv[1:] if argv is None else argv)
        args = parser.parse_args(words)
        args.command_line = shlex.join(["geoauv", *words])   # as typed, for the pages
        verbose = args.verbose
        if verbose >= 1:            # restored when main's warning context ends
            warnings.simplefilter("default")
        if not getattr(args, "func", None):
            parser.print_help(sys.stderr)
            sys.stderr.write("geoauv: error: expected a COMMAND (see the list above)\n")
            return EXIT_BAD_INPUT
        return int(args.func(args))
    except SystemExit as exc:  # --help / --version
        return int(exc.code or 0)
    except InfeasibleError as exc:
        _one_line(exc)
        return EXIT_INFEASIBLE
    except BrokenPipeError:
        # the reader went away (e.g. `geoauv show odin | head`): stop quietly
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return EXIT_OK
    except MissingDependencyError as exc:
        _one_line(exc)
        return EXIT_BAD_INPUT
    except (GeoauvError, OSError) as exc:
        _one_line(exc)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write(MESSAGE)
        return EXIT_INTERRUPTED
    except MemoryError:
        if verbose >= 2:
            raise
        sys.stderr.write("geoauv: error: out of memory: the request is too large for this "
                         "machine (smaller sizes, durations or sample counts)\n")
        return EXIT_BAD_INPUT
    except Exception as exc:  # noqa: BLE001 - last line of defence: one line, no traceback
        if verbose >= 2:
            raise
        _one_line(exc, prefix="internal error (rerun with -vv for details)")
        return EXIT_INTERNAL


def _one_line(exc: BaseException, prefix: str = "error") -> None:
    text = " ".join(str(exc).split()) or type(exc).__name__
    sys.stderr.write(f"geoauv: {prefix}: {text}\n")
