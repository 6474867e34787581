"""Benchmark: ``render.pipeline.render_all`` (every figure plus the animation) on real outputs.

``python -m benchmarks.renders [--plan out] [--duration 10] [--fps 30] [--repeats 1]``:
copies the plan files of ``--plan`` into a scratch folder (``out/`` is not touched), renders
everything there, and writes per-stage seconds, frames and seconds per frame, the machine
(CPUs, load average) and versions to ``bench/render.json``. Target: ≤ 60 s on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from geometry.arguments import ArgumentParser
from geometry.formats.atomic import write_text_atomic
from geometry.formats.jsonio import json_text

REPO = Path(__file__).resolve().parents[1]

PLAN_FILES = ("plan.json", "path.csv", "trajectory.csv", "tree.npz")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """Command-line options."""
    ap = ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--plan", default=str(REPO / "out"), help="folder with the plan outputs")
    ap.add_argument("--scene", default=None, help="scene.json (default: from plan.json)")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--fps", type=int, default=30)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--out", default=str(REPO / "bench" / "render.json"))
    return ap.parse_args(argv)


def _scene_path(plan_dir: Path, override: str | None) -> Path:
    from geometry.formats.plan_json import read_plan
    from render.inputs import resolve_scene

    plan = read_plan(plan_dir / "plan.json")
    return resolve_scene(plan_dir / "plan.json", plan, Path(override) if override else None)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; returns the exit status (2 on bad input)."""
    args = parse_args(argv)
    from geometry.errors import InputError
    from render.pipeline import render_all

    plan_dir = Path(args.plan)
    runs = []
    try:
        scene = _scene_path(plan_dir, args.scene).resolve()
        for _ in range(max(1, args.repeats)):
            with tempfile.TemporaryDirectory(prefix="bench_render_") as tmp:
                work = Path(tmp)
                for name in PLAN_FILES:
                    shutil.copy2(plan_dir / name, work / name)
                timings: dict[str, float] = {}
                load_before = os.getloadavg()
                t0 = time.perf_counter()
                files = render_all(
                    work,
                    duration_s=args.duration,
                    fps=args.fps,
                    progress=True,
                    scene=scene,
                    timings=timings,
                )
                wall = time.perf_counter() - t0
                frames = max(2, int(round(args.duration * args.fps)))
                sizes = {p.name: p.stat().st_size for p in files}
                runs.append(
                    {
                        "wall_s": wall,
                        "stages_s": timings,
                        "frames": frames,
                        "s_per_frame": timings.get("animation_s", 0.0) / frames,
                        "load_avg_before": load_before,
                        "load_avg_after": os.getloadavg(),
                        "bytes": sizes,
                    }
                )
                print(
                    f"bench_render: {wall:.1f} s (animation {timings.get('animation_s', 0):.1f}"
                    f" s, {frames} frames)",
                    flush=True,
                )
    except (InputError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    import pyvista
    import vtk

    walls = [r["wall_s"] for r in runs]
    result = {
        "what": "render_all: 4 figures (PNG+PDF), MP4 + GIF, report.md",
        "plan": str(plan_dir),
        "scene": str(scene),
        "duration_s": args.duration,
        "fps": args.fps,
        "target_s": 60.0,
        "median_wall_s": statistics.median(walls),
        "runs": runs,
        "machine": {
            "cpus": os.cpu_count(),
            "platform": platform.platform(),
            "python": platform.python_version(),
        },
        "versions": {"pyvista": pyvista.__version__, "vtk": vtk.vtkVersion.GetVTKVersion()},
    }
    write_text_atomic(args.out, json_text(result, indent=2) + "\n")
    print(f"bench_render: median {result['median_wall_s']:.1f} s -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
