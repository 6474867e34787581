"""Run one suite run in its own process, with limits: the task every Dask worker executes.

``run_isolated`` starts ``benchmarks.suite.worker`` in a new session (which limits its own
address space to the spec's ``memory_mb`` first; the C++ runner it starts inherits the
limit), one thread for the numerical libraries, and a wall-clock limit of the run's time limit plus
its grace (loading and certification). Whatever happens it returns a record: the worker's
own; its planning record when it was killed while certifying (``certified`` stays None);
or one saying "Killed", "Out of memory" or "Crash" with the reason, so that a run that
crashes or hangs is recorded, never fatal to the suite.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from benchmarks.suite.record import base_record, failure_status
from benchmarks.suite.spec import RunSpec
from benchmarks.suite.worker import PLANNED, RESULT
from geometry.formats.jsonio import plain_json

REPO_ROOT = Path(__file__).resolve().parents[2]
#: environment of a run: one thread for BLAS/OpenMP (one core per run)
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _read(path: Path) -> dict[str, Any] | None:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _kill_group(proc: subprocess.Popen[bytes]) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


def run_isolated(spec_data: dict[str, Any]) -> dict[str, Any]:
    """Run the ``RunSpec`` given as JSON data in a fresh, limited process; its record."""
    spec = RunSpec.from_json(spec_data)
    with tempfile.TemporaryDirectory(prefix="suite_run_") as tmp:
        work = Path(tmp)
        (work / "spec.json").write_text(json.dumps(spec.to_json()), encoding="utf-8")
        err_file = work / "stderr.txt"
        cmd = [sys.executable, "-m", "benchmarks.suite.worker", str(work / "spec.json"), tmp]
        with err_file.open("wb") as err:
            proc = subprocess.Popen(
                cmd,
                cwd=REPO_ROOT,
                env={**os.environ, **THREAD_ENV},
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=err,
                start_new_session=True,
            )
            try:
                code: int | None = proc.wait(timeout=spec.time_limit + spec.grace_s)
            except subprocess.TimeoutExpired:
                _kill_group(proc)
                code = None
        stderr = err_file.read_text(encoding="utf-8", errors="replace")
        return _outcome(spec, code, _read(work / RESULT), _read(work / PLANNED), stderr)


def _outcome(
    spec: RunSpec,
    code: int | None,
    result: dict[str, Any] | None,
    planned: dict[str, Any] | None,
    stderr: str,
) -> dict[str, Any]:
    """The record of a finished (``code``) or killed (None) worker."""
    limit = f"{spec.time_limit + spec.grace_s:g} s"
    if result is not None and code == 0:
        return plain_json(result)
    if planned is not None:
        why = f"killed after {limit} while certifying" if code is None else _why(code, stderr)
        return plain_json({**planned, "error": why})
    record = base_record(spec)
    if code is None:
        record.update(status="Killed", error=f"killed after {limit} (time limit + grace)")
    else:
        record.update(status=failure_status(stderr), error=_why(code, stderr))
    return record


def _why(code: int, stderr: str) -> str:
    lines = [x for x in stderr.strip().splitlines() if x.strip()]
    tail = lines[-1].strip() if lines else "no message"
    how = f"signal {-code}" if code < 0 else f"exit code {code}"
    return f"worker failed ({how}): {tail}"


__all__ = ["run_isolated", "THREAD_ENV"]
