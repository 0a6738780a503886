"""Expected errors of the command lines, as one line each (``python -m studies.*``, ``robots``).

    def main(argv=None) -> int:
        return cli_main(_main, argv, "python -m studies.atlas")

An expected error (a bad folder or file, a permission, a bad setting: ``UsageError``,
``RunDirectoryError``, ``OSError``, ``ValueError``) prints one line, ``<prog>: error: <message>``,
to stderr and returns exit code 2; SIGTERM and Ctrl-C end the command with one line too (exit
143 / 130) after the runner has shut its workers down. ``--debug`` (declared by
``add_debug_option``) or the environment variable ``HYBRID_DEBUG=1`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import errno
import os
import signal
import sys
from typing import Callable, Sequence

DEBUG_ENV = "HYBRID_DEBUG"
DEBUG_FLAG = "--debug"


class UsageError(Exception):
    """An expected error whose message names the value or file and the remedy."""


def add_debug_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        DEBUG_FLAG,
        action="store_true",
        help=f"show the traceback of an error (also: {DEBUG_ENV}=1)",
    )


def comma_separated(convert: Callable[[str], object], expected: str) -> Callable[[str], tuple]:
    """An argparse type: comma-separated values, each through ``convert``; a value it refuses
    (ValueError) gives "expected <expected>, got '<text>'"."""

    def parse(text: str) -> tuple:
        try:
            return tuple(convert(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None

    return parse


def debug_requested(argv: Sequence[str] | None) -> bool:
    args = sys.argv[1:] if argv is None else argv
    return DEBUG_FLAG in args or os.environ.get(DEBUG_ENV, "") not in ("", "0")


_REMEDIES = {
    PermissionError: "check the permissions or choose another folder",
    FileExistsError: "choose another path",
    IsADirectoryError: "give a file, not a folder",
    NotADirectoryError: "a part of the path is a file, not a folder",
    FileNotFoundError: "check the path",
}


# a full disk or a read-only one: what was written is kept (a run's log and checkpoint are whole)
_FULL = "free space on the disk, then continue (a study: --resume DIR; a run: resume=True)"
_ERRNO_REMEDIES = {
    errno.ENOSPC: _FULL,
    errno.EDQUOT: _FULL,
    errno.EROFS: "the disk is read-only: copy the folder to a writable one and continue there",
}


def one_line(exc: BaseException) -> str:
    """The error as one line; an OSError gets its file and a remedy."""
    if isinstance(exc, OSError) and not isinstance(exc, UsageError):
        name = f"{exc.filename}: " if exc.filename else ""
        remedy = _ERRNO_REMEDIES.get(exc.errno) or next(
            (r for t, r in _REMEDIES.items() if isinstance(exc, t)), None
        )
        text = f"{name}{exc.strerror or exc}" + (f"; {remedy}" if remedy else "")
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


def expected_errors() -> tuple[type[BaseException], ...]:
    from .runner.store import RunDirectoryError

    return (UsageError, RunDirectoryError, OSError, ValueError)


def _hint(stop_hint: str | Callable[[], str]) -> str:
    return stop_hint() if callable(stop_hint) else stop_hint


def cli_main(
    main: Callable[[list[str] | None], int],
    argv: list[str] | None,
    prog: str,
    stop_hint: str | Callable[[], str] = "",
) -> int:
    """Run ``main(argv)``; expected errors become one line and exit code 2 (see the module).
    ``stop_hint`` is appended to the line of a SIGTERM or Ctrl-C (e.g. how to resume); a
    callable is asked for it then (what to resume is known only once ``main`` has begun)."""
    from .runner import RunTerminated, terminate_on_sigterm

    debug = debug_requested(argv)
    try:
        with terminate_on_sigterm():
            return main(argv)
    except RunTerminated:
        if debug:
            raise
        print(f"{prog}: terminated (SIGTERM){_hint(stop_hint)}", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{prog}: interrupted{_hint(stop_hint)}", file=sys.stderr)
        return 130
    except expected_errors() as exc:
        if debug:
            raise
        print(f"{prog}: error: {one_line(exc)} (--debug shows the traceback)", file=sys.stderr)
        return 2
