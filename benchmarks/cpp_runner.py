"""Drive the C++ OMPL runner: one process per (problem, planner, seed), results parsed.

``run_planner`` builds the runner when needed (``benchmarks.ompl_build``), runs it on an
OMPL.app ``.cfg`` and returns a ``CppRun``: the runner's ``result.json`` (solved, times
in s, collision checks, graph states, path length...) and its solution path as robot-
frame poses ``[x, y, z, qw, qx, qy, qz]`` (``geometry.omplapp.read_path_file``), ready
to be re-certified. A run that outlives its time limit by ``KILL_GRACE_S`` is killed and
reported as status "Killed". Bad input gives InputError with the runner's one-line
message.
"""

from __future__ import annotations

import json
import os
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from benchmarks.ompl_build import build_runner
from geometry.errors import InputError
from geometry.omplapp import read_path_file

Array = NDArray[np.float64]

#: seconds a run may exceed its time limit (setup, simplification, output) before a kill
KILL_GRACE_S = 60.0
#: the time limit used when neither the caller nor the cfg gives one (s)
DEFAULT_TIME_LIMIT_S = 10.0


@dataclass(frozen=True)
class CppRun:
    """One runner run: its outcome, measurements and (if any) path."""

    cfg: Path
    planner: str
    seed: int
    status: str
    solved: bool
    approximate: bool
    time_s: float
    collision_checks: int
    graph_states: int
    path: Array | None
    simplified_path: Array | None
    result: dict[str, Any]
    out_dir: Path

    @property
    def checks_per_second(self) -> float:
        """Collision checks per second of planning (0.0 for a run without time)."""
        return self.collision_checks / self.time_s if self.time_s > 0 else 0.0

    @property
    def path_length(self) -> float | None:
        """OMPL's length of the returned path (SE(3) distance sum), None without a path."""
        v = self.result.get("path_length")
        return None if v is None else float(v)


def _binary(binary: Path | None) -> Path:
    return Path(binary) if binary is not None else build_runner()


def _planning_args(
    binary: Path | None, cfg: str | os.PathLike[str], planner: str, seed: int, limit: float
) -> list[str]:
    """The runner's command line up to the mode options."""
    cfg_args = ["--cfg", str(cfg), "--planner", planner, "--seed", str(seed)]
    return [str(_binary(binary)), *cfg_args, "--time-limit", repr(float(limit))]


def _run(args: list[str], timeout_s: float) -> subprocess.CompletedProcess[str]:
    """Run the runner; InputError with its message when it refuses the input (exit 2)."""
    proc = subprocess.run(args, capture_output=True, text=True, timeout=timeout_s)
    if proc.returncode == 2:
        lines = proc.stderr.strip().splitlines() or ["exit code 2"]
        raise InputError(lines[-1].removeprefix("ompl_runner: "))
    if proc.returncode != 0:
        tail = (proc.stderr.strip().splitlines() or [f"exit code {proc.returncode}"])[-1]
        raise RuntimeError(f"ompl_runner failed (exit {proc.returncode}): {tail}")
    return proc


def run_planner(
    cfg: str | os.PathLike[str],
    planner: str,
    seed: int,
    out_dir: str | os.PathLike[str],
    time_limit: float | None = None,
    simplify: bool = False,
    binary: Path | None = None,
) -> CppRun:
    """Run ``planner`` once on ``cfg`` with OMPL's RNG seeded by ``seed`` (>= 1).

    ``time_limit`` (s) defaults to the cfg's ``[benchmark] time_limit``. Outputs go to
    ``out_dir`` (result.json, solution.path, simplified.path with ``simplify``).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for stale in ("result.json", "solution.path", "simplified.path"):
        (out / stale).unlink(missing_ok=True)
    limit = time_limit if time_limit is not None else _cfg_time_limit(Path(cfg))
    args = [*_planning_args(binary, cfg, planner, seed, limit), "--out", str(out)]
    if simplify:
        args.append("--simplify")
    try:
        _run(args, timeout_s=limit + KILL_GRACE_S)
    except subprocess.TimeoutExpired:
        return _killed(Path(cfg), planner, seed, limit, out)
    return parse_run(out, Path(cfg))


def _cfg_time_limit(cfg: Path) -> float:
    from geometry.omplapp import read_cfg

    limit = read_cfg(cfg).time_limit
    return DEFAULT_TIME_LIMIT_S if limit is None else float(limit)


def _killed(cfg: Path, planner: str, seed: int, limit: float, out: Path) -> CppRun:
    result = {"status": "Killed", "time": limit + KILL_GRACE_S, "time_limit": limit}
    return CppRun(cfg, planner, seed, "Killed", False, False, limit, 0, 0, None, None, result, out)


def parse_run(out_dir: str | os.PathLike[str], cfg: Path | None = None) -> CppRun:
    """Read a finished run's folder (result.json and its path files)."""
    out = Path(out_dir)
    try:
        result = json.loads((out / "result.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"{out / 'result.json'}: cannot read the run's result ({exc})") from exc

    def path_of(key: str) -> Array | None:
        name = result.get(key)
        return None if not name else read_path_file(out / name)

    return CppRun(
        cfg=Path(cfg) if cfg is not None else Path(result["cfg"]),
        planner=str(result["planner"]),
        seed=int(result["seed"]),
        status=str(result["status"]),
        solved=bool(result["solved"]),
        approximate=bool(result["approximate"]),
        time_s=float(result["time"]),
        collision_checks=int(result["collision_checks"]),
        graph_states=int(result["graph_states"]),
        path=path_of("path_file"),
        simplified_path=path_of("simplified_path_file"),
        result=result,
        out_dir=out,
    )


def describe_meshes(paths: list[str | os.PathLike[str]], binary: Path | None = None) -> list[dict]:
    """assimp's view of mesh files with OMPL.app's flags: per file, the mesh and vertex
    counts, the vertex mean (the robot centre) and the triangle and vertex boxes."""
    proc = _run([str(_binary(binary)), "--describe", *map(str, paths)], timeout_s=120)
    return [json.loads(line) for line in proc.stdout.splitlines() if line.strip()]


def check_path(
    cfg: str | os.PathLike[str], path_file: str | os.PathLike[str], binary: Path | None = None
) -> dict[str, Any]:
    """OMPL's own verdict on a ``.path``: invalid states and motions under the runner's
    FCL checker and discrete motion validator (counts and first indices, -1 for none)."""
    args = [str(_binary(binary)), "--cfg", str(cfg), "--check-path", str(path_file)]
    return json.loads(_run(args, timeout_s=300).stdout)


def write_benchmark_log(
    cfg: str | os.PathLike[str],
    planner: str,
    seed: int,
    log_file: str | os.PathLike[str],
    runs: int = 1,
    time_limit: float = 5.0,
    binary: Path | None = None,
) -> Path:
    """Run ``ompl::tools::Benchmark`` itself for ``runs`` runs and save its log file (the
    reference output of OMPL's log format)."""
    args = [
        *_planning_args(binary, cfg, planner, seed, time_limit),
        "--runs",
        str(runs),
        "--benchmark-log",
        str(log_file),
    ]
    _run(args, timeout_s=runs * (time_limit + KILL_GRACE_S))
    return Path(log_file)


__all__ = [
    "CppRun",
    "run_planner",
    "parse_run",
    "describe_meshes",
    "check_path",
    "write_benchmark_log",
]
