"""``make bench``: our planner against OMPL's RRTConnect and RRT on one problem, side by side.

    python -m scripts.bench [--n 20] [--time-limit 60] [--out bench]
                            [--planners ours,ours-parallel,ompl-rrtconnect,ompl-rrt]
                            [--seed-base 1] [--problem problems/sm465.toml]

Every planner gets the same problem (:class:`scripts.bench_common.BenchProblem`): the scene
meshes and workbench, the exact assembled start with our release segment (OMPL starts at
its free end), the goal pose and the bounds of the problem file. Runs alternate ours and
theirs seed by seed, each in its own worker process (:mod:`scripts.bench_worker`) with the
per-run time limit. Every path is re-certified afterwards with our certified motion check.

Outputs, written atomically into ``--out``: ``results.json`` (machine, date, config, one
record per run; rewritten after every run), ``problem.json``, ``summary.md`` (medians,
ranges, ratios ours/OMPL, the issue's targets met or not), ``times.png`` (time
distributions), and ``paths/`` (each run's raw and shortened path as ``path.csv`` files).
Exit codes: 0 done (whatever the results), 2 bad input.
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

from geometry.errors import InputError
from geometry.formats.atomic import atomic_path, write_text_atomic
from geometry.formats.jsonio import json_text
from scripts.bench_common import RUN_FIELDS, BenchProblem, empty_run, jsonable

PLANNERS: tuple[str, ...] = ("ours", "ours-parallel", "ompl-rrtconnect", "ompl-rrt")
OURS: tuple[str, ...] = ("ours", "ours-parallel")
THEIRS: tuple[str, ...] = ("ompl-rrtconnect", "ompl-rrt")
DEFAULT_PROBLEM = "problems/sm465.toml"
#: seconds a worker may take beyond the planning time limit (loading, shortening, certifying)
WORKER_MARGIN_S = 180.0
#: the issue's target: every one of our runs solved within this many seconds
SOLVE_WITHIN_S = 30.0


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
    ap = argparse.ArgumentParser(
        prog="python -m scripts.bench", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--n", type=int, default=20, help="seeds per planner (default 20)")
    ap.add_argument("--time-limit", type=float, default=60.0, help="seconds per run (default 60)")
    ap.add_argument("--out", default="bench", help="output folder (default bench)")
    ap.add_argument(
        "--planners",
        default=",".join(PLANNERS),
        help=f"comma-separated subset of {','.join(PLANNERS)}",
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
    args = ap.parse_args(argv)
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
    """The (planner, seed) sequence: ours and theirs alternate; odd seeds run in reverse order."""
    ours = [p for p in planners if p in OURS]
    theirs = [p for p in planners if p in THEIRS]
    per_seed: list[str] = []
    for i in range(max(len(ours), len(theirs))):
        per_seed += ours[i : i + 1] + theirs[i : i + 1]
    order = []
    for k in range(n):
        seq = per_seed if k % 2 == 0 else per_seed[::-1]
        order += [(p, seed_base + k) for p in seq]
    return order


# ---------------------------------------------------------------------------------------
# the problem


def build_problem(problem_file: str) -> BenchProblem:
    """The shared problem of a planner problem file (scene, start, release, goal, bounds)."""
    from scripts.bench_ours import bench_problem_from_file

    return bench_problem_from_file(problem_file)


# ---------------------------------------------------------------------------------------
# running


def launch(
    problem_json: Path, planner: str, seed: int, time_limit: float, out: Path, parallel_k: int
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
        "scripts.bench_worker",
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
        extra={"note": "sidecar for scripts.verify, written by scripts.bench (not a plan output)"},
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
) -> None:
    """Write ``results.json`` atomically."""
    doc = {"machine": machine, "date": date, "config": config, "runs": runs}
    write_text_atomic(out / "results.json", json_text(doc, default=jsonable, indent=1) + "\n")


# ---------------------------------------------------------------------------------------
# summary


def _times(runs: list[dict[str, Any]], key: str) -> list[float]:
    """Times with unsolved / uncertified runs as +inf (so medians count them as slow)."""
    return [float(r[key]) if r.get(key) is not None else math.inf for r in runs]


def _values(runs: list[dict[str, Any]], key: str) -> list[float]:
    """Values of solved runs only."""
    return [float(r[key]) for r in runs if r.get("solved") and r.get(key) is not None]


def _median(vals: list[float]) -> float | None:
    if not vals:
        return None
    if all(map(math.isfinite, vals)):
        return float(np.median(np.asarray(vals)))
    return _inf_median(vals)


def _inf_median(vals: list[float]) -> float:
    s = sorted(vals)
    n = len(s)
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def ratio_interval(
    ours: list[float], theirs: list[float], n_boot: int = 2000, seed: int = 0
) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of median(ours) / median(theirs).

    Both samples are resampled with replacement, independently, ``n_boot`` times (fixed
    ``seed``: the same runs give the same interval). Unsolved runs (+inf) stay in the
    samples, as in the medians; a resample whose ratio is not finite counts as +inf.
    """
    a = np.asarray(ours, dtype=np.float64)
    b = np.asarray(theirs, dtype=np.float64)
    if a.size == 0 or b.size == 0:
        raise ValueError("ratio_interval needs two non-empty samples")
    rng = np.random.default_rng(seed)
    ia = rng.integers(0, a.size, size=(n_boot, a.size))
    ib = rng.integers(0, b.size, size=(n_boot, b.size))
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.median(a[ia], axis=1) / np.median(b[ib], axis=1)
    r = np.where(np.isfinite(r), r, np.inf)
    # order statistics, no interpolation (an interpolation between inf and inf is nan)
    lo = np.quantile(r, 0.025, method="lower")
    hi = np.quantile(r, 0.975, method="higher")
    return float(lo), float(hi)


def _fmt(v: float | None, digits: int = 2, limit: float | None = None) -> str:
    if v is None:
        return "–"
    if math.isinf(v):
        return f"> {limit:g}" if limit is not None else "∞"
    if abs(v) >= 1000:
        return f"{v:,.0f}"
    return f"{v:.{digits}f}"


def _cell(vals: list[float], digits: int = 2, limit: float | None = None) -> str:
    if not vals:
        return "–"
    med = _median(vals)
    lo, hi = min(vals), max(vals)
    return f"{_fmt(med, digits, limit)} ({_fmt(lo, digits, limit)}–{_fmt(hi, digits, limit)})"


METRICS: tuple[tuple[str, str, str, int], ...] = (
    # (key, label, kind: "time" counts failures as inf, "value" solved runs only, digits)
    ("time_to_path_s", "time to first path (s)", "time", 2),
    ("time_to_certified_s", "time to certified path (s)", "time", 2),
    ("checks", "discrete checks", "value", 0),
    ("vertices", "tree vertices", "value", 0),
    ("first_path_length_mm", "path length, first found (mm)", "value", 0),
    ("length_mm", "path length, raw (mm)", "value", 0),
    ("rotation_deg", "rotation, raw (deg)", "value", 0),
    ("shortened_length_mm", "path length, shortened (mm)", "value", 0),
    ("shortened_rotation_deg", "rotation, shortened (deg)", "value", 0),
    ("min_clearance_mm", "min clearance, raw path (mm)", "value", 3),
)


def summarize(
    runs: list[dict[str, Any]], config: dict[str, Any], machine: dict[str, Any], date: str
) -> tuple[str, dict[str, Any]]:
    """Return the Markdown summary and the targets as data."""
    limit = float(config["time_limit_s"])
    planners = [p for p in PLANNERS if any(r["planner"] == p for r in runs)]
    by = {p: [r for r in runs if r["planner"] == p] for p in planners}
    theirs = [p for p in planners if p in THEIRS]
    ours = [p for p in planners if p in OURS]

    def med(p: str, key: str, kind: str) -> float | None:
        vals = _times(by[p], key) if kind == "time" else _values(by[p], key)
        return _median(vals)

    def best_theirs(key: str, kind: str) -> tuple[str | None, float | None]:
        best: tuple[str | None, float | None] = (None, None)
        for p in theirs:
            m = med(p, key, kind)
            if m is not None and (best[1] is None or m < best[1]):
                best = (p, m)
        return best

    cols = planners + [f"{p} / best OMPL" for p in ours if theirs]
    lines = [
        "# Benchmark: ours vs OMPL",
        "",
        f"- date: {date}",
        f"- machine: {machine.get('cpu')} ({machine.get('cores')} cores, host "
        f"{machine.get('host')}, load at start {machine.get('load_average_at_start')})",
        f"- seeds: {config['n']} per planner from {config['seed_base']}; time limit "
        f"{limit:g} s per run; runs alternate ours and OMPL",
        f"- problem: {config.get('problem_file') or config.get('bench_problem')}; moving "
        f"{config.get('moving')}; OMPL starts at the release segment's free end",
        f"- code: {config.get('code_version')}",
    ]
    loads = [
        r["load_average_1min_before"] for r in runs if r.get("load_average_1min_before") is not None
    ]
    if loads:
        lines.append(
            f"- machine load (1-min load average before each run, "
            f"{machine.get('cores')} cores): median {np.median(loads):.2f}, range "
            f"{min(loads):.2f}–{max(loads):.2f} (a shared machine: a load above the "
            "core count slows every planner, the 2-process race most)"
        )
    lines += [
        "",
        "Cells: median (min–max). Times count unsolved/uncertified runs as the time limit "
        "exceeded (`> T`); other metrics are over solved runs. The ratio columns divide our "
        "median by the better OMPL planner's median for that metric (for time to certified "
        "path: by OMPL's time to *any* path, as the target says).",
        "",
        "| metric | " + " | ".join(cols) + " |",
        "| --- | " + " | ".join("---" for _ in cols) + " |",
    ]
    counts = {p: sum(1 for r in by[p] if r.get("solved")) for p in planners}
    lines.append(
        "| solved | "
        + " | ".join([f"{counts[p]}/{len(by[p])}" for p in planners] + ["" for p in ours if theirs])
        + " |"
    )
    cert = {p: sum(1 for r in by[p] if r.get("certified")) for p in planners}
    lines.append(
        "| certified (raw path) | "
        + " | ".join([f"{cert[p]}/{counts[p]}" for p in planners] + ["" for p in ours if theirs])
        + " |"
    )
    scert = {p: sum(1 for r in by[p] if r.get("shortened_certified")) for p in planners}
    lines.append(
        "| certified (shortened path) | "
        + " | ".join([f"{scert[p]}/{counts[p]}" for p in planners] + ["" for p in ours if theirs])
        + " |"
    )
    for key, label, kind, digits in METRICS:
        row = []
        for p in planners:
            vals = _times(by[p], key) if kind == "time" else _values(by[p], key)
            row.append(_cell(vals, digits, limit if kind == "time" else None))
        ref_key = "time_to_path_s" if key == "time_to_certified_s" else key
        bp, bm = best_theirs(ref_key, kind)
        for p in ours:
            if not theirs:
                continue
            m = med(p, key, kind)
            if m is None or bm is None or bm == 0 or math.isinf(bm):
                row.append("–")
            else:
                row.append(f"{m / bm:.2f}× ({bp})" if math.isfinite(m) else f"∞ ({bp})")
        lines.append(f"| {label} | " + " | ".join(row) + " |")

    targets = _targets(by, ours, theirs, config)
    lines += [
        "",
        "## Targets (issue 6)",
        "",
        "| target | row | result | met |",
        "| --- | --- | --- | --- |",
    ]
    for t in targets:
        lines.append(
            f"| {t['target']} | {t['planner']} | {t['result']} | "
            f"{'yes' if t['met'] else 'no' if t['met'] is not None else 'n/a'} |"
        )
    fails = []
    for p in planners:
        bad = [r for r in by[p] if r.get("solved") and not r.get("certified")]
        sbad = [r for r in by[p] if r.get("solved") and r.get("shortened_certified") is False]
        fails.append(
            f"- {p}: {len(bad)}/{counts[p]} raw paths and {len(sbad)}/{counts[p]} "
            "shortened paths fail our certified check"
        )
        for r in sorted({id(x): x for x in bad + sbad}.values(), key=lambda x: x["seed"]):
            for g in (r.get("grazing") or []) + (r.get("shortened_grazing") or []):
                vol = g.get("max_intersection_volume_mm3")
                depth = g.get("depth_estimate_mm")
                which = "shortened" if g in (r.get("shortened_grazing") or []) else "raw"
                spacing = g.get("sample_spacing_mm", 0.0)
                length = g.get("colliding_length_mm", (g.get("colliding_samples") or 0) * spacing)
                fails.append(
                    f"  - seed {r['seed']}, {which} path, segment {g['segment']}: in collision "
                    f"over ≈ {length:.2f} mm of body-point motion ({g.get('colliding_samples')}"
                    f" of {g.get('samples')} samples at {spacing:.2f} mm; first to last "
                    f"{g.get('colliding_stretch_mm', 0):.2f} mm)"
                    + (
                        f", into {', '.join(g['colliding_bodies'])}"
                        if g.get("colliding_bodies")
                        else ""
                    )
                    + (f", max intersection volume {vol:.3g} mm³" if vol is not None else "")
                    + (f", depth ≈ {depth:.3f} mm" if depth is not None else "")
                )
    errors = [r for r in runs if r.get("error")]
    lines += ["", "## Certification failures", "", *fails]
    if errors:
        lines += ["", "## Errors", ""] + [
            f"- {r['planner']} seed {r['seed']}: {r['error']}" for r in errors
        ]
    lines += [
        "",
        "How certified: every path (ours and OMPL's, raw and shortened) is re-checked "
        "segment by segment with `CollisionWorld.motion_is_free` (the certified, "
        "tunnelling-free check); the first segment, the release out of the touching "
        "start, is validated by `find_release` (zero intersection volume) instead. OMPL "
        "plans the pose of a frame at the body's reference point, so its interpolation "
        "is exactly the one certified. For OMPL, time to certified path = time to path + "
        "certification time, when the raw path passes.",
        "",
        "Setup: each run is a fresh worker process; loading the world, the release "
        "search and goal resolution happen before the clock starts, for every planner. "
        "Ours plans from the release's free end to the problem's approach pose above "
        "the goal and appends the certified set-down (its own design); OMPL plans to the "
        "goal pose itself. `ours-parallel` forks k workers (seeds s, s + 100003, ...); "
        "its time to certified path is race wall time including the forks, its time to "
        "first path the winner's own. Checks: discrete pose checks while planning (for "
        "OMPL, state validity calls during the solve). Lengths: 'first found' is the "
        "tree path as first found; 'raw' is what the planner returns before shortening "
        "(ours: greedily pre-smoothed while certifying lazily; OMPL: the same as first "
        "found); 'shortened' is after our shortcutting / OMPL's simplifyMax.",
        "",
    ]
    return "\n".join(lines), {"targets": targets}


def _targets(
    by: dict[str, list[dict[str, Any]]], ours: list[str], theirs: list[str], config: dict[str, Any]
) -> list[dict[str, Any]]:
    """The issue's four targets, evaluated for each of our rows."""
    out: list[dict[str, Any]] = []
    best_t = None
    best_p = None
    for p in theirs:
        m = _median(_times(by[p], "time_to_path_s"))
        if m is not None and (best_t is None or m < best_t):
            best_t, best_p = m, p
    best_len = None
    for p in theirs:
        m = _median(_values(by[p], "shortened_length_mm"))
        if m is not None and (best_len is None or m < best_len):
            best_len = m
    n = config["n"]
    for p in ours:
        mt = _median(_times(by[p], "time_to_certified_s"))
        if best_t is not None and mt is not None:
            met = bool(math.isfinite(mt) and (math.isinf(best_t) or mt <= 0.5 * best_t))
            res = (
                f"median {_fmt(mt, 2, config['time_limit_s'])} s vs 0.5 × "
                f"{_fmt(best_t, 2, config['time_limit_s'])} s ({best_p})"
            )
            if math.isfinite(mt) and math.isfinite(best_t) and best_t > 0:
                lo, hi = ratio_interval(
                    _times(by[p], "time_to_certified_s"), _times(by[best_p], "time_to_path_s")
                )
                res += f"; ratio {mt / best_t:.2f}× (95 % bootstrap interval {lo:.2f}–{hi:.2f}×)"
        else:
            met, res = None, "no OMPL rows"
        out.append(
            {
                "target": "median time to certified path ≤ 0.5× faster OMPL median time "
                "to any path",
                "planner": p,
                "result": res,
                "met": met,
            }
        )
        within = sum(
            1
            for r in by[p]
            if r.get("time_to_certified_s") is not None
            and r["time_to_certified_s"] <= SOLVE_WITHIN_S
        )
        out.append(
            {
                "target": f"{n}/{n} solved within {SOLVE_WITHIN_S:g} s",
                "planner": p,
                "result": f"{within}/{len(by[p])}",
                "met": within == len(by[p]) == n,
            }
        )
        bad = sum(1 for r in by[p] if r.get("solved") and not r.get("certified"))
        sbad = sum(1 for r in by[p] if r.get("solved") and r.get("shortened_certified") is False)
        out.append(
            {
                "target": "0 paths fail certification",
                "planner": p,
                "result": f"{bad} raw, {sbad} shortened",
                "met": bad == 0 and sbad == 0,
            }
        )
        ml = _median(_values(by[p], "shortened_length_mm"))
        if best_len is not None and ml is not None:
            out.append(
                {
                    "target": "shortened length ≤ OMPL simplifyMax median",
                    "planner": p,
                    "result": f"{ml:.0f} mm vs {best_len:.0f} mm",
                    "met": ml <= best_len,
                }
            )
        else:
            out.append(
                {
                    "target": "shortened length ≤ OMPL simplifyMax median",
                    "planner": p,
                    "result": "–",
                    "met": None,
                }
            )
    return out


def plot_times(runs: list[dict[str, Any]], dest: Path, time_limit: float) -> None:
    """Write a strip/box plot of time to path and time to certified path per planner."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    planners = [p for p in PLANNERS if any(r["planner"] == p for r in runs)]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    for ax, key, title in (
        (axes[0], "time_to_path_s", "time to first path"),
        (axes[1], "time_to_certified_s", "time to certified path"),
    ):
        data = []
        for j, p in enumerate(planners):
            vals = [r.get(key) for r in runs if r["planner"] == p]
            ok = [float(v) for v in vals if v is not None]
            miss = len(vals) - len(ok)
            data.append(ok if ok else [np.nan])
            rng = np.random.default_rng(j)
            ax.scatter(j + 1 + rng.uniform(-0.12, 0.12, len(ok)), ok, s=14, alpha=0.7, zorder=3)
            if miss:
                ax.scatter(
                    [j + 1] * miss,
                    [time_limit] * miss,
                    marker="x",
                    color="red",
                    zorder=4,
                    label="not solved / not certified" if j == 0 else None,
                )
                ax.annotate(f"{miss}×", (j + 1.15, time_limit), color="red", fontsize=8)
        ax.boxplot(data, showfliers=False)
        ax.set_xticks(range(1, len(planners) + 1), planners, rotation=15)
        ax.axhline(time_limit, color="red", lw=0.8, ls="--")
        ax.set_yscale("log")
        ax.set_title(title)
        ax.grid(True, which="both", axis="y", alpha=0.3)
    axes[0].set_ylabel("seconds (log)")
    fig.suptitle("Time distributions per planner (red ×: none within the time limit)")
    fig.tight_layout()
    with atomic_path(dest) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def write_outputs(
    out: Path,
    runs: list[dict[str, Any]],
    config: dict[str, Any],
    machine: dict[str, Any],
    date: str,
) -> dict[str, Any]:
    """Write summary.md and times.png; return the targets."""
    text, targets = summarize(runs, config, machine, date)
    write_text_atomic(out / "summary.md", text)
    plot_times(runs, out / "times.png", float(config["time_limit_s"]))
    return targets


# ---------------------------------------------------------------------------------------
# main


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; exit 0 when it ran, 2 on bad input."""
    try:
        args = parse_args(argv)
        if "ompl-rrtconnect" in args.planners or "ompl-rrt" in args.planners:
            from scripts.bench_ompl import ompl_available

            ok, why = ompl_available()
            if not ok:
                raise InputError(
                    f"--planners: {why}; install the bench extra "
                    "(pip install -e '.[bench]') or leave the OMPL rows out"
                )
        out = Path(args.out)
        if args.bench_problem:
            problem = BenchProblem.load(args.bench_problem)
        else:
            problem = build_problem(args.problem)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    _clear_previous(out)
    problem_json = out / "problem.json"
    write_text_atomic(problem_json, json_text(problem.to_json(), indent=1) + "\n")
    from scripts.bench_ompl import GOAL_BIAS, RESOLUTION, so3_weight

    date = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    machine = machine_info()
    config = {
        "n": args.n,
        "time_limit_s": args.time_limit,
        "planners": args.planners,
        "seed_base": args.seed_base,
        "problem_file": None if args.bench_problem else args.problem,
        "bench_problem": args.bench_problem,
        "scene": problem.scene,
        "moving": problem.moving,
        "parallel_k": args.parallel_k,
        "ompl": {
            "state_space": "SE3StateSpace (frame at the reference point)",
            "so3_weight": so3_weight(problem.radius),
            "state_validity_checking_resolution": RESOLUTION,
            "rrt_goal_bias": GOAL_BIAS,
            "simplifier": "PathSimplifier.simplifyMax",
            "validity_checker": "CollisionWorld.is_free (python-fcl)",
        },
        "ours": _ours_config(),
        "code_version": code_version(),
        "problem": problem.to_json(),
        "run_fields": list(RUN_FIELDS),
    }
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
            run = launch(problem_json, planner, seed, args.time_limit, out, args.parallel_k)
            runs.append(run)
            write_results(out, machine, date, config, runs)
            print(progress_line(i, len(order), run), flush=True)
    except KeyboardInterrupt:
        print("bench: interrupted; writing what ran", file=sys.stderr)
    config["total_wall_s"] = time.perf_counter() - t0
    write_results(out, machine, date, config, runs)
    targets = write_outputs(out, runs, config, machine, date)
    print((out / "summary.md").read_text(encoding="utf-8"))
    del targets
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
        from scripts.bench_ours import ours_config

        return ours_config()
    except Exception as exc:  # noqa: BLE001 - config is informational
        return {"error": f"{type(exc).__name__}: {exc}"}


if __name__ == "__main__":
    sys.exit(main())
