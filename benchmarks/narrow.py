"""Narrow passages, before and after: the peg series, OMPL.app problems and the SM-465.

    python -m benchmarks.narrow [--seeds 1-20] [--peg-radii 20,16,12,10,9]
        [--peg-time 30] [--omplapp ../shared/benchmarks/omplapp] [--problems Twistycool]
        [--sm465 problems/sm465.toml] [--variants before,after] [--out bench/narrow]
        [--cpp-runner build/ompl_cpp/ompl_runner --cpp-planners BiTRRT,LBKPIECE1]

Every (problem, seed) runs each variant once, in alternating order (the machines are
shared and noisy: ratios are measured side by side in one run). ``before`` is the planner
without the narrow-passage parts (``guide_fraction = 0``), ``after`` the defaults. The
peg: an 80 mm peg of radius 8 through a 10 mm plate with a hole of the given radius, start
and goal on either side with the peg across the hole (``peg_world``). OMPL.app problems are
read with ``geometry.omplapp_world`` (OMPL's interpolation frame), each with its cfg's
time limit; the SM-465 with ``planner.pipeline.prepare``. Each returned path is certified
again, edge by edge, by the world's certified check. Writes ``results.json`` (every run)
and ``summary.md`` (solved counts, medians with 95 % bootstrap intervals, after/before
ratios). With ``--cpp-runner`` (the C++ OMPL runner of ``benchmarks/ompl_cpp``: OMPL
1.5 + FCL planning as OMPL.app does), each OMPL.app (problem, seed) also runs those C++
planners in the same alternating order; their time is the runner's own time to any path
(their paths are not certified).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.race.cli import code_version, machine_info
from benchmarks.race.summary import ratio_interval
from geometry.arguments import ArgumentParser, parse_seeds
from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic

VARIANTS: dict[str, dict[str, Any]] = {"before": {"guide_fraction": 0.0}, "after": {}}
PEG_TIME_S = 30.0

Problem = tuple[Any, Any, np.ndarray, np.ndarray, float]  # world, space, start, goal, limit


def peg_world(hole_radius: float) -> tuple[Any, Any, np.ndarray, np.ndarray]:
    """The peg problem for a hole of ``hole_radius`` mm: (world, space, start, goal)."""
    import trimesh

    from geometry.collision import CollisionWorld
    from planner.problem import rotation_deg_to_quat
    from planner.se3 import SE3Space

    hole = trimesh.creation.cylinder(radius=hole_radius, height=40.0, sections=48)
    hole.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    plate = trimesh.boolean.difference(
        [trimesh.creation.box(extents=(10.0, 300.0, 300.0)), hole], engine="manifold"
    )
    peg = trimesh.creation.cylinder(radius=8.0, height=80.0, sections=32)
    world = CollisionWorld.from_meshes(peg, {"plate": plate})
    q = rotation_deg_to_quat([90.0, 0.0, 0.0])
    space = SE3Space(world.reference_point, world.radius, [-120.0, -100, -100], [120.0, 100, 100])
    return world, space, np.r_[-70.0, 0, 0, q], np.r_[70.0, 0, 0, q]


def omplapp_problem(cfg: Path, max_time: float = math.inf) -> Problem:
    """An OMPL.app cfg as (world, space, start, goal, time limit: the cfg's, at most
    ``max_time`` s)."""
    try:
        from geometry.omplapp_world import collision_world, load_scene
    except ImportError as e:
        raise InputError(
            f"{cfg}: needs the OMPL.app reader (geometry.omplapp_world): {e}"
        ) from None
    from planner.se3 import SE3Space

    scene = load_scene(cfg)
    world = collision_world(scene)
    p = scene.problem
    space = SE3Space(world.reference_point, world.radius, p.bounds_min, p.bounds_max)
    return world, space, p.start_state, p.goal_state, min(float(p.time_limit or 20.0), max_time)


def sm465_problem(problem_file: Path) -> Problem:
    """The SM-465 as ``make plan`` plans it: from the release's end to the approach pose."""
    from planner.pipeline import prepare
    from planner.problem import load_problem

    st = prepare(load_problem(problem_file))
    target = st.approach if st.approach is not None else st.goal
    return st.world, st.space, st.plan_start, target, float(st.problem.planner.time_limit)


def run_once(problem: Problem, variant: str, seed: int) -> dict[str, Any]:
    """One planning run of ``variant`` (a key of VARIANTS); its path re-certified."""
    from planner.pipeline import certify_options
    from planner.rrt import PlannerOptions, solve

    world, space, start, goal, limit = problem
    opts = replace(PlannerOptions(seed=seed, time_limit=limit), **VARIANTS[variant])
    certify = certify_options()
    res = solve(world, space, start, goal, opts, certify=certify)
    certified = None
    if res.path is not None:
        certified = all(
            world.motion_is_free(a, b, **certify.kwargs()).free
            for a, b in zip(res.path[:-1], res.path[1:], strict=True)
        )
    return {
        "variant": variant,
        "seed": seed,
        "solved": res.solved,
        "recertified": certified,
        "time_to_path_s": res.time_to_path_s,
        "time_to_certified_s": res.time_to_certified_s,
        "elapsed_s": res.elapsed_s,
        "time_limit_s": limit,
        "counts": res.counts,
    }


def run_cpp(runner: Path, cfg: Path, planner: str, seed: int, limit: float) -> dict[str, Any]:
    """One C++ OMPL run (``ompl_runner``): solved and its time to any path."""
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        cmd = [str(runner), "--cfg", str(cfg), "--planner", planner, "--seed", str(seed)]
        cmd += ["--time-limit", str(limit), "--out", tmp]
        subprocess.run(cmd, capture_output=True, timeout=limit + 120, check=False)
        try:
            res = json.loads((Path(tmp) / "result.json").read_text())
        except (OSError, ValueError):
            res = {"solved": False, "time": None, "collision_checks": 0}
    solved = bool(res.get("solved"))
    return {
        "variant": f"C++ {planner}",
        "seed": seed,
        "solved": solved,
        "recertified": None,
        "time_to_path_s": res.get("time") if solved else None,
        "time_to_certified_s": res.get("time") if solved else None,
        "elapsed_s": res.get("time"),
        "time_limit_s": limit,
        "counts": {"iterations": 0, "discrete_checks": int(res.get("collision_checks", 0))},
    }


def bootstrap_median(vals: list[float], n_boot: int = 2000, seed: int = 0) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of the median (+inf stays +inf)."""
    a = np.asarray(vals, dtype=np.float64)
    rng = np.random.default_rng(seed)
    m = np.array([median(list(x)) for x in a[rng.integers(0, a.size, size=(n_boot, a.size))]])
    lo, hi = np.quantile(m, 0.025, method="lower"), np.quantile(m, 0.975, method="higher")
    return float(lo), float(hi)


def median(vals: list[float]) -> float:
    """The median, +inf counted as the largest value (an unsolved run is the slowest)."""
    s = sorted(vals)
    n = len(s)
    return float(s[n // 2]) if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def _fmt(v: float, digits: int = 2) -> str:
    if math.isnan(v):
        return "–"
    return "> limit" if math.isinf(v) else f"{v:.{digits}f}"


def _times(rs: list[dict[str, Any]]) -> list[float]:
    return [r["time_to_certified_s"] if r["solved"] else math.inf for r in rs]


def summarize(runs: list[dict[str, Any]], variants: list[str], ref: str = "after") -> str:
    """The summary table (markdown): per problem and variant, solved, time, iterations, and
    the ratio of ``ref``'s median time to this row's (95 % bootstrap interval)."""
    lines = [
        "| problem | variant | solved | recertified | time to certified path (C++: to any "
        "path), s: median [95 % CI] | iterations: median [95 % CI] | discrete checks "
        f"(median) | {ref} / this, median time |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name in dict.fromkeys(r["problem"] for r in runs):
        mine = [r for r in runs if r["problem"] == name]
        base = _times([r for r in mine if r["variant"] == ref])
        for v in variants:
            rs = [r for r in mine if r["variant"] == v]
            if not rs:
                continue
            t = _times(rs)
            it = [float(r["counts"]["iterations"]) if r["solved"] else math.inf for r in rs]
            lo, hi = bootstrap_median(t)
            ilo, ihi = bootstrap_median(it)
            ratio = ""
            if v != ref and base:
                rlo, rhi = ratio_interval(base, t)
                with np.errstate(invalid="ignore"):
                    med = float(np.float64(median(base)) / median(t))
                ratio = f"{_fmt(med)} [{_fmt(rlo)}, {_fmt(rhi)}]"
            n_solved = sum(r["solved"] for r in rs)
            n_ok = sum(bool(r["recertified"]) for r in rs if r["solved"])
            ok = f"{n_ok}/{n_solved}" if not v.startswith("C++") else "–"
            its = (
                "–"
                if v.startswith("C++")
                else f"{_fmt(median(it), 0)} [{_fmt(ilo, 0)}, {_fmt(ihi, 0)}]"
            )
            checks = np.median([r["counts"]["discrete_checks"] for r in rs])
            lines.append(
                f"| {name} | {v} | {n_solved}/{len(rs)} | {ok} | "
                f"{_fmt(median(t))} [{_fmt(lo)}, {_fmt(hi)}] | {its} | {checks:.0f} | {ratio} |"
            )
    return "\n".join(lines) + "\n"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="1-20")
    ap.add_argument("--peg-radii", default="20,16,12,10,9")
    ap.add_argument("--peg-time", type=float, default=PEG_TIME_S)
    ap.add_argument("--omplapp", default="../shared/benchmarks/omplapp")
    ap.add_argument("--problems", default="Twistycool", help="OMPL.app cfg names ('' for none)")
    ap.add_argument("--max-time", type=float, default=math.inf, help="cap on a cfg's time limit")
    ap.add_argument("--sm465", default="problems/sm465.toml", help="'' to skip")
    ap.add_argument("--variants", default="before,after")
    ap.add_argument("--out", default="bench/narrow")
    ap.add_argument("--cpp-runner", default="", help="path of ompl_runner ('' for none)")
    ap.add_argument("--cpp-planners", default="BiTRRT,LBKPIECE1")
    return ap.parse_args(argv)


def problems_of(
    args: argparse.Namespace,
) -> list[tuple[str, Callable[[], Problem], Path | None]]:
    """(name, loader, cfg or None) for every problem asked for, loaded in its turn."""
    out: list[tuple[str, Callable[[], Problem], Path | None]] = []
    for r in [float(x) for x in args.peg_radii.split(",") if x]:
        out.append((f"peg r={r:g}", lambda r=r: (*peg_world(r), args.peg_time), None))
    for name in [x for x in args.problems.split(",") if x]:
        cfg = Path(args.omplapp) / f"{name}.cfg"
        out.append((name, lambda cfg=cfg: omplapp_problem(cfg, args.max_time), cfg))
    if args.sm465:
        out.append(("SM-465", lambda: sm465_problem(Path(args.sm465)), None))
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; 0 when done, 2 for bad input."""
    args = parse_args(argv)
    variants = [v for v in args.variants.split(",") if v]
    try:
        seeds = parse_seeds(args.seeds)
        unknown = [v for v in variants if v not in VARIANTS]
        if unknown or not variants or not seeds:
            raise InputError(f"--variants: unknown {unknown} (known: {', '.join(VARIANTS)})")
        todo = problems_of(args)
    except (InputError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    machine, date = machine_info(), time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    code = code_version()  # at the start: the code this process runs
    runs: list[dict[str, Any]] = []
    cpp = [p for p in args.cpp_planners.split(",") if p] if args.cpp_runner else []
    for name, load, cfg in todo:
        try:
            problem = load()
        except InputError as e:
            print(f"skipped {name}: {e}", file=sys.stderr)
            continue
        names = variants + ([f"C++ {p}" for p in cpp] if cfg is not None else [])
        for seed in seeds:
            for v in names if seed % 2 else names[::-1]:
                if v.startswith("C++ "):
                    assert cfg is not None
                    row = run_cpp(Path(args.cpp_runner), cfg, v[4:], seed, problem[4])
                else:
                    row = run_once(problem, v, seed)
                row = {"problem": name, **row}
                runs.append(row)
                t = row["time_to_certified_s"]
                print(
                    f"{name} {v} seed {seed}: "
                    + (f"{t:.2f} s" if t is not None else "unsolved")
                    + f", {row['counts']['iterations']} iterations",
                    file=sys.stderr,
                    flush=True,
                )
        doc = {"machine": machine, "date": date, "code": code, "runs": runs}
        write_text_atomic(out / "results.json", json.dumps(doc, indent=1) + "\n")
        header = f"# Narrow passages, {date}, code {code}\n\n"
        shown = variants + [f"C++ {p}" for p in cpp]
        write_text_atomic(out / "summary.md", header + summarize(runs, shown))
    return 0


if __name__ == "__main__":
    sys.exit(main())
