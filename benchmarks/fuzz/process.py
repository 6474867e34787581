"""Run one command in its own process with time and memory limits, and report how it ended.

Two ways, same result record:

- ``run_exec``: a fresh interpreter per input (``python -m module args``), exactly what a
  user runs; about 0.3 s of start-up per input.
- ``ForkServer``: a resident process that has imported the command's module once forks
  a child per input, which calls ``module.entry(args)`` (a command with ``cli.run``'s
  exits, as ``python -m`` runs it) or else ``module.main(args)``; start-up costs a fork (~10 ms),
  so the test suite can afford a few hundred inputs.

Either way the child gets ``RLIMIT_AS`` (address space), ``RLIMIT_CPU`` (a backstop to the
wall-clock timeout), no core dumps and a lower priority, and its stdout and stderr go to
files. The parent waits with ``wait4`` and records the exit status, the child's peak
resident memory and the wall time; past the timeout the child is killed.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

_QUIET_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@dataclass(frozen=True)
class Limits:
    """What one input may use: wall seconds, address space bytes, and a nice increment."""

    seconds: float = 10.0
    memory_bytes: int = 4 << 30
    nice: int = 10


@dataclass(frozen=True)
class RunResult:
    """How one run ended.

    ``returncode`` is the exit code (None if killed by a signal), ``signal`` the signal
    that ended it (None if it exited), ``timed_out`` whether we killed it at the timeout.
    ``max_rss_bytes`` is the child's peak resident memory, ``seconds`` the wall time.
    """

    returncode: int | None
    signal: int | None
    timed_out: bool
    seconds: float
    max_rss_bytes: int
    stdout: str
    stderr: str


def _set_limits(limits: Limits) -> None:
    """In the child: the rlimits and the priority."""
    resource.setrlimit(resource.RLIMIT_AS, (limits.memory_bytes, limits.memory_bytes))
    cpu = int(limits.seconds) + 5
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 5))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    os.nice(limits.nice)


def _status(status: int) -> tuple[int | None, int | None]:
    if os.WIFSIGNALED(status):
        return None, os.WTERMSIG(status)
    return os.WEXITSTATUS(status), None


def _wait(pid: int, limits: Limits, start: float, kill: Any) -> tuple[int, int, bool]:
    """Wait for ``pid`` (``kill()`` it at the timeout): status, peak RSS bytes, timed out."""
    deadline = start + limits.seconds
    timed_out = False
    delay = 0.002
    while True:
        done, status, usage = os.wait4(pid, os.WNOHANG)
        if done:
            return status, usage.ru_maxrss * 1024, timed_out
        if not timed_out and time.monotonic() > deadline:
            timed_out = True
            kill()
        time.sleep(delay)
        delay = min(delay * 2, 0.05)


def _read(path: Path) -> str:
    return path.read_bytes().decode("utf-8", "replace") if path.exists() else ""


def run_exec(
    module: str, args: list[str], cwd: Path, env: dict[str, str], limits: Limits, io_dir: Path
) -> RunResult:
    """``python -m module args`` in a fresh process (see the module docstring)."""
    io_dir.mkdir(parents=True, exist_ok=True)
    out, err = io_dir / "stdout.txt", io_dir / "stderr.txt"
    usage_file = io_dir / "rusage.txt"
    usage_file.unlink(missing_ok=True)
    # The wrapper forks the command and reports the command's own peak RSS: a process's
    # ru_maxrss survives exec, so the directly spawned child would carry the peak of
    # whatever spawned it (pytest's hundreds of MiB), not the command's.
    wrapper = (
        "import os, resource, signal, sys\n"
        "mem, cpu, nice = (int(x) for x in sys.argv[1:4])\n"
        "pid = os.fork()\n"
        "if pid == 0:\n"
        "    resource.setrlimit(resource.RLIMIT_AS, (mem, mem))\n"
        "    resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 5))\n"
        "    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))\n"
        "    os.nice(nice)\n"
        "    os.execv(sys.argv[5], sys.argv[5:])\n"
        "_, status, usage = os.wait4(pid, 0)\n"
        "with open(sys.argv[4], 'w') as f:\n"
        "    f.write(str(usage.ru_maxrss))\n"
        "if os.WIFSIGNALED(status):\n"
        "    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))\n"
        "    signal.signal(os.WTERMSIG(status), signal.SIG_DFL)\n"
        "    os.kill(os.getpid(), os.WTERMSIG(status))\n"
        "os._exit(os.WEXITSTATUS(status))\n"
    )
    argv = [
        sys.executable,
        "-S",
        "-c",
        wrapper,
        str(limits.memory_bytes),
        str(int(limits.seconds) + 5),
        str(limits.nice),
        str(usage_file),
        sys.executable,
        "-m",
        module,
        *args,
    ]
    start = time.monotonic()
    with out.open("wb") as fo, err.open("wb") as fe:
        proc = subprocess.Popen(
            argv,
            cwd=cwd,
            env={**env, **_QUIET_THREADS},
            stdin=subprocess.DEVNULL,
            stdout=fo,
            stderr=fe,
            start_new_session=True,
        )
        status, rss, timed_out = _wait(proc.pid, limits, start, lambda: _kill_group(proc.pid))
        proc.returncode = 0  # reaped by wait4: keep Popen from waiting again
    code, sig = _status(status)
    try:  # the command's own peak, when the wrapper lived to report it
        rss = int(usage_file.read_text()) * 1024
    except (OSError, ValueError):
        pass
    return RunResult(code, sig, timed_out, time.monotonic() - start, rss, _read(out), _read(err))


def _kill_group(pid: int) -> None:
    """SIGKILL the child's process group (or the child, before it made its own group)."""
    for kill in (os.killpg, os.kill):
        try:
            kill(pid, signal.SIGKILL)
            return
        except ProcessLookupError:
            continue


# ---- the fork server ---------------------------------------------------------------------


class ForkServer:
    """A resident process that imported ``module`` and forks a child per ``run``.

    Thread-safe: one request at a time (use one server per worker thread). ``close()``
    (or the context manager) ends it.
    """

    def __init__(self, module: str, cwd: Path, env: dict[str, str], warm_up: str = "") -> None:
        self.module = module
        self._lock = threading.Lock()
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "benchmarks.fuzz.process", module, warm_up],
            cwd=cwd,
            env={**env, **_QUIET_THREADS},
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )

    def run(
        self, args: list[str], cwd: Path, env: dict[str, str], limits: Limits, io_dir: Path
    ) -> RunResult:
        """Run ``module.entry(args)`` (else ``main``) in a forked child with ``env`` and
        ``limits``."""
        io_dir.mkdir(parents=True, exist_ok=True)
        out, err = io_dir / "stdout.txt", io_dir / "stderr.txt"
        request = {
            "args": args,
            "cwd": str(cwd),
            "env": env,
            "seconds": limits.seconds,
            "memory_bytes": limits.memory_bytes,
            "nice": limits.nice,
            "stdout": str(out),
            "stderr": str(err),
        }
        with self._lock:
            assert self._proc.stdin is not None and self._proc.stdout is not None
            self._proc.stdin.write(json.dumps(request, allow_nan=False) + "\n")
            self._proc.stdin.flush()
            reply = self._proc.stdout.readline()
        if not reply:
            raise RuntimeError(f"fork server for {self.module} died")
        r = json.loads(reply)
        return RunResult(
            r["returncode"],
            r["signal"],
            r["timed_out"],
            r["seconds"],
            r["max_rss_bytes"],
            _read(out),
            _read(err),
        )

    def close(self) -> None:
        """End the server process."""
        if self._proc.stdin is not None:
            self._proc.stdin.close()
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()

    def __enter__(self) -> ForkServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _child(main: Any, request: dict[str, Any]) -> None:
    """In the forked child: limits, files, environment, then ``main(args)`` (the module's
    ``entry`` or ``main``); never returns."""
    code = 1
    try:
        _set_limits(Limits(request["seconds"], request["memory_bytes"], request["nice"]))
        os.setsid()
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)
        for fd, path in ((1, request["stdout"]), (2, request["stderr"])):
            f = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(f, fd)
            os.close(f)
        os.chdir(request["cwd"])
        os.environ.clear()
        os.environ.update({**request["env"], **_QUIET_THREADS})
        try:
            code = main(request["args"])
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
        except BaseException:  # noqa: BLE001 - reported like an uncaught exception
            import traceback

            traceback.print_exc()
            code = 1
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:  # noqa: BLE001, S110 - nothing left to report to
                pass
        os._exit(code if isinstance(code, int) else 1)


def _serve(module: str, warm_up: str) -> None:
    """The fork server's loop: one JSON request per stdin line, one JSON reply per line.

    ``warm_up`` (``"module:function"`` or empty) is called once first."""
    import importlib

    mod = importlib.import_module(module)
    main = getattr(mod, "entry", None) or mod.main  # a command's own exits (cli.run)
    if warm_up:
        where, name = warm_up.split(":")
        getattr(importlib.import_module(where), name)()
    replies = sys.stdout
    for line in sys.stdin:
        request = json.loads(line)
        start = time.monotonic()
        pid = os.fork()
        if pid == 0:
            _child(main, request)
        limits = Limits(request["seconds"], request["memory_bytes"], request["nice"])
        status, rss, timed_out = _wait(pid, limits, start, lambda p=pid: _kill_group(p))
        code, sig = _status(status)
        reply = {
            "returncode": code,
            "signal": sig,
            "timed_out": timed_out,
            "seconds": time.monotonic() - start,
            "max_rss_bytes": rss,
        }
        replies.write(json.dumps(reply, allow_nan=False) + "\n")
        replies.flush()


if __name__ == "__main__":
    _serve(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else "")
