"""What every command shares: the parser class, exit codes, value parsing, printing.

Nothing here imports numpy or the library's heavy modules at import time, so that
``geoauv --help`` stays fast; the helpers that need them import them when called.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import textwrap
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from .._validate import numbers_from_text
from .._work import share_printer as shares
from ..errors import InputError
from ..io import (
    allow_replacing,
    check_output_dir,
    finite_json,
    output_lock,
    output_notices,
    restore_interrupted,
)

__all__ = ["EXAMPLES", "EXIT_BAD_INPUT", "EXIT_INFEASIBLE", "EXIT_INTERNAL", "EXIT_NOT_OK",
           "EXIT_OK", "Parser", "add_figures_flag", "add_input_flags", "add_output_dir_flags",
           "add_verbosity_flags", "check_input_flags", "floats", "input_set_from", "integer",
           "ints", "joined_negative_values", "note", "number", "output_dir", "print_json",
           "progress_printer", "share_printer", "thruster_names", "wrap", "yes"]

EXIT_OK, EXIT_INFEASIBLE, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3
#: a run or study that is not ok exits like an infeasible plan
EXIT_NOT_OK = EXIT_INFEASIBLE

#: every subparser's help keeps its own line breaks (the examples are one per line)
EXAMPLES = argparse.RawDescriptionHelpFormatter

#: a number or comma-separated numbers with a leading minus ("-1,0,2,0,0,0", "-2.5e-3"):
#: an option's value, not an option (argparse alone accepts only a single "-1" or "-.5")
_NEGATIVE_NUMBERS = re.compile(
    r"^-(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
    r"(?:\s*,\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)*\s*,?$")


def joined_negative_values(argv: Sequence[str]) -> list[str]:
    """``argv`` with every ``--option -1,0,2`` written as ``--option=-1,0,2``.

    Parameters
    ----------
    argv : the command-line words (after the program name).

    Returns
    -------
    list of str
        The same words; a long option followed by a negative number (or a
        comma-separated list starting with one) becomes one ``--option=value`` word, so
        argparse takes the number as the option's value.  Words after ``--`` are kept.
    """
    words = list(argv)
    out: list[str] = []
    k = 0
    while k < len(words):
        word = words[k]
        if word == "--":
            out.extend(words[k:])
            break
        if (word.startswith("--") and "=" not in word and k + 1 < len(words)
                and _NEGATIVE_NUMBERS.match(words[k + 1])):
            out.append(f"{word}={words[k + 1]}")
            k += 2
            continue
        out.append(word)
        k += 1
    return out


class Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as one line and exit code 2, and takes values
    with a leading minus (``--goal -1,0,2,0,0,0``) as values."""

    def parse_known_args(self, args: Sequence[str] | None = None,  # type: ignore[override]
                         namespace: argparse.Namespace | None = None
                         ) -> tuple[argparse.Namespace, list[str]]:
        """As :meth:`argparse.ArgumentParser.parse_known_args`, with negative values
        joined to their option first (:func:`joined_negative_values`).

        Parameters
        ----------
        args : the command-line words (default ``sys.argv[1:]``).
        namespace : the namespace to fill (default a new one).

        Returns
        -------
        tuple
            The namespace and the words not recognised.
        """
        words = sys.argv[1:] if args is None else args
        return super().parse_known_args(joined_negative_values(words), namespace)

    def error(self, message: str) -> None:  # type: ignore[override]
        """Raise :class:`~geoauv.errors.InputError` (the CLI prints one line, exit 2).

        Parameters
        ----------
        message : argparse's description of the usage error.
        """
        raise InputError(f"{self.prog}: {message}")


def wrap(text: str) -> str:
    """``text`` filled to 78 columns, paragraph by paragraph (blank-line separated).

    Parameters
    ----------
    text : paragraphs separated by blank lines.

    Returns
    -------
    str
        The filled text.
    """
    return "\n\n".join(textwrap.fill(par, 78) for par in text.split("\n\n"))


#: comma-separated finite numbers of an option's value (one parser for the CLI and
#: :class:`~geoauv.geometry.pose.Pose`: ``floats(text, n, field, bounded=False)``)
floats = numbers_from_text


def ints(text: str, field: str) -> list[int]:
    """Comma-separated integers.

    Parameters
    ----------
    text : the option's value, e.g. ``"3,4,5"``.
    field : the option's name, for the error message.

    Returns
    -------
    list of int
        The integers.
    """
    try:
        return [int(x) for x in text.replace(" ", "").split(",") if x != ""]
    except ValueError:
        raise InputError(f"{field}: expected comma-separated integers, found {text!r}") from None


def number(x: Any, unit: str = "", digits: int = 4) -> str:
    """A number for people, by the one display rule (:func:`geoauv._display.fmt`):
    round-off below the resolution of ``unit`` prints as 0.

    Parameters
    ----------
    x : a number, or a sequence / array of numbers.
    unit : written after the number ("0.65 N", "30°"); empty for none.
    digits : significant digits.

    Returns
    -------
    str
        The formatted number(s).
    """
    import numpy as np

    from .._display import fmt

    if isinstance(x, list | tuple | np.ndarray):
        return fmt([float(v) for v in np.ravel(x)], unit or None, digits)
    return fmt(float(x), unit or None, digits)


def yes(flag: Any) -> str:
    """``"yes"`` / ``"no"`` for a bool, anything else as text.

    Parameters
    ----------
    flag : a bool or another verdict (such as "unknown").

    Returns
    -------
    str
        The text printed.
    """
    return "yes" if flag is True else "no" if flag is False else str(flag)


def thruster_names(text: str, vehicle: Any) -> str:
    """Input-field labels "T1", "T2" … (1-based thruster numbers) as the thrusters' names.

    Parameters
    ----------
    text : a label such as ``"<T1:T2>"``.
    vehicle : the vehicle whose thrusters are named.

    Returns
    -------
    str
        The label with thruster names.
    """
    from ..report.html import named_thrusters

    return named_thrusters(text, [t.name for t in getattr(vehicle, "thrusters", ())])


def print_json(data: Any) -> None:
    """Print ``data`` as indented JSON on stdout, non-finite numbers as null.

    Parameters
    ----------
    data : JSON-like data (numpy arrays and scalars allowed).
    """
    sys.stdout.write(json.dumps(finite_json(data), indent=2, allow_nan=False) + "\n")


def add_verbosity_flags(parser: argparse.ArgumentParser, *, default: Any) -> None:
    """Add ``-v/--verbose`` (counted) and ``-q/--quiet`` to ``parser``.

    Parameters
    ----------
    parser : the top-level parser (``default=0``) or a command's (``default=
        argparse.SUPPRESS``, so that ``geoauv -q run …`` and ``geoauv run -q …`` both
        work and a flag given before the command is not reset by the command's parser).
    default : the default of both flags.
    """
    parser.add_argument("-v", "--verbose", action="count", default=default,
                        help="more output: the time spent (wall and CPU) on each progress "
                             "line and Python warnings; -vv also tracebacks of internal "
                             "errors")
    parser.add_argument("-q", "--quiet", action="store_true",
                        default=False if default == 0 else default,
                        help="only errors and results (no progress lines)")


def progress_printer(args: argparse.Namespace) -> Callable[[str], None] | None:
    """The progress callback of a long command: one ``geoauv: …`` line per stage on
    stderr (never stdout, so ``--json`` output stays parseable); with ``-v`` each line
    starts with the wall and CPU time since the command started.

    Parameters
    ----------
    args : the parsed arguments (``quiet`` silences progress, ``verbose`` adds times).

    Returns
    -------
    callable or None
        None with ``--quiet``.
    """
    import time

    if getattr(args, "quiet", False):
        return None
    verbose = int(getattr(args, "verbose", 0) or 0)
    wall0, cpu0 = time.perf_counter(), time.process_time()

    def say(text: str) -> None:
        stamp = (f"[{time.perf_counter() - wall0:7.1f} s, CPU {time.process_time() - cpu0:7.1f} s] "
                 if verbose else "")
        sys.stderr.write(f"geoauv: {stamp}{text}\n")
        sys.stderr.flush()

    return say


def share_printer(args: argparse.Namespace, label: str, total: float, unit: str = "s"
                  ) -> Callable[[float], None] | None:
    """The progress callback of a long loop: a ``geoauv: LABEL: 40 % (…)`` line on stderr
    each time another tenth of ``total`` is done (:func:`geoauv._work.share_printer`).

    Parameters
    ----------
    args : the parsed arguments (``quiet`` silences progress).
    label : what is being done.
    total : the amount the loop reaches at its end.
    unit : the amount's unit.

    Returns
    -------
    callable or None
        ``callback(done)``; None with ``--quiet``.
    """
    return shares(progress_printer(args), label, total, unit)


def note(text: str) -> None:
    """Say ``text`` on stderr as a ``geoauv: note: …`` line (also with ``--quiet``: what
    it says changed the user's files or the work asked for).

    Parameters
    ----------
    text : one sentence.
    """
    sys.stderr.write(f"geoauv: note: {text}\n")
    sys.stderr.flush()


def add_input_flags(parser: argparse.ArgumentParser) -> None:
    """Add ``--axes``, ``--thrusters`` and ``--failed`` (1-based numbers) to ``parser``.

    Parameters
    ----------
    parser : a command's parser.
    """
    parser.add_argument("--axes", help="available body axes, 1-based, e.g. 3,4,5")
    parser.add_argument("--thrusters", help="working thrusters, 1-based numbers")
    parser.add_argument("--failed", help="failed thrusters, 1-based numbers")


def check_input_flags(args: argparse.Namespace) -> None:
    """Check the flags of :func:`add_input_flags` before the vehicle is loaded: at most
    one of them, comma-separated integers (their range needs the vehicle:
    :func:`input_set_from`).

    Parameters
    ----------
    args : the parsed arguments.

    Raises
    ------
    InputError
        Two flags, or a value that is not a list of integers.
    """
    given = [x is not None for x in (args.axes, args.thrusters, args.failed)]
    if sum(given) > 1:
        raise InputError("inputs: expected one of --axes, --thrusters, --failed")
    for flag in ("axes", "thrusters", "failed"):
        if getattr(args, flag) is not None:
            ints(getattr(args, flag), f"--{flag}")


def input_set_from(vehicle: Any, args: argparse.Namespace) -> Any:
    """The input set the flags of :func:`add_input_flags` name (every thruster if none).

    Parameters
    ----------
    vehicle : the vehicle.
    args : the parsed arguments.

    Returns
    -------
    InputSet
        From :func:`geoauv.analysis.input_set`.
    """
    from ..analysis import input_set

    given = [x is not None for x in (args.axes, args.thrusters, args.failed)]
    if sum(given) > 1:
        raise InputError("inputs: expected one of --axes, --thrusters, --failed")
    if args.axes is not None:
        return input_set(vehicle, axes=ints(args.axes, "--axes"))
    if args.thrusters is not None:
        return input_set(vehicle, thrusters=ints(args.thrusters, "--thrusters"))
    if args.failed is not None:
        return input_set(vehicle, failed=ints(args.failed, "--failed"))
    return input_set(vehicle, thrusters=list(range(1, vehicle.n_thrusters + 1)))


def add_output_dir_flags(parser: argparse.ArgumentParser, help: str, *,
                         default: str | None = None, required: bool = False) -> None:
    """Add ``--out DIR`` and ``--force`` (replace a DIR geoauv did not write) to ``parser``.

    Parameters
    ----------
    parser : a command's parser.
    help : the help text of ``--out``.
    default : the folder when ``--out`` is not given.
    required : whether ``--out`` must be given.
    """
    parser.add_argument("--out", metavar="DIR", default=default, required=required, help=help)
    parser.add_argument("--force", action="store_true",
                        help="write into an existing DIR even if geoauv did not write it, "
                             "replacing its files that have the names of new results (its "
                             "other files are kept)")


def add_figures_flag(parser: argparse.ArgumentParser) -> None:
    """Add ``--figures none|essential|all`` (which PNG figures a report draws) to ``parser``.

    Parameters
    ----------
    parser : the parser of ``run`` or ``demo``.
    """
    from ..report.contents import DEFAULT_FIGURES, FIGURE_SETS

    parser.add_argument("--figures", choices=list(FIGURE_SETS), default=DEFAULT_FIGURES,
                        help="PNG files beside each report (its page draws the pose, "
                             "wrench and thruster charts itself): none (default), "
                             "essential (pose, thrusters, layout) or all (also wrench, "
                             "3D path); a PNG costs about 0.2 CPU-s to draw")


@contextmanager
def output_dir(out: str, args: argparse.Namespace, *, expected: Sequence[str] = (),
               size: float | None = None, command: str | None = None) -> Iterator[Path]:
    """The output folder ``out`` of a command, checked now, before any work, and held for
    the block: the command writes it inside (:func:`geoauv.io.build_then_replace`).

    On entry the folder is checked (:func:`geoauv.io.check_output_dir`: the ``--out``
    rule, a writable place with room for ``size`` bytes, no file of the user's with the
    name of one of ``expected``), its one-writer lock is taken (a second geoauv writing
    the same folder is refused), and results a killed run left aside are restored; with
    ``--force`` the block may write into a folder geoauv did not write.  What the folder
    rules do besides writing (a restored folder, a kept leftover) is said on stderr.

    Parameters
    ----------
    out : the ``--out`` folder.
    args : the parsed arguments (``force``, ``quiet`` and ``command`` read from them).
    expected : the relative paths of the files the command writes.
    size : their estimated size, bytes.
    command : the command named in the lock file (default ``args.command``).

    Yields
    ------
    Path
        The absolute folder.

    Raises
    ------
    InputError
        When ``out`` may not be written (see :func:`geoauv.io.check_output_dir`), or
        another geoauv is writing it.
    """
    force = bool(getattr(args, "force", False))
    check_output_dir(out, force=force, expected=expected, size=size)
    name = command or str(getattr(args, "command", None) or "geoauv")
    with output_notices(note), output_lock(out, command=name) as path, \
            allow_replacing(*([path] if force else [])):
        restore_interrupted(path)               # a killed swap's results, back first
        check_output_dir(path, force=force, expected=expected, size=size)   # under the lock
        yield path


def integer(text: str, minimum: int) -> int:
    """An integer option's value (``argparse`` type): "12", or "1e3" and "12.0" when they
    are whole, at least ``minimum``.

    Parameters
    ----------
    text : the option's value.
    minimum : the least value allowed.

    Returns
    -------
    int
        The integer.

    Raises
    ------
    argparse.ArgumentTypeError
        Not an integer, or below ``minimum`` (argparse names the option).
    """
    try:
        v = int(text)
    except ValueError:
        try:
            x = float(text)
        except ValueError:
            x = float("nan")
        if not (x == x and abs(x) < 1e300 and x.is_integer()):
            raise argparse.ArgumentTypeError(f"expected an integer, found {text!r}") from None
        v = int(x)
    if v < minimum:
        what = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
        raise argparse.ArgumentTypeError(f"expected {what}, found {text!r}")
    return v
