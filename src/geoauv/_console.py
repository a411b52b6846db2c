"""The terminal: Ctrl-C from the first instant ("geoauv: interrupted", exit code 130),
and no raw control characters in what geoauv prints.

When geoauv runs as the program (the ``geoauv`` command, ``python -m geoauv`` or
``python -m geoauv.cli``), :func:`install_early` runs when this module is imported — the
first import of the package's ``__init__``, before any other: until the command line takes over
(:func:`geoauv.cli.app.main`, which turns Ctrl-C into ``KeyboardInterrupt`` so that the
output rules can clean up), a Ctrl-C prints one line and ends the process at once —
nothing has been written yet.  Imported as a library, nothing changes.

:class:`SafeText` wraps the command line's stdout and stderr: a control character in a
name (an ANSI escape in a vehicle's name, a backspace) is written as a visible escape.
"""

from __future__ import annotations

# _signal: the built-in half of the signal module, already loaded when Python starts
# (signal.py would import enum first, and every millisecond before the handler is a window)
import _signal  # type: ignore[import-not-found,unused-ignore]
import os
import sys

TYPE_CHECKING = False
if TYPE_CHECKING:                        # typing imports re: not before the handler
    from typing import Any

__all__ = ["EXIT_INTERRUPTED", "MESSAGE", "SafeText", "end", "exit_now", "install_early",
           "is_early", "running_as_program"]

#: The one line a Ctrl-C prints.
MESSAGE = "geoauv: interrupted\n"
#: The exit code of an interrupted command (128 + SIGINT, as shells report it).
EXIT_INTERRUPTED = 130


def exit_now(signum: int = _signal.SIGINT, frame: Any = None) -> None:
    """Signal handler: print :data:`MESSAGE` and end the process at once (exit 130).

    Parameters
    ----------
    signum : the signal number.
    frame : the interrupted frame (unused).
    """
    try:
        os.write(2, MESSAGE.encode())
    finally:
        os._exit(EXIT_INTERRUPTED)


def running_as_program() -> bool:
    """Whether this process is the geoauv command (not a program importing geoauv).

    Returns
    -------
    bool
        True for the ``geoauv`` console script, ``python -m geoauv`` and ``python -m
        geoauv.cli`` (while Python locates the module of ``-m``, ``sys.argv[0]`` is
        ``"-m"`` and only its parent packages are imported).
    """
    argv0 = sys.argv[0] if sys.argv else ""
    if argv0 == "-m":
        return True
    name = os.path.basename(argv0)
    if name in ("geoauv", "geoauv.exe", "geoauv-script.py"):
        return True
    main = sys.modules.get("__main__")
    spec = getattr(main, "__spec__", None)
    return getattr(spec, "name", "") in ("geoauv.__main__", "geoauv.cli.__main__")


def install_early() -> None:
    """Make Ctrl-C end the program at once with :data:`MESSAGE` (when geoauv runs as
    the program and this is the main thread; otherwise nothing)."""
    if not running_as_program():
        return
    try:
        if _signal.getsignal(_signal.SIGINT) is _signal.default_int_handler:
            _signal.signal(_signal.SIGINT, exit_now)
    except (ValueError, OSError):      # not the main thread
        pass


install_early()          # on import: the package's __init__ imports this module first


def is_early() -> bool:
    """Whether the early handler of :func:`install_early` is installed.

    Returns
    -------
    bool
        True while Ctrl-C ends the process at once.
    """
    return bool(_signal.getsignal(_signal.SIGINT) is exit_now)


def end(code: int) -> None:
    """End the process now with ``code``, skipping Python's own exit (used once an
    interrupted command has cleaned up: a ``KeyboardInterrupt`` that passed through an
    extension's embedded code makes Python's exit report death by SIGINT instead).

    Parameters
    ----------
    code : the exit code.
    """
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):
            pass
    os._exit(code)


#: C0 and C1 control characters but tab and newline (an ANSI escape starts with ESC)
_CONTROL = "[\x00-\x08\x0b-\x1f\x7f-\x9f]"


class SafeText:
    """A text stream that writes control characters (ANSI escapes, backspaces, carriage
    returns inside a line) as visible escapes (``\\x1b``); everything else passes
    through, and so do the carriage returns a progress bar starts its redraw with.

    Parameters
    ----------
    stream : the stream written to (``sys.stdout`` or ``sys.stderr``).
    """

    def __init__(self, stream: Any) -> None:
        self.stream = stream

    def write(self, text: str) -> int:
        """Write ``text`` with its control characters escaped.

        Parameters
        ----------
        text : what to write.

        Returns
        -------
        int
            The length of ``text``.
        """
        import re

        body = text.lstrip("\r")
        if re.search(_CONTROL, body):
            body = re.sub(_CONTROL, lambda m: f"\\x{ord(m.group()):02x}", body)
        self.stream.write(text[:len(text) - len(text.lstrip("\r"))] + body)
        return len(text)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)
