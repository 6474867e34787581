"""Benchmark: our in-process build of an assembly against ``openscad -o`` on the same file.

``python -m benchmarks.meshes [--scad X] [--repeats N] [--openscad-repeats M]``: times
evaluate + mesh build (in memory, nothing written) N times and OpenSCAD's STL export M
times, prints both medians and the ratio, and writes bench/meshes.json.
"""

from __future__ import annotations

import argparse
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from geometry.arguments import ArgumentParser
from geometry.formats.atomic import write_text_atomic
from geometry.formats.jsonio import json_text
from geometry.openscad.scene import build_bodies, evaluate

REPO = Path(__file__).resolve().parents[1]


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """Command-line options."""
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scad", default=str(REPO / "scad" / "sm465_assembled.scad"))
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--openscad-repeats", type=int, default=1)
    parser.add_argument("--out", default=str(REPO / "bench" / "meshes.json"))
    return parser.parse_args(argv)


def forget_parses() -> None:
    """Drop the parser's in-memory AST cache, so a run parses every file like OpenSCAD does."""
    from geometry.openscad import parse

    cache = getattr(parse, "_memory_cache", None)
    if isinstance(cache, dict):
        cache.clear()


def time_ours(scad: str, cold: bool = True) -> tuple[float, dict[str, int]]:
    """Seconds for one parse + evaluate + build of every body; triangle counts."""
    if cold:
        forget_parses()
    start = time.perf_counter()
    result = evaluate(scad)
    built = build_bodies(result.nodes, scad)
    seconds = time.perf_counter() - start
    return seconds, {b.body.name: int(len(b.mesh.triangles)) for b in built}


def time_openscad(binary: str, scad: str) -> float:
    """Seconds for ``openscad -o out.stl scad``."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run(
            [binary, "-o", str(Path(tmp) / "out.stl"), scad],
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        return time.perf_counter() - start


def openscad_version(binary: str) -> str:
    """``openscad --version`` (it prints to stderr)."""
    done = subprocess.run([binary, "--version"], capture_output=True, text=True)
    return (done.stderr or done.stdout).strip()


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; returns the exit code."""
    args = parse_args(argv)
    first, triangles = time_ours(args.scad)
    ours = [time_ours(args.scad)[0] for _ in range(max(args.repeats, 1))]
    warm = [time_ours(args.scad, cold=False)[0] for _ in range(max(args.repeats, 1))]
    record: dict = {
        "scad": args.scad,
        "machine": platform.platform(),
        "python": platform.python_version(),
        "ours": {
            "first_s": first,
            "median_s": statistics.median(ours),
            "runs_s": ours,
            "warm_parse_median_s": statistics.median(warm),
            "triangles": triangles,
        },
    }
    print(
        f"ours:     first {first * 1000:8.1f} ms (imports warming), median of {len(ours)} "
        f"{statistics.median(ours) * 1000:8.1f} ms (parse + evaluate + build, in process); "
        f"{statistics.median(warm) * 1000:.1f} ms with parses cached"
    )
    binary = shutil.which("openscad")
    if binary is None:
        print("openscad: not installed, no comparison")
        record["openscad"] = None
    else:
        runs = [time_openscad(binary, args.scad) for _ in range(max(args.openscad_repeats, 1))]
        median = statistics.median(runs)
        ratio = median / statistics.median(ours)
        record["openscad"] = {
            "version": openscad_version(binary),
            "median_s": median,
            "runs_s": runs,
        }
        record["ratio"] = ratio
        print(f"openscad: median of {len(runs)} {median * 1000:8.1f} ms (openscad -o out.stl)")
        print(f"ratio:    {ratio:.1f}x faster (target >= 20x)")
    write_text_atomic(args.out, json_text(record, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
