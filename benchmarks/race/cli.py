"""``make bench``: our planner against six of OMPL's planners on one task, side by side.

    python -m benchmarks.race [--n 20] [--time-limit 60] [--out bench]
                            [--planners ours,ompl-rrtconnect,ompl-rrt,...]
                            [--seed-base 1] [--problem problems/sm465.toml]

Every planner gets the same task (:class:`benchmarks.race.common.BenchProblem`, read from the
pipeline's ``Setup``): the scene meshes and workbench, the bounds, the same start
(``plan_start``: the free end of the release or of its lift-off), the same goal (the
approach pose above the bench when the problem ends with a set-down) and the same
completion of its path (the exact start and the release before it, the set-down after it,
certified and charged to everyone's times).
Planners: ``ours``, ``ours-parallel`` (the OR-parallel race, not run by default) and
OMPL's RRTConnect, RRT, KPIECE1, BKPIECE1, LBKPIECE1 and PRM (:mod:`benchmarks.race.ompl_planners`).
Each seed runs every planner once, in turn, the order rotated by one place per seed; each
run is its own worker process (:mod:`benchmarks.race.worker`) with the per-run time limit.
Every path is re-certified afterwards with our certified motion check.

Outputs, written atomically into ``--out``: ``results.json`` (machine, date, config, one
record per run, rewritten after every run; at the end also the summary data: the best
OMPL planner per metric and the targets), ``problem.json``, ``summary.md`` (medians,
ranges, the best OMPL planner per metric, ratios ours / best, the issue's targets met or
not; :mod:`benchmarks.race.summary`), ``times.png`` (distributions), and ``paths/`` (each
run's raw and shortened path as ``path.csv`` files). Exit codes: 0 done (whatever the
results), 2 bad input.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.race.common import RUN_FIELDS, BenchProblem, empty_run, jsonable
from benchmarks.race.plot import write_outputs
from benchmarks.race.summary import OURS, PLANNERS, THEIRS
from geometry.arguments import ArgumentParser
from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic
from geometry.formats.jsonio import json_text

#: what runs unless ``--planners`` says otherwise: ours and every OMPL peer
DEFAULT_PLANNERS: tuple[str, ...] = ("ours", *THEIRS)
DEFAULT_PROBLEM = "problems/sm465.toml"
#: seconds a worker may take beyond the planning time limit (loading, shortening, certifying)
WORKER_MARGIN_S = 180.0


# ---------------------------------------------------------------------------------------
# options


def _planner_list(text: str) -> list[str]:
    names = [t.strip() for t in text.split(",") if t.strip()]
    bad = [n for n in names if n not in PLANNERS]
    if bad or not names:
        raise InputError(
            f"--planners: unknown planner(s) {', '.join(bad) or repr(text)}; "
            f"choose from {', '.join(PLANNERS)}"
        )
    return list(dict.fromkeys(names))


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse and validate the command line; raises InputError on a bad value."""
    ap = ArgumentParser(prog="python -m benchmarks.race", description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20, help="seeds per planner (default 20)")
    ap.add_argument("--time-limit", type=float, default=60.0, help="seconds per run (default 60)")
    ap.add_argument("--out", default="bench", help="output folder (default bench)")
    ap.add_argument(
        "--planners",
        default=",".join(DEFAULT_PLANNERS),
        help=f"comma-separated subset of {','.join(PLANNERS)} (default: all but ours-parallel)",
    )
    ap.add_argument("--seed-base", type=int, default=1, help="first seed (default 1)")
    ap.add_argument(
        "--problem", default=DEFAULT_PROBLEM, help=f"problem file (default {DEFAULT_PROBLEM})"
    )
    ap.add_argument(
        "--bench-problem",
        default=None,
        help="a ready problem.json (as this script writes) instead of --problem",
    )
    ap.add_argument(
        "--parallel-k",
        type=int,
        default=2,
        help="processes racing in the ours-parallel row (default 2)",
    )
    ap.add_argument(
        "--resummarize",
        action="store_true",
        help="run nothing: rewrite summary.md, times.png and the summary data of "
        "OUT/results.json from its runs",
    )
    ap.add_argument(
        "--memory-limit-gb",
        type=float,
        default=8.0,
        help="address-space cap of each run's worker, GiB (default 8; 0: none)",
    )
    args = ap.parse_args(argv)
    if not (math.isfinite(args.memory_limit_gb) and args.memory_limit_gb >= 0):
        raise InputError(f"--memory-limit-gb must be >= 0, got {args.memory_limit_gb}")
    if args.n < 1:
        raise InputError(f"--n must be >= 1, got {args.n}")
    if not (math.isfinite(args.time_limit) and args.time_limit > 0):
        raise InputError(f"--time-limit must be > 0, got {args.time_limit}")
    if args.seed_base < 1:
        raise InputError(
            f"--seed-base must be >= 1 (OMPL seeds are positive), got {args.seed_base}"
        )
    if args.parallel_k < 1:
        raise InputError(f"--parallel-k must be >= 1, got {args.parallel_k}")
    args.planners = _planner_list(args.planners)
    return args


def run_order(planners: list[str], n: int, seed_base: int) -> list[tuple[str, int]]:
    """The (planner, seed) sequence: each seed runs every planner once, ours spread among
    OMPL's; the order is rotated by one place per seed, so that over the seeds every
    planner runs at every place of the sequence (slow drifts of the machine's load fall
    on all of them alike)."""
    ours = [p for p in planners if p in OURS]
    theirs = [p for p in planners if p in THEIRS]
    per_seed = list(theirs)
    for i, p in enumerate(ours):
        per_seed.insert(round(i * (len(per_seed) + 1) / len(ours)), p)
    order = []
    for k in range(n):
        r = k % len(per_seed)
        order += [(p, seed_base + k) for p in per_seed[r:] + per_seed[:r]]
    return order


# ---------------------------------------------------------------------------------------
# the problem


def build_problem(problem_file: str) -> BenchProblem:
    """The shared problem of a planner problem file (scene, start, release, goal, bounds)."""
    from benchmarks.race.ours import bench_problem_from_file

    return bench_problem_from_file(problem_file)


# ---------------------------------------------------------------------------------------
# running


def launch(
    problem_json: Path,
    planner: str,
    seed: int,
    time_limit: float,
    out: Path,
    parallel_k: int,
    memory_limit_gb: float = 0.0,
) -> dict[str, Any]:
    """Run one (planner, seed) in a worker process and return its record (every field present)."""
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    result = runs_dir / f"{planner}-seed{seed}.json"
    log = runs_dir / f"{planner}-seed{seed}.log"
    result.unlink(missing_ok=True)
    cmd = [
        sys.executable,
        "-m",
        "benchmarks.race.worker",
        "--problem",
        str(problem_json),
        "--planner",
        planner,
        "--seed",
        str(seed),
        "--time-limit",
        str(time_limit),
        "--result",
        str(result),
    ]
    if memory_limit_gb > 0:
        cmd += ["--memory-limit-gb", str(memory_limit_gb)]
    env = dict(os.environ, SM465_BENCH_PARALLEL_K=str(parallel_k))
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = None
    t0 = time.perf_counter()
    error = None
    with open(log, "w", encoding="utf-8") as fh:
        try:
            proc = subprocess.run(
                cmd,
                stdout=fh,
                stderr=subprocess.STDOUT,
                env=env,
                timeout=time_limit + WORKER_MARGIN_S,
                check=False,
            )
            if proc.returncode != 0:
                error = f"worker exited with {proc.returncode} (see {log})"
        except subprocess.TimeoutExpired:
            error = f"worker killed after {time_limit + WORKER_MARGIN_S:.0f} s (see {log})"
    wall = time.perf_counter() - t0
    run = empty_run(planner, seed)
    if result.exists():
        run.update(json.loads(result.read_text(encoding="utf-8")))
    elif error is None:
        error = f"worker wrote no result (see {log})"
    if error and not run.get("error"):
        run["error"] = error
    run["process_wall_s"] = wall
    run["load_average_1min_before"] = load
    _write_paths(run, out)
    return run


def _write_paths(run: dict[str, Any], out: Path) -> None:
    """Move the run's paths out of the record into ``paths/*.csv`` (the path.csv format)."""
    from geometry.formats.path_csv import write_path

    files = {}
    for key in ("raw_path", "shortened_path"):
        poses = run.pop(key, None)
        if poses:
            name = f"paths/{run['planner']}-seed{run['seed']}-{key.split('_')[0]}.csv"
            write_path(out / name, np.asarray(poses, dtype=np.float64))
            files[key.split("_")[0]] = name
    run["path_files"] = files


def write_paths_sidecar(out: Path, problem: BenchProblem) -> None:
    """Write ``paths/plan.json`` so ``make verify PATH_FILE=OUT/paths/X.csv`` re-checks any
    benchmarked path on its own (reference point, release flag, moving body, scene)."""
    from geometry.formats.plan_json import Interpolation, Plan, write_plan

    side = Plan(
        scene=problem.scene,
        moving=problem.moving,
        interpolation=Interpolation(reference_point=tuple(problem.reference_point)),
        release_segment=bool(problem.release),
        extra={
            "note": "sidecar for scripts.verify, written by benchmarks.race (not a plan output)"
        },
    )
    write_plan(out / "paths" / "plan.json", side)


def progress_line(i: int, total: int, run: dict[str, Any]) -> str:
    """One line per finished run."""
    head = f"[{i:>3}/{total}] {run['planner']:<16} seed {run['seed']:<4}"
    if run.get("error"):
        return f"{head} ERROR {run['error']}"
    if not run["solved"]:
        return (
            f"{head} not solved (checks {run.get('checks')}, vertices {run.get('vertices')},"
            f" wall {run.get('process_wall_s', 0):.1f} s)"
        )
    tc = run.get("time_to_certified_s")
    cert = f"certified {tc:.2f} s" if tc is not None else "NOT certified"
    if run.get("shortened_certified") is False:
        cert += ", shortened NOT certified"
    return (
        f"{head} path {run['time_to_path_s']:.2f} s, {cert}, checks {run.get('checks')},"
        f" vertices {run.get('vertices')}, length {run.get('length_mm') or 0:.0f} ->"
        f" {run.get('shortened_length_mm') or 0:.0f} mm"
        f" (wall {run.get('process_wall_s', 0):.1f} s)"
    )


# ---------------------------------------------------------------------------------------
# machine, results


def machine_info() -> dict[str, Any]:
    """What ran the benchmark: host, CPU, cores, load, Python and library versions."""
    from importlib.metadata import PackageNotFoundError, version

    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = {}
    for pkg in ("ompl", "python-fcl", "coal", "numpy", "scipy", "trimesh"):
        try:
            versions[pkg] = version(pkg)
        except PackageNotFoundError:
            versions[pkg] = None
    try:
        load = list(os.getloadavg())
    except OSError:
        load = None
    return {
        "host": platform.node(),
        "platform": platform.platform(),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load_average_at_start": load,
        "python": platform.python_version(),
        "versions": versions,
    }


def code_version() -> str | None:
    """The git commit benchmarked (``+dirty`` with uncommitted changes to tracked files).

    Outside a git checkout (e.g. an exported snapshot) ``SM465_BENCH_COMMIT`` names it.
    """
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        return head + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return os.environ.get("SM465_BENCH_COMMIT")


def write_results(
    out: Path,
    machine: dict[str, Any],
    date: str,
    config: dict[str, Any],
    runs: list[dict[str, Any]],
    summary: dict[str, Any] | None = None,
) -> None:
    """Write ``results.json`` atomically (with the summary data once the runs are done)."""
    doc: dict[str, Any] = {"machine": machine, "date": date, "config": config, "runs": runs}
    if summary is not None:
        doc["summary"] = summary
    write_text_atomic(out / "results.json", json_text(doc, default=jsonable, indent=1) + "\n")


# ---------------------------------------------------------------------------------------
# main


def _load_problem(args: argparse.Namespace) -> BenchProblem:
    """The task of the run (from ``--bench-problem`` or ``--problem``); InputError when the
    OMPL rows are asked for without OMPL, or the problem is unusable."""
    if any(p in THEIRS for p in args.planners):
        from benchmarks.race.ompl_planners import ompl_available

        ok, why = ompl_available()
        if not ok:
            raise InputError(
                f"--planners: {why}; install the bench extra "
                "(pip install -e '.[bench]') or leave the OMPL rows out"
            )
    if not args.bench_problem:
        return build_problem(args.problem)
    try:
        return BenchProblem.load(args.bench_problem)
    except (OSError, ValueError, TypeError) as exc:
        raise InputError(f"--bench-problem {args.bench_problem}: {exc}") from None


def bench_config(args: argparse.Namespace, problem: BenchProblem) -> dict[str, Any]:
    """The run's configuration as data (``results.json``'s ``config``)."""
    from benchmarks.race.ompl_planners import OMPL_PLANNERS, RESOLUTION, TERMINATION, so3_weight

    return {
        "n": args.n,
        "time_limit_s": args.time_limit,
        "planners": args.planners,
        "seed_base": args.seed_base,
        "problem_file": None if args.bench_problem else args.problem,
        "bench_problem": args.bench_problem,
        "scene": problem.scene,
        "moving": problem.moving,
        "parallel_k": args.parallel_k,
        "memory_limit_gb": args.memory_limit_gb,
        "worker_margin_s": WORKER_MARGIN_S,
        "ompl": {
            "planners": {p: OMPL_PLANNERS[p] for p in args.planners if p in OMPL_PLANNERS},
            "settings": "each planner's own defaults (see each run's ompl_settings)",
            "termination": TERMINATION,
            "state_space": "SE3StateSpace (frame at the reference point)",
            "so3_weight": so3_weight(problem.radius),
            "state_validity_checking_resolution": RESOLUTION,
            "simplifier": "PathSimplifier.simplifyMax",
            "validity_checker": "CollisionWorld.is_free (python-fcl)",
        },
        "ours": _ours_config(),
        "code_version": code_version(),
        "problem": problem.to_json(),
        "run_fields": list(RUN_FIELDS),
    }


def resummarize(out: Path) -> None:
    """Rewrite the summary outputs of a finished benchmark from ``out/results.json``."""
    try:
        doc = json.loads((out / "results.json").read_text(encoding="utf-8"))
        machine, date, config, runs = doc["machine"], doc["date"], doc["config"], doc["runs"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputError(f"--resummarize: {out / 'results.json'}: {exc}") from None
    summary = write_outputs(out, runs, config, machine, date)
    write_results(out, machine, date, config, runs, summary)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; exit 0 when it ran, 2 on bad input."""
    try:
        args = parse_args(argv)
        if args.resummarize:
            resummarize(Path(args.out))
            print((Path(args.out) / "summary.md").read_text(encoding="utf-8"))
            return 0
        problem = _load_problem(args)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    _clear_previous(out)
    problem_json = out / "problem.json"
    write_text_atomic(problem_json, json_text(problem.to_json(), indent=1) + "\n")
    date = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    machine = machine_info()
    config = bench_config(args, problem)
    write_paths_sidecar(out, problem)
    order = run_order(args.planners, args.n, args.seed_base)
    print(
        f"bench: {len(order)} runs ({', '.join(args.planners)}; {args.n} seeds; "
        f"time limit {args.time_limit:g} s) -> {out}",
        flush=True,
    )
    runs: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    try:
        for i, (planner, seed) in enumerate(order, 1):
            run = launch(
                problem_json,
                planner,
                seed,
                args.time_limit,
                out,
                args.parallel_k,
                args.memory_limit_gb,
            )
            runs.append(run)
            write_results(out, machine, date, config, runs)
            print(progress_line(i, len(order), run), flush=True)
    except KeyboardInterrupt:
        print("bench: interrupted; writing what ran", file=sys.stderr)
    config["total_wall_s"] = time.perf_counter() - t0
    summary = write_outputs(out, runs, config, machine, date)
    write_results(out, machine, date, config, runs, summary)
    print((out / "summary.md").read_text(encoding="utf-8"))
    return 0


def _clear_previous(out: Path) -> None:
    """Remove a previous run's per-run files (``runs/``, ``paths/``) so none are mixed in."""
    for sub, patterns in (("runs", ("*-seed*.json", "*-seed*.log")), ("paths", ("*-seed*-*.csv",))):
        for pattern in patterns:
            for f in (out / sub).glob(pattern):
                f.unlink(missing_ok=True)


def _ours_config() -> dict[str, Any]:
    """Our planner's default options as data (empty when the planner is not importable)."""
    try:
        from benchmarks.race.ours import ours_config

        return ours_config()
    except Exception as exc:  # noqa: BLE001 - config is informational
        return {"error": f"{type(exc).__name__}: {exc}"}


if __name__ == "__main__":
    sys.exit(main())
