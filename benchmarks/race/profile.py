"""Where the planning time goes: collision-library calls versus Python overhead.

    python -m benchmarks.race.profile [--problem problems/sm465.toml] [--seeds 1,2,3]
                                    [--planners ours,ompl-rrt] [--time-limit 60]
                                    [--out bench/profile.json]

For each (planner, seed) the planning call runs once under a timer that wraps every
python-fcl ``collide``/``distance`` call and every coal collision/distance call, and once
under ``cProfile`` (to name the Python functions that cost most; its overhead would
distort the split, so the two are separate runs). The split reported:
time inside the collision libraries, and everything else (our Python: pose maths,
interpolation, nearest neighbours, bookkeeping; for OMPL also its C++ planner and the
Python validity callback around the collision call). OMPL rows run in subprocesses (one
seed per process; the nanobind leak report is avoided with ``os._exit``).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import sys
import time
from collections import defaultdict
from typing import Any

from geometry.arguments import ArgumentParser
from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic
from geometry.formats.jsonio import json_text


class _Timed:
    """A callable wrapper adding its wall time to ``acc[key]`` and counting calls."""

    def __init__(self, fn: Any, key: str, acc: dict[str, float], calls: dict[str, int]) -> None:
        self.fn, self.key, self.acc, self.calls = fn, key, acc, calls

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        t = time.perf_counter()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.acc[self.key] += time.perf_counter() - t
            self.calls[self.key] += 1


class _FclProxy:
    """Stands in for the ``fcl`` module inside ``geometry.collision.world`` with timed queries."""

    def __init__(self, real: Any, acc: dict[str, float], calls: dict[str, int]) -> None:
        self._real = real
        self.collide = _Timed(real.collide, "fcl.collide", acc, calls)
        self.distance = _Timed(real.distance, "fcl.distance", acc, calls)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._real, name)


def instrument(world: Any) -> tuple[dict[str, float], dict[str, int]]:
    """Time every collision-library call of ``world`` (python-fcl and its coal backend)."""
    import geometry.collision.certificate as certify
    import geometry.collision.world as collision

    acc: dict[str, float] = defaultdict(float)
    calls: dict[str, int] = defaultdict(int)
    real = getattr(collision.fcl, "_real", collision.fcl)
    collision.fcl = _FclProxy(real, acc, calls)
    if hasattr(certify, "fcl"):
        certify.fcl = collision.fcl
    backend = world.backend
    pairs = getattr(backend, "_pairs", None)
    if pairs is not None:
        backend._pairs = [
            (_Timed(c, "coal.collide", acc, calls), _Timed(d, "coal.distance", acc, calls))
            for c, d in pairs
        ]
    return acc, calls


def uninstrument() -> None:
    """Undo :func:`instrument`'s module patch (coal wrappers die with their world)."""
    import geometry.collision.certificate as certify
    import geometry.collision.world as collision

    collision.fcl = getattr(collision.fcl, "_real", collision.fcl)
    if hasattr(certify, "fcl"):
        certify.fcl = collision.fcl


def _top(prof: cProfile.Profile, n: int) -> list[dict[str, Any]]:
    st = pstats.Stats(prof, stream=io.StringIO())
    rows = []
    for (file, line, fn), (_cc, nc, tt, ct, _callers) in st.stats.items():  # type: ignore[attr-defined]
        rows.append(
            {
                "function": f"{os.path.relpath(file) if file.startswith('/') else file}"
                f":{line}({fn})",
                "calls": nc,
                "self_s": tt,
                "cumulative_s": ct,
            }
        )
    rows.sort(key=lambda r: r["self_s"], reverse=True)
    return rows[:n]


def _split(total: float, acc: dict[str, float], calls: dict[str, int]) -> dict[str, Any]:
    lib = sum(acc.values())
    return {
        "total_s": total,
        "collision_library_s": lib,
        "other_s": total - lib,
        "collision_fraction": lib / total if total > 0 else None,
        "library_calls": dict(calls),
        "library_s": dict(acc),
        "us_per_library_call": {k: 1e6 * acc[k] / calls[k] for k in calls if calls[k]},
    }


def profile_ours(problem_file: str, seed: int, time_limit: float, top: int) -> dict[str, Any]:
    """Profile our planner's search (``planner.rrt.solve``) on the problem, for one seed."""
    from benchmarks.race.ours import _prepare
    from planner.rrt import solve

    out: dict[str, Any] = {"planner": "ours", "seed": seed}
    setup = _prepare(problem_file, seed=seed, time_limit=time_limit)
    target = setup.approach if setup.approach is not None else setup.goal
    acc, calls = instrument(setup.world)
    t0 = time.perf_counter()
    res = solve(setup.world, setup.space, setup.plan_start, target, setup.problem.planner)
    total = time.perf_counter() - t0
    out.update(
        solved=res.solved,
        time_to_path_s=res.time_to_path_s,
        time_to_certified_s=res.time_to_certified_s,
        counts=res.counts,
        timed=_split(total, acc, calls),
    )
    uninstrument()
    setup = _prepare(problem_file, seed=seed, time_limit=time_limit)
    prof = cProfile.Profile()
    prof.enable()
    solve(setup.world, setup.space, setup.plan_start, target, setup.problem.planner)
    prof.disable()
    out["cprofile_top"] = _top(prof, top)
    return out


def profile_ompl(
    problem_file: str, planner: str, seed: int, time_limit: float, top: int, mode: str
) -> dict[str, Any]:
    """Profile one OMPL peer solve: ``mode`` "timed" (collision calls timed) or "cprofile".

    OMPL can be seeded once per process only, so each mode runs in its own process.
    """
    from benchmarks.race.common import load_world
    from benchmarks.race.ompl_planners import run_ompl
    from benchmarks.race.ours import bench_problem_from_file

    problem = bench_problem_from_file(problem_file)
    world = load_world(problem)
    acc, calls = instrument(world) if mode == "timed" else ({}, {})
    at_solve: dict[str, Any] = {}
    prof = cProfile.Profile()

    def snapshot() -> None:
        prof.disable()
        at_solve.update(acc=dict(acc), calls=dict(calls))

    if mode == "cprofile":
        prof.enable()
    run = run_ompl(problem, world, planner, seed, time_limit, after_solve=snapshot)
    out: dict[str, Any] = {
        "planner": planner,
        "seed": seed,
        "solved": run["solved"],
        "time_to_path_s": run.get("time_to_path_s"),
        "checks": run["checks"],
    }
    if mode == "timed":
        # Only the solve counts: the timers are read when it returns (before simplifying).
        t = run.get("time_to_path_s") or time_limit
        out["timed"] = _split(t, at_solve["acc"], at_solve["calls"])
    else:
        out["cprofile_top"] = _top(prof, top)
    return out


def _in_subprocess(args: argparse.Namespace, planner: str, seed: int, mode: str) -> dict[str, Any]:
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        dest = os.path.join(tmp, "row.json")
        cmd = [
            sys.executable,
            "-m",
            "benchmarks.race.profile",
            "--problem",
            args.problem,
            "--time-limit",
            str(args.time_limit),
            "--top",
            str(args.top),
            "--one",
            f"{planner}:{seed}:{mode}",
            "--out",
            dest,
        ]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0 or not os.path.exists(dest):
            raise RuntimeError(f"profiling {planner} seed {seed} failed: {proc.stderr[-2000:]}")
        with open(dest, encoding="utf-8") as fh:
            return json.load(fh)


def main(argv: list[str] | None = None) -> int:
    """Profile the requested rows; print a short table and write the JSON."""
    ap = ArgumentParser(
        prog="python -m benchmarks.race.profile", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--problem", default="problems/sm465.toml")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--planners", default="ours,ompl-rrt")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--top", type=int, default=15)
    ap.add_argument("--out", default="bench/profile.json")
    ap.add_argument("--one", default=None, help=argparse.SUPPRESS)  # planner:seed:mode
    args = ap.parse_args(argv)
    if args.one:
        planner, seed_s, mode = args.one.split(":")
        row = profile_ompl(args.problem, planner, int(seed_s), args.time_limit, args.top, mode)
        write_text_atomic(args.out, json_text(row, default=str))
        return 0
    try:
        seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    except ValueError:
        print(
            f"error: --seeds must be comma-separated integers, got {args.seeds!r}", file=sys.stderr
        )
        return 2
    rows = []
    try:
        for planner in [p.strip() for p in args.planners.split(",") if p.strip()]:
            for seed in seeds:
                if planner == "ours":
                    r = profile_ours(args.problem, seed, args.time_limit, args.top)
                elif planner.startswith("ompl-"):
                    r = _in_subprocess(args, planner, seed, "timed")
                    r["cprofile_top"] = _in_subprocess(args, planner, seed, "cprofile")[
                        "cprofile_top"
                    ]
                else:
                    raise InputError(f"--planners: unknown planner {planner!r}")
                rows.append(r)
                tm = r["timed"]
                print(
                    f"{planner:<16} seed {seed:<3} solve {tm['total_s']:7.2f} s  collision "
                    f"library {tm['collision_library_s']:6.2f} s "
                    f"({100 * (tm['collision_fraction'] or 0):4.1f} %)  calls "
                    f"{sum(tm['library_calls'].values()):>8}",
                    flush=True,
                )
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    write_text_atomic(args.out, json_text({"runs": rows}, default=str, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.hard_exit import hard_exit

    hard_exit(main())
