"""Build time and work against nesting depth: ``python -m benchmarks.nesting_depth``.

For each nesting form and depth (250 to 2,000 by default), parses, evaluates and meshes a
generated source in this process, alternating the depths within each repetition so the
machine's load hits them alike; reports the median seconds, the ratio of each depth's
median to the previous (half) depth's with a 95 % bootstrap interval (linear work gives
2), and the number of function calls (Python and C) of one build, the work measure the
test suite asserts on. Writes ``bench/nesting_depth.json`` and prints a markdown table.
"""

from __future__ import annotations

import json
import random
import statistics
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

from geometry.arguments import ArgumentParser
from geometry.formats.atomic import write_text_atomic
from geometry.openscad import Budget, Limits, evaluate_source
from geometry.openscad.mesh_build import build


def chained_translates(n: int) -> str:
    """``translate(...) translate(...) ... cube(1);``, n deep."""
    return "translate([0, 0, 0.001]) " * n + "cube(1);"


def nested_unions(n: int) -> str:
    """``union() { union() { ... cube(1); } }``, n deep."""
    return "union() {" * (n - 1) + "cube(1);" + "}" * (n - 1)


def recursive_module(n: int) -> str:
    """A module instantiating itself n times, one translate each."""
    return f"module m(k) {{ if (k > 0) translate([0, 0, 0.001]) m(k - 1); else cube(1); }}\nm({n});"


FORMS: dict[str, Callable[[int], str]] = {
    "chained translates": chained_translates,
    "nested unions": nested_unions,
    "recursive module": recursive_module,
}


def build_once(src: str, name: str, limits: Limits) -> float:
    """Seconds to parse, evaluate and mesh ``src`` (``name`` keeps the parse cache cold)."""
    start = time.perf_counter()
    budget = Budget(limits)
    result = evaluate_source(src, name, budget=budget)
    build(result.nodes)
    return time.perf_counter() - start


def count_calls(src: str, name: str, limits: Limits) -> int:
    """Function calls (Python and C, every thread) of one build of ``src``."""
    calls = 0

    def profile(frame, event, arg) -> None:  # noqa: ANN001 - sys.setprofile's signature
        nonlocal calls
        if event in ("call", "c_call"):
            calls += 1

    threading.setprofile(profile)
    sys.setprofile(profile)
    try:
        build_once(src, name, limits)
    finally:
        sys.setprofile(None)
        threading.setprofile(None)
    return calls


def bootstrap_ratio(a: list[float], b: list[float], rng: random.Random, n: int = 2000):
    """Median of ``b`` over median of ``a``, with a 95 % bootstrap interval."""
    ratios = sorted(
        statistics.median(rng.choices(b, k=len(b))) / statistics.median(rng.choices(a, k=len(a)))
        for _ in range(n)
    )
    point = statistics.median(b) / statistics.median(a)
    return point, ratios[int(0.025 * n)], ratios[int(0.975 * n) - 1]


def measure(depths: list[int], reps: int, forms: list[str], seed: int = 1) -> dict:
    """The benchmark's record: per form and depth, times, median, ratio, calls."""
    limits = Limits(depth=max(depths) + 10, calls=max(depths) + 10, seconds=600.0)
    rng = random.Random(seed)
    out: dict = {"depths": depths, "reps": reps, "forms": {}}
    for form in forms:
        make = FORMS[form]
        times: dict[int, list[float]] = {d: [] for d in depths}
        for rep in range(reps):
            order = depths[:] if rep % 2 == 0 else depths[::-1]
            for d in order:
                times[d].append(build_once(make(d), f"<{form} {d} {rep}>", limits))
        calls = {d: count_calls(make(d), f"<{form} {d} calls>", limits) for d in depths}
        rows = []
        for i, d in enumerate(depths):
            row = {"depth": d, "seconds": times[d], "median_s": statistics.median(times[d])}
            row["calls"] = calls[d]
            if i:
                prev = depths[i - 1]
                row["ratio_to_previous"] = bootstrap_ratio(times[prev], times[d], rng)
                row["calls_ratio"] = calls[d] / calls[prev]
            rows.append(row)
        out["forms"][form] = rows
    return out


def markdown(record: dict) -> str:
    """The table of a record."""
    lines = [
        "| form | depth | median s | × previous depth (95 % CI) | calls | × previous |",
        "| --- | ---: | ---: | --- | ---: | ---: |",
    ]
    for form, rows in record["forms"].items():
        for row in rows:
            ratio = row.get("ratio_to_previous")
            shown = f"{ratio[0]:.2f} ({ratio[1]:.2f}–{ratio[2]:.2f})" if ratio else "—"
            cr = row.get("calls_ratio")
            lines.append(
                f"| {form} | {row['depth']:,} | {row['median_s']:.2f} | {shown} | "
                f"{row['calls']:,} | {f'{cr:.3f}' if cr else '—'} |"
            )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    p = ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--depths", default="250,500,1000,2000", help="comma-separated depths")
    p.add_argument("--reps", type=int, default=5, help="repetitions per depth (5)")
    p.add_argument("--forms", default=",".join(FORMS), help="comma-separated forms")
    p.add_argument("--out", default="bench/nesting_depth.json", help="JSON output")
    a = p.parse_args(argv)
    depths = sorted(int(x) for x in a.depths.split(","))
    record = measure(depths, a.reps, [f.strip() for f in a.forms.split(",")])
    write_text_atomic(Path(a.out), json.dumps(record, indent=1, allow_nan=False) + "\n")
    print(markdown(record))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
