"""summary.md of a suite run: the overview, one table per problem, rejections per planner.

Pure text from ``stats.Row``s and the run's facts (``header``): the same records give the
same text, wherever and in whatever order the runs ran.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from benchmarks.suite.spec import OURS
from benchmarks.suite.stats import Ratio, Row, best, our_ratios, ratio


def fmt_time(v: float, limit: float | None = None) -> str:
    """Seconds with three significant decimals; "> limit" for +inf; "–" for NaN."""
    if math.isnan(v):
        return "–"
    if math.isinf(v):
        return f"> {limit:g}" if limit is not None else "∞"
    return f"{v:.3f}" if v < 10 else f"{v:.1f}"


def fmt_median(row: Row) -> str:
    """Median time and its interval, "0.12 [0.10, 0.15]"."""
    lo, hi = row.interval
    lim = row.time_limit
    return f"{fmt_time(row.median_s, lim)} [{fmt_time(lo, lim)}, {fmt_time(hi, lim)}]"


def fmt_ratio(r: Ratio | None) -> str:
    """A ratio and its interval, "0.41 [0.20, 0.90]"; "< 0.46" when their median is past
    the limit, "> 2.1" when ours is; "–" when both are."""
    if r is None or math.isnan(r.value):
        return "–"

    def one(v: float) -> str:
        return "∞" if math.isinf(v) else f"{v:.2f}" if v < 100 else f"{v:.0f}"

    if r.bound:  # one median past its limit: the bound the limit gives, no interval
        return f"{r.bound} {one(r.value)}"
    return f"{one(r.value)} [{one(r.low)}, {one(r.high)}]"


def _short(row: Row) -> str:
    return f"{row.planner.split(':', 1)[-1]} {row.solved}/{row.runs}, {fmt_median(row)}"


def overview(rows: Sequence[Row]) -> list[str]:
    """The table of every problem: ours, the best of each peer family, our ratios to them,
    and how many of the peers' paths our certificate rejects."""
    out = [
        "| problem (limit s) | ours: solved, median s [95 % CI] | best Python-OMPL | ours / it "
        "| best C++ OMPL | ours / it | peers' paths rejected / solved |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for problem in dict.fromkeys(r.problem for r in rows):
        mine = [r for r in rows if r.problem == problem]
        ours = next((r for r in mine if r.planner == OURS), None)
        ratios = our_ratios(rows, problem)
        cells = []
        for fam in ("py", "cpp"):
            got = ratios.get(fam)
            if got is None:
                b = best(rows, problem, fam)
                cells += [_short(b) if b else "–", "–"]
            else:
                cells += [_short(got[0]), fmt_ratio(got[1])]
        peers = [r for r in mine if r.planner != OURS]
        rejected = sum(r.rejected for r in peers)
        solved = sum(r.solved for r in peers)
        limit = max(r.time_limit for r in mine)
        ours_cell = f"{ours.solved}/{ours.runs}, {fmt_median(ours)}" if ours else "–"
        out.append(
            f"| {problem} ({limit:g}) | {ours_cell} | {' | '.join(cells)} | {rejected}/{solved} |"
        )
    return out


def problem_table(rows: Sequence[Row], problem: str) -> list[str]:
    """Every planner on ``problem``: solved, median time, our ratio to it, certificate
    verdicts, median length (OMPL's SE(3) metric) and checks, unfinished runs."""
    mine = [r for r in rows if r.problem == problem]
    ours = next((r for r in mine if r.planner == OURS), None)
    out = [
        f"### {problem} (time limit {mine[0].time_limit:g} s)",
        "",
        "| planner | solved | median time s [95 % CI] | ours / this [95 % CI] "
        "| certified / solved | rejected (real collisions) | median length | median checks "
        "| crashed / killed |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in mine:
        vs = "–" if ours is None or r is ours else fmt_ratio(ratio(ours, r))
        length = "–" if r.median_length is None else f"{r.median_length:.1f}"
        checks = "–" if r.median_checks is None else f"{r.median_checks:,.0f}"
        unchecked = f" ({r.unchecked} not checked)" if r.unchecked else ""
        out.append(
            f"| {r.planner} | {r.solved}/{r.runs} | {fmt_median(r)} | {vs} | "
            f"{r.certified}/{r.solved}{unchecked} | {r.rejected} ({r.real_collisions}) | "
            f"{length} | {checks} | {r.unfinished} |"
        )
    return out


def rejections(rows: Sequence[Row]) -> list[str]:
    """Per planner over all problems: solved paths, how many our certificate rejects and
    how many of those hold a real collision (a colliding pose between the planner's
    discrete checks), the rest being grazes closer than the certificate allows."""
    out = [
        "| planner | solved paths | rejected by our certificate | with a real collision |",
        "| --- | --- | --- | --- |",
    ]
    for planner in dict.fromkeys(r.planner for r in rows):
        rs = [r for r in rows if r.planner == planner]
        solved = sum(r.solved for r in rs)
        out.append(
            f"| {planner} | {solved} | {sum(r.rejected for r in rs)} | "
            f"{sum(r.real_collisions for r in rs)} |"
        )
    return out


def summary_text(rows: Sequence[Row], header: dict[str, Any]) -> str:
    """The whole summary.md: facts of the run, overview, per-problem tables, rejections."""
    facts = [f"- {k}: {v}" for k, v in header.items()]
    text = [
        "# Suite benchmark",
        "",
        *facts,
        "",
        "Times: ours to a *certified* path, the peers to any exact path; an unsolved run "
        'counts as +inf (a median above the limit reads "> limit"). Intervals: 95 % '
        "percentile bootstrap. Ratios: our median over the other's, both samples resampled. "
        "Best of a family: most solved, then lowest median. Every returned path, ours and "
        "theirs, was re-checked by our certificate; lengths in OMPL's SE(3) metric "
        "(position distance + half the rotation angle).",
        "",
        "## Overview",
        "",
        *overview(rows),
        "",
        "## Per problem",
        "",
    ]
    for problem in dict.fromkeys(r.problem for r in rows):
        text += [*problem_table(rows, problem), ""]
    text += ["## Paths our certificate rejects, per planner", "", *rejections(rows), ""]
    text += ["Time distributions: `times.png`.", ""]
    return "\n".join(text)


__all__ = ["fmt_time", "fmt_ratio", "overview", "problem_table", "summary_text"]
