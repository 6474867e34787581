"""Measure the C++ OMPL runner on a folder of OMPL.app problems and certify its paths.

``python -m benchmarks.measure_cpp --suite ../shared/benchmarks/omplapp --seeds 1,2,3
--cap 30 --out bench/omplapp_cpp`` runs every (problem, planner, seed), one process at a
time, seeds outermost so machine noise spreads over all planners; the time limit is the
cfg's, capped at ``--cap`` s. Every exact path is re-certified by our certificate
(``benchmarks.race.common.certify_path`` on ``geometry.omplapp_world.collision_world``,
OMPL's interpolation); a rejected motion is re-sampled densely (0.25 body-point spacing)
to tell a real collision from a sub-resolution graze. Outputs in ``--out``:
``runs.jsonl`` (one line per run, appended, so an interrupted measurement resumes),
``<problem>.log`` (OMPL's log format), ``arena.db`` (Planner Arena) and ``summary.md``
(solved/runs, median time with a 95 % bootstrap interval, median collision checks per
second of wall-clock and of CPU time (the shared machine's load shows in the gap),
certified/solved per planner).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.arena_db import build_database
from benchmarks.certify import certify_poses
from benchmarks.cpp_runner import CppRun, parse_run, run_planner
from benchmarks.ompl_log import write_log
from benchmarks.run_log import log_from_runs
from geometry.arguments import ArgumentParser
from geometry.collision import CollisionWorld
from geometry.omplapp_world import collision_world, load_scene

DEFAULT_PLANNERS = ("RRTConnect", "RRT", "KPIECE1", "BKPIECE1", "LBKPIECE1", "EST", "SBL")
DEFAULT_PLANNERS += ("PRM", "BiTRRT", "STRIDE", "PDST")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    ap = ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="../shared/benchmarks/omplapp", type=Path)
    ap.add_argument("--problems", default="", help="comma-separated cfg stems (default: all)")
    ap.add_argument("--planners", default=",".join(DEFAULT_PLANNERS))
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--cap", type=float, default=30.0, help="time limit cap (s)")
    ap.add_argument("--out", type=Path, default=Path("bench/omplapp_cpp"))
    return ap.parse_args(argv)


def certify_run(world: CollisionWorld, run: CppRun) -> dict[str, Any]:
    """Our certificate's verdict on a run's path (``benchmarks.certify.certify_poses``)."""
    assert run.path is not None
    return certify_poses(world, run.path)


def measure(args: argparse.Namespace) -> list[dict[str, Any]]:
    """Run what ``runs.jsonl`` does not hold yet; return every record."""
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    jsonl = out / "runs.jsonl"
    done = [json.loads(x) for x in jsonl.read_text().splitlines()] if jsonl.exists() else []
    seen = {(r["problem"], r["planner"], r["seed"]) for r in done}
    cfgs = sorted(Path(args.suite).glob("*.cfg"))
    if args.problems:
        wanted = set(args.problems.split(","))
        cfgs = [c for c in cfgs if c.stem in wanted]
    worlds: dict[str, CollisionWorld] = {}
    planners = [p for p in args.planners.split(",") if p]
    seeds = [int(s) for s in args.seeds.split(",") if s]
    todo = [(s, c, p) for s in seeds for c in cfgs for p in planners if (c.stem, p, s) not in seen]
    for i, (seed, cfg, planner) in enumerate(todo, start=1):
        scene = load_scene(cfg)
        limit = min(float(scene.problem.time_limit or args.cap), args.cap)
        run_dir = out / "runs" / cfg.stem / f"{planner}-{seed}"
        run = run_planner(cfg, planner, seed, run_dir, time_limit=limit)
        record: dict[str, Any] = {
            "problem": cfg.stem,
            "planner": planner,
            "seed": seed,
            "time_limit": limit,
            "run_dir": str(run_dir),
            **{
                k: run.result.get(k)
                for k in ("status", "solved", "time", "cpu_time", "collision_checks")
            },
        }
        if run.solved and run.path is not None:
            if cfg.stem not in worlds:
                worlds[cfg.stem] = collision_world(scene)
            record.update(certify_run(worlds[cfg.stem], run))
        done.append(record)
        with jsonl.open("a", encoding="utf-8") as fh:
            fh.write(json.dumps(record) + "\n")
        print(
            f"[{i}/{len(todo)}] {cfg.stem} {planner} seed {seed}: {record['status']} "
            f"{float(record['time'] or 0):.3f} s, certified {record.get('certified', '-')}",
            flush=True,
        )
    return done


def median_interval(values: list[float], seed: int = 0) -> tuple[float, float, float]:
    """Median and its 95 % percentile-bootstrap interval (scipy.stats.bootstrap)."""
    from scipy.stats import bootstrap

    v = np.asarray(values, dtype=np.float64)
    med = float(np.median(v))
    if len(v) < 2 or np.all(v == v[0]):
        return med, med, med
    res = bootstrap((v,), np.median, confidence_level=0.95, method="percentile", random_state=seed)
    return med, float(res.confidence_interval.low), float(res.confidence_interval.high)


def summary_table(records: list[dict[str, Any]]) -> str:
    """The markdown table: one row per (problem, planner)."""
    rows = [
        "| problem | planner | solved | median time s [95 % CI] | checks/s (median) "
        "| checks/CPU-s (median) | certified / solved | real collisions |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    keys = sorted({(r["problem"], r["planner"]) for r in records})
    for problem, planner in keys:
        rs = [r for r in records if (r["problem"], r["planner"]) == (problem, planner)]
        limit = max(r["time_limit"] for r in rs)
        times = [float(r["time"]) if r["solved"] else limit for r in rs]
        med, lo, hi = median_interval(times)
        rate = [r["collision_checks"] / r["time"] for r in rs if r["time"]]
        cpu = [r["collision_checks"] / r["cpu_time"] for r in rs if r.get("cpu_time")]
        solved = [r for r in rs if r["solved"]]
        cert = sum(bool(r.get("certified")) for r in solved)
        real = sum(int(r.get("real_collision_motions", 0)) > 0 for r in solved)
        timing = f"{med:.3f} [{lo:.3f}, {hi:.3f}]" + (" (unsolved = limit)" if med >= limit else "")
        rows.append(
            f"| {problem} | {planner} | {len(solved)}/{len(rs)} | {timing} | "
            f"{np.median(rate):,.0f} | {f'{np.median(cpu):,.0f}' if cpu else '–'} | "
            f"{cert}/{len(solved)} | {real} |"
        )
    return "\n".join(rows) + "\n"


def write_outputs(out: Path, records: list[dict[str, Any]]) -> None:
    """Per-problem OMPL logs, the Planner Arena database and summary.md."""
    logs = []
    for problem in sorted({r["problem"] for r in records}):
        rs = [r for r in records if r["problem"] == problem]
        runs = [parse_run(r["run_dir"]) for r in rs]
        verdicts = {(r["planner"], r["seed"]): r.get("certified") for r in rs}
        log = log_from_runs(problem, runs, certified=verdicts)
        write_log(out / f"{problem}.log", log)
        logs.append(log)
    build_database(out / "arena.db", logs)
    text = (
        "# C++ OMPL runner on the OMPL.app problems\n\n"
        f"Written {time.strftime('%Y-%m-%d %H:%M')}; unsolved runs count as the time limit "
        "in the medians.\n\n" + summary_table(records)
    )
    (out / "summary.md").write_text(text, encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    """Measure, then write the logs, the database and the summary."""
    args = parse_args(argv)
    records = measure(args)
    write_outputs(args.out, records)
    print(f"wrote {args.out / 'summary.md'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
