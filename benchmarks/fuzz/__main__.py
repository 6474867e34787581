"""``python -m benchmarks.fuzz``: run a fuzz campaign and write its table and JSON."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from benchmarks.fuzz.campaign import Settings, run_campaign, write_report
from benchmarks.fuzz.process import Limits
from benchmarks.fuzz.registry import kinds
from geometry.arguments import ArgumentParser


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """Command-line options."""
    p = ArgumentParser(prog="python -m benchmarks.fuzz", description=__doc__.splitlines()[0])
    p.add_argument(
        "--kind", default="scad", choices=sorted(kinds()), help="input kind (default: scad)"
    )
    p.add_argument("--n", type=int, default=10_000, help="number of cases (10000)")
    p.add_argument("--seed", type=int, default=1, help="campaign seed (1)")
    p.add_argument("--first", type=int, default=0, help="index of the first case (0)")
    p.add_argument("--jobs", type=int, default=2, help="parallel workers (2)")
    p.add_argument(
        "--timeout", type=float, default=None, help="wall seconds per case (the kind's: 10 to 180)"
    )
    p.add_argument("--memory-gib", type=float, default=4.0, help="address space per case (4)")
    p.add_argument("--report-gib", type=float, default=2.0, help="peak memory reported (2)")
    p.add_argument("--exec", action="store_true", help="a fresh interpreter per case (slow)")
    p.add_argument("--out", default="bench/fuzz", help="output folder (bench/fuzz)")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Entry point: 0 when every case ended as promised, 1 otherwise."""
    a = parse_args(argv)
    if a.timeout is None:
        a.timeout = kinds()[a.kind].seconds
    if a.n < 1 or a.jobs < 1 or a.timeout <= 0 or a.memory_gib <= 0:
        print("error: --n and --jobs must be at least 1, limits positive", file=sys.stderr)
        return 2
    settings = Settings(
        kind=a.kind,
        n=a.n,
        seed=a.seed,
        first=a.first,
        jobs=a.jobs,
        limits=Limits(seconds=a.timeout, memory_bytes=int(a.memory_gib * 2**30)),
        memory_report_bytes=int(a.report_gib * 2**30),
        fork=not a.exec,
    )
    out = Path(a.out)
    summary = run_campaign(settings, out)
    md, js = write_report(summary, out)
    print(md.read_text(encoding="utf-8"))
    print(f"wrote {md} and {js}")
    return 0 if not summary.failures() else 1


if __name__ == "__main__":
    sys.exit(main())
