"""What every command shares: one-line errors, exit codes, interrupts, output checks.

A command builds its options with :class:`ArgumentParser` (argparse whose usage errors
are one line, exit 2) and runs under :func:`run` from its ``__main__`` guard::

    if __name__ == "__main__":
        sys.exit(cli.run(main, "plan"))

``run`` turns what escapes ``main`` into one line on stderr and an exit code:
``InputError`` (bad input) 2, Ctrl-C 130, SIGTERM 143, any other exception 70 (an
internal error: the traceback is printed first, it is a bug to report). SIGTERM raises
:class:`Terminated` in the main thread, so ``finally`` blocks and the atomic writes'
clean-up (``geometry.formats.atomic``) run as on Ctrl-C: an interrupted command leaves
no temporary file and no half-written output (:func:`signals_deferred` holds them off
while files that belong together are written). :func:`check_output_dir` refuses an
unusable output folder before any work is done.
"""

from __future__ import annotations

import os
import signal
import sys
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from geometry.arguments import ArgumentParser, command_name
from geometry.errors import InputError, one_line

__all__ = [
    "EXIT_OK",
    "EXIT_INPUT",
    "EXIT_NO_PATH",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_TERMINATED",
    "ArgumentParser",
    "Terminated",
    "check_output_dir",
    "command_name",
    "run",
    "signals_as_exceptions",
    "signals_deferred",
]

#: exit codes of every command (README, "Exit codes")
EXIT_OK = 0
EXIT_INPUT = 2
EXIT_NO_PATH = 3
EXIT_INTERNAL = 70  # EX_SOFTWARE of sysexits.h
EXIT_INTERRUPTED = 128 + signal.SIGINT  # 130, as a shell reports a SIGINT death
EXIT_TERMINATED = 128 + signal.SIGTERM  # 143


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM (while :func:`run` is in charge), so that
    clean-ups run; a BaseException like KeyboardInterrupt, so ``except Exception`` does
    not swallow it."""


def _raise_terminated(signum: int, frame: Any) -> None:
    raise Terminated(signum)


@contextmanager
def _signal_handlers(
    on_term: Callable[[int, Any], Any], on_int: Callable[[int, Any], Any]
) -> Iterator[None]:
    """SIGTERM handled by ``on_term`` and SIGINT by ``on_int`` inside the block; the
    earlier handlers come back after it. Only in the main thread (elsewhere signals
    cannot be handled and the block runs unchanged)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old_term = signal.signal(signal.SIGTERM, on_term)
    old_int = signal.signal(signal.SIGINT, on_int)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old_term)
        signal.signal(signal.SIGINT, old_int)


@contextmanager
def signals_as_exceptions() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated` (and SIGINT KeyboardInterrupt, Python's default)
    inside the block; the earlier handlers come back after it. Only in the main thread
    (elsewhere signals cannot be handled and the block runs unchanged)."""
    with _signal_handlers(_raise_terminated, signal.default_int_handler):
        yield


@contextmanager
def signals_deferred() -> Iterator[None]:
    """SIGINT and SIGTERM that arrive inside the block take effect at its end (as
    KeyboardInterrupt or :class:`Terminated`): for a few output files that belong
    together, written all or none. Only in the main thread (elsewhere: unchanged)."""
    pending: list[int] = []

    def note(signum: int, frame: Any) -> None:
        pending.append(signum)

    with _signal_handlers(note, note):
        yield
    if signal.SIGINT in pending:
        raise KeyboardInterrupt
    if pending:
        raise Terminated(pending[0])


def run(main: Callable[[list[str] | None], int], name: str, argv: list[str] | None = None) -> int:
    """Call ``main(argv)`` and return its exit code, or the code of what escaped it, with
    one line on stderr: ``InputError`` 2 (``NAME: error: ...``), an unwritable file
    (``OSError`` naming it) 2, Ctrl-C 130 (``NAME: interrupted``), SIGTERM 143
    (``NAME: terminated``), another exception 70 (its traceback, then
    ``NAME: internal error: ...``). ``SystemExit`` (argparse's exits) passes through."""
    try:
        with signals_as_exceptions():
            return main(argv)
    except InputError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print(f"{name}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated:
        print(f"{name}: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except OSError as exc:
        if exc.filename is None:
            return _internal(name, exc)
        print(f"{name}: error: {one_line(_os_message(exc))}", file=sys.stderr)
        return EXIT_INPUT
    except Exception as exc:  # noqa: BLE001 - the last line of defence
        return _internal(name, exc)


def _os_message(exc: OSError) -> str:
    where = str(exc.filename)
    if exc.filename2 is not None:
        where += f" -> {exc.filename2}"
    return f"{where}: {exc.strerror or exc}"


def _internal(name: str, exc: BaseException) -> int:
    traceback.print_exception(exc, file=sys.stderr)
    print(
        f"{name}: internal error ({type(exc).__name__}: {one_line(str(exc))}); "
        "this is a bug, please report it with the traceback above",
        file=sys.stderr,
    )
    return EXIT_INTERNAL


def check_output_dir(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """``path`` as an output folder that can be created or written, checked before any
    work; InputError naming ``option`` and the path otherwise (empty, a file in the way, a
    parent that is a file, no write permission). Nothing is created."""
    if not str(os.fspath(path)).strip():
        raise InputError(f"{option}: must name a folder, got {os.fspath(path)!r}")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(f"{option}: {p} is a file, not a folder")
    probe = p
    while not probe.exists():
        parent = probe.parent
        if parent == probe:
            break
        probe = parent
    if probe.exists() and not probe.is_dir():
        raise InputError(f"{option}: {p}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        what = "folder" if probe == p else f"folder {probe}, where it would be created,"
        raise InputError(f"{option}: {p}: the {what} is not writable")
    return p
