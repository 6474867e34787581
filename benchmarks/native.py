"""The native checks against the Python checks, side by side: the same searches, their time.

    python -m benchmarks.native [--seeds 1-20] [--omplapp ../shared/benchmarks/omplapp]
        [--problems cubicles,Home,Easy,Abstract,Twistycool] [--sm465 problems/sm465.toml]
        [--max-time 60] [--out bench/native]

Each problem is loaded twice, with the native modules (``geometry.collision.native``) on
and with them off (``SM465_NATIVE=0``); every seed then plans on both worlds in
alternating order in this one process (the machines are shared and noisy: the ratio is
measured side by side), as the suite plans (``benchmarks.suite.ours.run_ours``: the
scale-aware options, the cfg's time limit capped at ``--max-time``) or, for the SM-465,
as ``make plan`` plans its middle (release end to approach pose). Time: the process's CPU
time of the search to a certified path. The two runs of a seed must be the same search
(iterations, discrete checks, certificate queries and the path's bytes equal); any
difference is listed and the exit code is 1. Writes ``results.json`` (every run) and
``summary.md`` (medians with 95 % bootstrap intervals, the per-seed ratio on / off as a
geometric mean with its 95 % bootstrap interval, searches equal).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.race.cli import code_version, machine_info
from benchmarks.race.summary import median_interval
from geometry.arguments import ArgumentParser, parse_seeds
from geometry.collision import native
from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic

DEFAULT_PROBLEMS = ("cubicles", "Home", "Easy", "Abstract", "Twistycool")
#: what two runs of one seed must share to be the same search
SAME = ("iterations", "checks", "queries", "path")

Runner = Callable[[int], dict[str, Any]]


def omplapp_runner(cfg: Path, on: bool, max_time: float) -> Runner:
    """Seed -> one suite-style run of our planner on an OMPL.app cfg, in a world with the
    native checks ``on`` or off."""
    from benchmarks.suite.ours import run_ours
    from benchmarks.suite.worker import load_world
    from geometry.omplapp_world import load_scene

    scene = load_scene(cfg)
    with native.switched(on):
        world = load_world(scene)
    if (world.native_checker is not None) != on:
        state = "on" if on else "off"
        raise InputError(f"{cfg}: the native checks could not be turned {state}")
    limit = min(float(scene.problem.time_limit or 20.0), max_time)

    def run(seed: int) -> dict[str, Any]:
        r = run_ours(world, scene.problem, seed, limit)
        return _record(r["solved"], r["iterations"], r["counts"], r["path"])

    return run


def sm465_runner(problem_file: Path, on: bool, max_time: float) -> Runner:
    """Seed -> one run of the SM-465's middle search as ``make plan`` makes it."""
    from planner.pipeline import certify_options, prepare
    from planner.problem import load_problem
    from planner.rrt import solve

    with native.switched(on):
        st = prepare(load_problem(problem_file))
    target = st.approach if st.approach is not None else st.goal
    base = st.problem.planner

    def run(seed: int) -> dict[str, Any]:
        opts = replace(base, seed=seed, time_limit=min(base.time_limit, max_time))
        res = solve(st.world, st.space, st.plan_start, target, opts, certify=certify_options())
        return _record(res.solved, res.iterations, res.counts, res.path)

    return run


def _record(solved: bool, iterations: int, counts: dict[str, Any], path: Any) -> dict[str, Any]:
    return {
        "solved": bool(solved),
        "iterations": int(iterations),
        "checks": int(counts.get("discrete_checks", 0)),
        "queries": int(counts.get("clearance_queries", 0)),
        "path": None if path is None else np.asarray(path).tobytes().hex(),
    }


def race(runners: dict[str, Runner], seeds: list[int]) -> list[dict[str, Any]]:
    """Every seed on both runners ("on", "off"), alternating which goes first."""
    runs = []
    for i, seed in enumerate(seeds):
        for variant in ("on", "off") if i % 2 == 0 else ("off", "on"):
            t0 = time.process_time()
            rec = runners[variant](seed)
            rec.update(variant=variant, seed=seed, cpu_s=time.process_time() - t0)
            runs.append(rec)
    return runs


def paired_ratio(on: list[float], off: list[float], n_boot: int = 2000) -> tuple[float, ...]:
    """Geometric mean of the per-seed ratios on / off and its 95 % percentile-bootstrap
    interval (seeds resampled with replacement, fixed seed)."""
    logs = np.log(np.asarray(on) / np.asarray(off))
    rng = np.random.default_rng(0)
    boots = np.exp(logs[rng.integers(0, logs.size, size=(n_boot, logs.size))].mean(axis=1))
    lo, hi = np.quantile(boots, [0.025, 0.975])
    return float(np.exp(logs.mean())), float(lo), float(hi)


def summarize(results: dict[str, list[dict[str, Any]]], header: list[str]) -> tuple[str, int]:
    """summary.md's text and the number of seeds whose two runs differ."""
    lines = [*header, ""]
    lines.append(
        "| problem | seeds | CPU s on, median [95 % CI] | off | on / off per seed [95 % CI] "
        "| same search |"
    )
    lines.append("| --- | --- | --- | --- | --- | --- |")
    differing = 0
    notes = []
    for name, runs in results.items():
        by = {(r["seed"], r["variant"]): r for r in runs}
        seeds = sorted({r["seed"] for r in runs})
        same = [s for s in seeds if all(by[s, "on"][k] == by[s, "off"][k] for k in SAME)]
        for s in seeds:
            if s not in same:
                keys = [k for k in SAME if by[s, "on"][k] != by[s, "off"][k]]
                notes.append(f"- {name} seed {s}: {', '.join(keys)} differ")
        differing += len(seeds) - len(same)
        t_on = [by[s, "on"]["cpu_s"] for s in seeds]
        t_off = [by[s, "off"]["cpu_s"] for s in seeds]
        g, lo, hi = paired_ratio(t_on, t_off)
        cells = []
        for t in (t_on, t_off):
            a, b = median_interval(t)
            cells.append(f"{np.median(t):.3f} [{a:.3f}, {b:.3f}]")
        lines.append(
            f"| {name} | {len(seeds)} | {cells[0]} | {cells[1]} | **{g:.2f}** [{lo:.2f}, {hi:.2f}] "
            f"| {len(same)}/{len(seeds)} |"
        )
    lines += ["", *(notes or ["Every seed made the same search on both worlds."]), ""]
    return "\n".join(lines), differing


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The command line (one-line usage errors, exit 2)."""
    p = ArgumentParser(prog="benchmarks.native", description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="1-20")
    p.add_argument("--omplapp", type=Path, default=Path("../shared/benchmarks/omplapp"))
    p.add_argument("--problems", default=",".join(DEFAULT_PROBLEMS))
    p.add_argument("--sm465", type=Path, default=Path("problems/sm465.toml"))
    p.add_argument("--max-time", type=float, default=60.0)
    p.add_argument("--out", type=Path, default=Path("bench/native"))
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Run the comparison; 0 when every seed made the same search, 1 otherwise, 2 on bad
    input."""
    args = parse_args(argv)
    code, m = code_version(), machine_info()  # at the start: the code, the load
    try:
        seeds = parse_seeds(args.seeds)
        if not (args.max_time > 0 and math.isfinite(args.max_time)):
            raise InputError(f"--max-time: {args.max_time} is not a positive number of seconds")
        if native.load() is None:
            raise InputError(f"the native checks are {native.status()}: nothing to compare")
        names = [n for n in args.problems.split(",") if n]
        results: dict[str, list[dict[str, Any]]] = {}
        for name in names:
            if name == "sm465":
                make = lambda on: sm465_runner(args.sm465, on, args.max_time)  # noqa: E731
            else:
                cfg = args.omplapp / f"{name}.cfg"
                if not cfg.is_file():
                    raise InputError(f"--problems: {cfg} does not exist")
                make = lambda on, cfg=cfg: omplapp_runner(cfg, on, args.max_time)  # noqa: E731
            runners = {"on": make(True), "off": make(False)}
            results[name] = race(runners, seeds)
            print(f"{name}: {len(seeds)} seeds done", file=sys.stderr)
    except InputError as exc:
        print(f"benchmarks.native: error: {exc}", file=sys.stderr)
        return 2
    load_end = [round(v, 2) for v in os.getloadavg()]
    header = [
        "# Native checks against the Python checks",
        "",
        f"- date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; code: {code}",
        f"- machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}; load average "
        f"{[round(v, 2) for v in m['load_average_at_start'] or []]} at the start, "
        f"{load_end} at the end",
        f"- seeds: {args.seeds}; CPU time of the search to a certified path, on and off "
        "alternating in one process",
    ]
    text, differing = summarize(results, header)
    args.out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(args.out / "results.json", json.dumps(results, indent=1))
    write_text_atomic(args.out / "summary.md", text)
    print(text)
    return 1 if differing else 0


if __name__ == "__main__":
    sys.exit(main())
