"""Before and after: one planner's runs of two suite outputs, side by side, per problem.

    python -m benchmarks.suite.compare BEFORE_DIR AFTER_DIR [--planner ours] [--out FILE]

Each folder is a suite's ``--out`` (its ``runs.jsonl``); the two runs are meant to be made
at the same time on the same machine (two code versions, one each), so that the load is
shared. Per problem: solved/N, the median time with its 95 % bootstrap interval for each
side, after/before of the medians with the interval of ``benchmarks.race.summary
.ratio_interval``, the median of the per-seed ratios with its interval, and whether every
seed did the same search (same iterations and discrete checks: a change that only makes
the same work faster). Writes markdown to ``--out`` (default: stdout).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

from benchmarks.narrow import bootstrap_median, median
from benchmarks.race.summary import median_interval, ratio_interval
from benchmarks.suite.stats import times_of
from geometry.arguments import ArgumentParser
from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic

Record = dict[str, Any]


def read_runs(folder: Path, planner: str) -> dict[tuple[str, int], Record]:
    """The finished records of ``planner`` in ``folder/runs.jsonl`` by (problem, seed)
    (a later line for the same run wins); InputError when the file is missing."""
    path = Path(folder) / "runs.jsonl"
    if not path.is_file():
        raise InputError(f"{path}: no suite journal here")
    out: dict[tuple[str, int], Record] = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.strip():
            continue
        rec = json.loads(line)["record"]
        if rec.get("planner") == planner:
            out[(str(rec["problem"]), int(rec["seed"]))] = rec
    return out


def _fmt(x: float) -> str:
    return "> limit" if not math.isfinite(x) else f"{x:.3g}"


def _span(lo_hi: tuple[float, float]) -> str:
    return f"[{_fmt(lo_hi[0])}, {_fmt(lo_hi[1])}]"


def compare_lines(
    before: dict[tuple[str, int], Record], after: dict[tuple[str, int], Record]
) -> list[str]:
    """Markdown table lines, one row per problem run on both sides (the seeds both have)."""
    lines = [
        "| problem | seeds | before: solved, median s [95 %] | after: solved, median s [95 %] "
        "| after / before (medians) | per-seed after / before, median [95 %] | same search |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for problem in sorted({p for p, _ in before} & {p for p, _ in after}):
        seeds = sorted(
            {s for p, s in before if p == problem} & {s for p, s in after if p == problem}
        )
        b = [before[(problem, s)] for s in seeds]
        a = [after[(problem, s)] for s in seeds]
        tb, ta = times_of(b), times_of(a)
        mb, ma = median(tb), median(ta)
        per_seed = [x / y for x, y in zip(ta, tb, strict=True) if math.isfinite(x / y)]
        same = all(
            x.get("iterations") == y.get("iterations") and x.get("checks") == y.get("checks")
            for x, y in zip(a, b, strict=True)
        )
        ratio = ma / mb if mb and math.isfinite(ma / mb) else math.inf
        seed_cell = "n/a"
        if per_seed:
            seed_cell = f"{median(per_seed):.2f} {_span(bootstrap_median(per_seed))}"
        lines.append(
            f"| {problem} | {len(seeds)} | {sum(r['solved'] for r in b)}/{len(b)}, "
            f"{_fmt(mb)} {_span(median_interval(tb))} | {sum(r['solved'] for r in a)}/{len(a)}, "
            f"{_fmt(ma)} {_span(median_interval(ta))} | {ratio:.2f} "
            f"{_span(ratio_interval(ta, tb))} | {seed_cell} | {'yes' if same else 'no'} |"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    """The command line (see the module docstring); 0, or 2 with one line for bad input."""
    ap = ArgumentParser(prog="python -m benchmarks.suite.compare")
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--planner", default="ours")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    try:
        lines = compare_lines(
            read_runs(args.before, args.planner), read_runs(args.after, args.planner)
        )
    except InputError as exc:
        print(f"compare: {exc}", file=sys.stderr)
        return 2
    text = "\n".join(lines) + "\n"
    if args.out is None:
        sys.stdout.write(text)
    else:
        write_text_atomic(args.out, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
