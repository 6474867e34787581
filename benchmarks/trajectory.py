"""Benchmark the smooth trajectory against the earlier rest-to-rest profile, seed by seed.

Usage::

    python -m benchmarks.trajectory [--seeds 1-20] [--problem problems/sm465.toml]
                                       [--out bench] [--time-limit 60]
                                       [--compare-with DIR [--rounds 2] [--repeats 3]]

For every seed the planner runs as ``make plan`` does (one ``prepare``, then plan, shortcut,
re-certify, smooth, re-certify the dense samples). On the same path it records the smooth
trajectory's duration and the rest-to-rest duration under the same velocity and
acceleration limits (their ratio is paired per seed, in one run), the time to compute the
trajectory (smoothing with the blend certificates; the dense re-certification apart), the
smallest certified clearances (the path, the executed motion), and the largest
speed, acceleration and jerk of any body point measured by divided differences of the
convex hull's vertices over the dense samples (``render.kinematics``), independently of
the generator, and again over a 2 ms resampling of the same motion. Writes
``OUT/trajectory.json`` and ``OUT/trajectory.md``.

``--compare-with DIR`` (a source tree of other code, e.g. ``git worktree add /tmp/base
REV``) times the smoothing of the same paths under both codes side by side: each seed's
smoothing inputs (path, protected segments, margin) go to ``OUT/trajectory_inputs.npz``,
then worker processes (``--time-worker``, this file run with DIR's packages first on the
path) alternate, DIR's and ours, ``--rounds`` times each; a seed's time is the least CPU
time of its ``--repeats`` runs in all rounds; the ratio ours / DIR's is paired per seed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from geometry.arguments import ArgumentParser, parse_seeds
from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic
from geometry.schema import MAX_LENGTH_MM

FINE_DT = 0.002
BOOTSTRAP = 10_000


def median_interval(values: list[float], seed: int = 0) -> tuple[float, float, float]:
    """Median and its 95 % percentile-bootstrap interval (``BOOTSTRAP`` resamples)."""
    from benchmarks.race.summary import median_interval as interval

    lo, hi = interval(values, n_boot=BOOTSTRAP, seed=seed)
    return float(np.median(values)), lo, hi


def measure(traj: Any, hull: np.ndarray) -> dict[str, float]:
    """Largest measured body-point speed, acceleration and jerk over a trajectory's samples."""
    from render.kinematics import body_point_kinematics

    kin = body_point_kinematics(traj.t, traj.poses, hull)
    return {k: float(v[1].max()) for k, v in kin.items()}


def run_seed(setup: Any, seed: int, hull: np.ndarray) -> dict[str, Any]:
    """Plan one seed and measure its trajectory."""
    from planner.pipeline import plan_only, post_process
    from planner.trajectory import TrajectoryOptions, resample

    opts = replace(setup.problem.planner, seed=seed)
    t0 = time.perf_counter()
    res = plan_only(setup, opts)
    row: dict[str, Any] = {"seed": seed, "solved": bool(res.solved)}
    if not res.solved:
        return row
    try:
        out = post_process(setup, res, t0, seed=seed)
    except RuntimeError as exc:  # a failed certificate: counted, not hidden
        row.update(certified=False, error=str(exc))
        return row
    tr = out.trajectory
    lim: TrajectoryOptions = setup.problem.trajectory
    fine = resample(setup.space, out.path, tr, replace(lim, dt=FINE_DT, max_step_mm=MAX_LENGTH_MM))
    sm = out.smooth
    row.update(
        certified=True,
        smoothing_inputs={
            "path": out.path,
            "head": out.release_segments,
            "tail": 1,
            "margin": out.smooth_margin_mm,
        },
        waypoints=int(len(out.path)),
        duration_s=tr.duration,
        rest_to_rest_s=out.rest_to_rest_s,
        ratio=tr.duration / out.rest_to_rest_s,
        compute_s=out.timings["trajectory_s"],
        compute_cpu_s=sm.cpu_seconds,
        recertify_s=out.timings["trajectory_recertify_s"],
        rests=len(tr.rest),
        blends=len(sm.blends),
        shrunk=len(sm.shrunk),
        stopped=len(sm.stopped),
        path_min_clearance_mm=out.min_clearance_mm,
        motion_min_clearance_mm=out.motion_min_clearance_mm,
        reached=dict(tr.reached),
        measured_dense=measure(tr, hull),
        measured_fine=measure(fine, hull),
    )
    return row


def time_worker(inputs: str, repeats: int) -> int:
    """``--time-worker``: the least CPU time (s) of ``repeats`` runs of ``smooth_trajectory``
    on each seed's saved inputs, as JSON on stdout. The code timed is whichever
    ``planner`` comes first on the path: ``--compare-with`` puts DIR's there."""
    from planner.pipeline import prepare
    from planner.problem import load_problem
    from planner.smooth import smooth_trajectory

    data = np.load(inputs)
    setup = prepare(load_problem(str(data["problem"])))
    out = {}
    for seed in data["seeds"].tolist():
        head, tail, margin = data[f"args_{seed}"].tolist()
        best = math.inf
        for _ in range(repeats):
            _, rep = smooth_trajectory(
                setup.world,
                setup.space,
                data[f"path_{seed}"],
                setup.problem.trajectory,
                head=int(head),
                tail=int(tail),
                margin=float(margin),
            )
            best = min(best, rep.cpu_seconds)
        out[str(seed)] = best
    print(json.dumps(out))
    return 0


def compare(
    rows: list[dict[str, Any]], problem: str, base: Path, out: Path, rounds: int, repeats: int
) -> dict[str, Any]:
    """Time the smoothing of every certified seed's path under ``base``'s code and ours,
    alternating worker processes; per-seed least CPU times and their ratio."""
    ok = [r for r in rows if r.get("certified")]
    inputs = out / "trajectory_inputs.npz"
    arrays: dict[str, Any] = {
        "problem": np.array(problem),
        "seeds": np.array([r["seed"] for r in ok]),
    }
    for r in ok:
        si = r["smoothing_inputs"]
        arrays[f"path_{r['seed']}"] = np.asarray(si["path"], dtype=np.float64)
        arrays[f"args_{r['seed']}"] = np.array([si["head"], si["tail"], si["margin"]], dtype=float)
    np.savez(inputs, **arrays)
    here = Path(__file__).resolve().parent.parent
    times: dict[str, dict[str, float]] = {"base": {}, "ours": {}}
    for _ in range(rounds):
        for name, tree in (("base", base.resolve()), ("ours", here)):
            env = dict(os.environ, PYTHONPATH=str(tree))
            res = subprocess.run(
                [
                    sys.executable,
                    "-P",  # not this file's folder first: ``tree``'s packages win
                    str(Path(__file__).resolve()),
                    "--time-worker",
                    str(inputs),
                    "--repeats",
                    str(repeats),
                ],
                capture_output=True,
                text=True,
                env=env,
                check=True,
            )
            got = json.loads(res.stdout.strip().splitlines()[-1])
            for seed, t in got.items():
                times[name][seed] = min(times[name].get(seed, math.inf), t)
    seeds = list(times["base"])
    ratio = [times["ours"][s] / times["base"][s] for s in seeds]
    return {
        "base": str(base),
        "rounds": rounds,
        "repeats": repeats,
        "cpu_s": times,
        "ratio": dict(zip(seeds, ratio, strict=True)),
    }


def _compare_lines(cmp: dict[str, Any]) -> list[str]:
    """The side-by-side timing as Markdown lines."""
    base, ours = cmp["cpu_s"]["base"], cmp["cpu_s"]["ours"]
    med, lo, hi = median_interval(list(cmp["ratio"].values()))
    bm, bl, bh = median_interval(list(base.values()))
    om, ol, oh = median_interval(list(ours.values()))
    return [
        "",
        f"Side by side ({cmp['base']} against this code, the same paths, worker processes "
        f"alternating {cmp['rounds']}x, least CPU time of {cmp['repeats']} runs a round):",
        "",
        f"- CPU time ours / base, paired per seed: median **{med:.3f}×** (95 % bootstrap "
        f"{lo:.3f}–{hi:.3f}), max {max(cmp['ratio'].values()):.3f}",
        f"- base: median {bm:.3f} s ({bl:.3f}–{bh:.3f}), max {max(base.values()):.3f} s "
        f"(seed {max(base, key=base.get)}); ours: median {om:.3f} s ({ol:.3f}–{oh:.3f}), "
        f"max {max(ours.values()):.3f} s (seed {max(ours, key=ours.get)})",
    ]


def _load() -> str:
    p = Path("/proc/loadavg")
    return p.read_text().split()[0] if p.exists() else "?"


def _git() -> str | None:
    try:
        return subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None


def summary(rows: list[dict[str, Any]], limits: dict[str, float], meta: dict[str, Any]) -> str:
    """The results as Markdown."""
    ok = [r for r in rows if r.get("certified")]
    lines = [
        "# Smooth trajectory vs rest-to-rest (SM-465)",
        "",
        f"{meta['when']}, code {meta['commit']}, {meta['machine']}; seeds {meta['seeds']}.",
        "",
        f"- solved {sum(r['solved'] for r in rows)}/{len(rows)}, "
        f"trajectories certified {len(ok)}/{len(rows)}",
    ]
    if ok:
        med, lo, hi = median_interval([r["ratio"] for r in ok])
        lines.append(
            f"- duration / rest-to-rest duration (paired per seed): median **{med:.3f}×** "
            f"(95 % bootstrap {lo:.3f}–{hi:.3f}), min {min(r['ratio'] for r in ok):.3f}, "
            f"max {max(r['ratio'] for r in ok):.3f}"
        )
        lines.append(
            f"- duration: median {np.median([r['duration_s'] for r in ok]):.2f} s vs "
            f"{np.median([r['rest_to_rest_s'] for r in ok]):.2f} s rest-to-rest"
        )
        cs = [r["compute_s"] for r in ok]
        cpu = [r["compute_cpu_s"] for r in ok]
        med, lo, hi = median_interval(cs)
        mc, lc, hc = median_interval(cpu)
        lines.append(
            f"- time to compute (smoothing + blend certificates): median {med:.3f} s wall "
            f"({lo:.3f}–{hi:.3f}), max {max(cs):.3f} s; CPU time median {mc:.3f} s "
            f"({lc:.3f}–{hc:.3f}), max {max(cpu):.3f} s; dense re-certification median "
            f"{np.median([r['recertify_s'] for r in ok]):.2f} s wall"
        )
        lines.append("")
        lines.append(
            "| limit | value | largest bound (generator) | measured, dense | measured, 2 ms |"
        )
        lines.append("| --- | --- | --- | --- | --- |")
        for key, name in (
            ("velocity", "speed"),
            ("acceleration", "acceleration"),
            ("jerk", "jerk"),
        ):
            lines.append(
                f"| {name} | {limits[key]:g} | {max(r['reached'][key] for r in ok):.2f} | "
                f"{max(r['measured_dense'][key] for r in ok):.2f} | "
                f"{max(r['measured_fine'][key] for r in ok):.2f} |"
            )
        below = sum(r["motion_min_clearance_mm"] < r["path_min_clearance_mm"] for r in ok)
        rests = [r["rests"] for r in ok]
        counts = ", ".join(f"{k} on {rests.count(k)}" for k in sorted(set(rests)))
        lines += [
            "",
            f"- executed motion's smallest certified clearance below the path's: {below}/{len(ok)}"
            f" (median path {np.median([r['path_min_clearance_mm'] for r in ok]):.4f} mm, "
            f"motion {np.median([r['motion_min_clearance_mm'] for r in ok]):.4f} mm; smallest "
            f"path {min(r['path_min_clearance_mm'] for r in ok):.4f} mm, motion "
            f"{min(r['motion_min_clearance_mm'] for r in ok):.4f} mm)",
            f"- blends {sum(r['blends'] for r in ok)}, shrunk {sum(r['shrunk'] for r in ok)}, "
            f"turned into stops {sum(r['stopped'] for r in ok)}; rests (stops, start and end "
            f"included) per trajectory: {counts} seeds",
            "",
            "| seed | waypoints | duration (s) | rest-to-rest (s) | ratio | compute (s) "
            "| CPU (s) | rests | blends |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for r in ok:
            lines.append(
                f"| {r['seed']} | {r['waypoints']} | {r['duration_s']:.2f} | "
                f"{r['rest_to_rest_s']:.2f} | {r['ratio']:.3f} | {r['compute_s']:.3f} | "
                f"{r['compute_cpu_s']:.3f} | {r['rests']} | {r['blends']} |"
            )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; 0 when every seed's trajectory certified, 1 otherwise, 2 bad input."""
    ap = ArgumentParser(prog="python -m benchmarks.trajectory", description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="1-20")
    ap.add_argument("--problem", default="problems/sm465.toml")
    ap.add_argument("--out", default="bench")
    ap.add_argument("--time-limit", default="60")
    ap.add_argument("--compare-with", type=Path, help="source tree of the code to time against")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--time-worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.time_worker:
        return time_worker(args.time_worker, args.repeats)
    if args.compare_with is not None and not (args.compare_with / "planner").is_dir():
        print(f"error: --compare-with: no planner/ in {args.compare_with}", file=sys.stderr)
        return 2
    from planner.pipeline import prepare
    from planner.problem import apply_overrides, load_problem

    try:
        seeds = parse_seeds(args.seeds)
        problem = apply_overrides(load_problem(args.problem), time_limit=args.time_limit)
        setup = prepare(problem)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    hull = np.asarray(setup.world.moving_mesh.convex_hull.vertices, dtype=np.float64)
    rows = []
    for seed in seeds:
        row = run_seed(setup, seed, hull)
        rows.append(row)
        print(
            f"seed {seed}: "
            + (
                f"{row['duration_s']:.2f} s vs {row['rest_to_rest_s']:.2f} s "
                f"({row['ratio']:.3f}x), compute {row['compute_s']:.3f} s"
                if row.get("certified")
                else "not certified"
                if row["solved"]
                else "unsolved"
            ),
            flush=True,
        )
    lim = setup.problem.trajectory
    limits = {
        "velocity": lim.max_velocity,
        "acceleration": lim.max_acceleration,
        "jerk": lim.max_jerk,
    }
    meta = {
        "when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "commit": _git(),
        "machine": f"{platform.processor() or platform.machine()}, 1-min load {_load()}",
        "seeds": args.seeds,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cmp = None
    if args.compare_with is not None:
        cmp = compare(rows, args.problem, args.compare_with, out, args.rounds, args.repeats)
    for r in rows:
        r.pop("smoothing_inputs", None)
    write_text_atomic(
        out / "trajectory.json",
        json.dumps({"meta": meta, "limits": limits, "rows": rows, "compare": cmp}, indent=2) + "\n",
    )
    text = summary(rows, limits, meta) + ("\n".join(_compare_lines(cmp)) + "\n" if cmp else "")
    write_text_atomic(out / "trajectory.md", text)
    print(text)
    return 0 if all(r.get("certified") for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
