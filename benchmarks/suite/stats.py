"""The suite's numbers: per (problem, planner) rows, the best peer per family, our ratios.

Times are ``time_s`` of solved runs (ours: to a certified path; the peers: to any path);
an unsolved run counts as +inf, the slowest, so a median above the limit reads "> limit".
Medians get a 95 % percentile-bootstrap interval (``benchmarks.narrow.bootstrap_median``)
and ratios of medians an interval by resampling both sides
(``benchmarks.race.summary.ratio_interval``), with fixed seeds: the same runs give the same text.
The best planner of a family on a problem has the most solved runs, then the lowest
median time (Planner Arena's order).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from benchmarks.narrow import bootstrap_median, median
from benchmarks.race.summary import ratio_interval
from benchmarks.suite.record import UNFINISHED
from benchmarks.suite.spec import OURS, family

Record = dict[str, Any]


@dataclass(frozen=True)
class Row:
    """One planner on one problem."""

    problem: str
    planner: str
    runs: int
    solved: int
    time_limit: float
    times: tuple[float, ...]  # per run; +inf unsolved
    median_s: float
    interval: tuple[float, float]
    certified: int  # solved runs whose path our certificate accepts
    rejected: int  # solved runs whose path it rejects
    real_collisions: int  # rejected paths with a colliding dense sample
    unchecked: int  # solved runs not certified (the run was killed while certifying)
    unfinished: int  # runs that crashed, were killed or ran out of memory
    median_length: float | None
    median_checks: float | None

    @property
    def family(self) -> str:
        """ours, py or cpp."""
        return family(self.planner)


def times_of(records: Sequence[Record]) -> list[float]:
    """Each run's time (s) to its path, +inf when unsolved."""
    return [float(r["time_s"]) if r["solved"] else math.inf for r in records]


def make_row(problem: str, planner: str, records: Sequence[Record]) -> Row:
    """The row of ``records`` (the runs of one planner on one problem)."""
    times = times_of(records)
    solved = [r for r in records if r["solved"]]
    lengths = [float(r["length"]) for r in solved if r.get("length") is not None]
    checks = [float(r["checks"]) for r in records if r.get("checks") is not None]
    return Row(
        problem=problem,
        planner=planner,
        runs=len(records),
        solved=len(solved),
        time_limit=max(float(r["time_limit"]) for r in records),
        times=tuple(times),
        median_s=median(times),
        interval=bootstrap_median(times),
        certified=sum(r.get("certified") is True for r in solved),
        rejected=sum(r.get("certified") is False for r in solved),
        real_collisions=sum(
            r.get("certified") is False and (r.get("real_collision_motions") or 0) > 0
            for r in solved
        ),
        unchecked=sum(r.get("certified") is None for r in solved),
        unfinished=sum(r["status"] in UNFINISHED for r in records),
        median_length=float(np.median(lengths)) if lengths else None,
        median_checks=float(np.median(checks)) if checks else None,
    )


def rows_of(records: Sequence[Record]) -> list[Row]:
    """One row per (problem, planner), problems in name order, planners in the order of
    their first record."""
    problems = sorted({r["problem"] for r in records})
    planners = list(dict.fromkeys(r["planner"] for r in records))
    rows = []
    for problem in problems:
        for planner in planners:
            rs = [r for r in records if r["problem"] == problem and r["planner"] == planner]
            if rs:
                rows.append(make_row(problem, planner, rs))
    return rows


def best(rows: Sequence[Row], problem: str, fam: str) -> Row | None:
    """The best row of family ``fam`` on ``problem`` (most solved, then fastest median)."""
    mine = [r for r in rows if r.problem == problem and r.family == fam]
    return min(mine, key=lambda r: (-r.solved, r.median_s), default=None)


@dataclass(frozen=True)
class Ratio:
    """median(ours) / median(theirs) with its 95 % bootstrap interval. ``bound`` "<" or
    ">" when one median is past its time limit: ``value`` is then the bound that the
    limit gives (ours / their limit, or our limit / theirs) and the interval is not
    meaningful; NaN when both are."""

    value: float
    low: float
    high: float
    bound: str = ""


def ratio(ours: Row, theirs: Row) -> Ratio:
    """Our median time over theirs (see ``Ratio`` for unsolved medians)."""
    lo, hi = ratio_interval(list(ours.times), list(theirs.times))
    a, b = ours.median_s, theirs.median_s
    if math.isinf(a) and math.isinf(b):
        return Ratio(math.nan, lo, hi)
    if math.isinf(b):
        return Ratio(a / theirs.time_limit, lo, hi, "<")
    if math.isinf(a):
        return Ratio(ours.time_limit / b, lo, hi, ">")
    return Ratio(a / b if b > 0 else math.inf, lo, hi)


def our_ratios(rows: Sequence[Row], problem: str) -> dict[str, tuple[Row, Ratio] | None]:
    """For "py" and "cpp": the family's best row on ``problem`` and our ratio to it
    (None when ours or that family did not run)."""
    ours = next((r for r in rows if r.problem == problem and r.planner == OURS), None)
    out: dict[str, tuple[Row, Ratio] | None] = {}
    for fam in ("py", "cpp"):
        theirs = best(rows, problem, fam)
        out[fam] = None if ours is None or theirs is None else (theirs, ratio(ours, theirs))
    return out


__all__ = ["Row", "Ratio", "times_of", "make_row", "rows_of", "best", "ratio", "our_ratios"]
