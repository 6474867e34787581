"""What a fuzz run's ending means: one of ``OUTCOMES``, from its exit status and output.

The promise under test (docs: README "Limits", DEVELOPERS.md): every input ends in a
result (exit 0, valid output) or in one line on stderr,
``make_meshes: error: FILE:LINE:COL: ...`` for OpenSCAD input (the command's name first,
``scripts.cli``; lines without it are accepted too), with exit code 2, within the time
and memory limits. Lines the program under test prints on purpose (OpenSCAD ``ECHO:``
lines, and a command's own progress lines, ``plan: lengths derived ...``, before an
error that only planning can meet, such as ``trajectory.max_samples``) are not error
lines; its ``NAME: error:`` lines always are.
"""

from __future__ import annotations

import re
import signal
from collections.abc import Callable

from benchmarks.fuzz.process import RunResult

# In report order; the first two are the promised endings.
OUTCOMES: dict[str, str] = {
    "built": "a result (exit 0, or verify's 1, plan's 3) with valid output",
    "located error": "exit 2, one line naming the file (and line and column for .scad)",
    "error without location": "exit 2, one line, no line and column",
    "multi-line error": "exit 2, more than one line on stderr",
    "bad output": "exit 0, but the output is not valid",
    "traceback": "an uncaught Python exception",
    "other exit": "another exit code, no traceback",
    "crash": "killed by a signal (segmentation fault, abort, ...)",
    "timeout": "still running at the time limit (killed)",
    "memory": "peak memory over the report threshold, or out of memory",
}
GOOD = ("built", "located error")

#: ``NAME: error: `` (or the earlier bare ``error: ``) opens every error line
_PREFIX = r"^(?:[\w.-]+: )?error: "
LOCATED = re.compile(_PREFIX + r".+?:\d+:\d+: \S")
_MEMORY_SIGNS = ("MemoryError", "std::bad_alloc", "Cannot allocate memory")


#: a progress line of one of our commands (``plan: seed 1, ...``), not its error line
_PROGRESS = re.compile(r"^(?:plan|verify|render|make_meshes): (?!error: )")


def error_lines(stderr: str) -> list[str]:
    """The lines of ``stderr`` that are not deliberate output (``ECHO:`` lines and our
    commands' progress lines)."""
    return [
        x
        for x in stderr.splitlines()
        if x.strip() and not x.startswith("ECHO:") and not _PROGRESS.match(x)
    ]


def classify(
    run: RunResult,
    memory_report_bytes: int,
    check_output: Callable[[], str | None] | None = None,
    ok_codes: tuple[int, ...] = (0,),
    located: Callable[[str], bool] | None = None,
) -> tuple[str, str]:
    """The outcome of ``run`` and a one-line detail (the error line, the signal, ...).

    ``check_output`` (called only after an exit code of ``ok_codes``, the results)
    returns None when the output is valid, else what is wrong with it. ``located``
    tells whether an error line locates the problem (default: ``LOCATED``,
    ``error: FILE:LINE:COL: ...``).
    """
    lines = error_lines(run.stderr)
    first = lines[0] if lines else ""
    if run.timed_out:
        return "timeout", f"killed after {run.seconds:.1f} s"
    if any(sign in run.stderr for sign in _MEMORY_SIGNS):
        return "memory", _last_line(run.stderr)
    if run.max_rss_bytes > memory_report_bytes:
        return "memory", f"peak {run.max_rss_bytes / 2**30:.2f} GiB; {first}"
    if run.signal is not None:
        return "crash", f"signal {signal.Signals(run.signal).name}"
    if "Traceback (most recent call last)" in run.stderr:
        return "traceback", _last_line(run.stderr)
    if run.returncode in ok_codes:
        problem = check_output() if check_output is not None else None
        return ("built", "") if problem is None else ("bad output", problem)
    if run.returncode == 2:
        if len(lines) != 1:
            return "multi-line error", f"{len(lines)} lines: {first}"
        found = located(first) if located is not None else bool(LOCATED.match(first))
        return ("located error" if found else "error without location"), first
    return "other exit", f"exit {run.returncode}: {first}"


def _last_line(text: str) -> str:
    lines = [x for x in text.splitlines() if x.strip()]
    return lines[-1] if lines else ""


def message_kind(detail: str) -> str:
    """A located error line with file, position, numbers and quoted text removed, so that
    errors of one kind count together."""
    text = re.sub(_PREFIX + r".+?:\d+:\d+: ", "", detail)
    text = re.sub(_PREFIX + r"\S+: ", "", text)
    text = re.sub(r"'[^']*'|\"[^\"]*\"", "'…'", text)
    text = re.sub(r"\(in body '…'\)", "", text)
    text = re.sub(r"-?\d[\d,.]*(e[-+]?\d+)?", "N", text)
    return text.strip()[:120]
