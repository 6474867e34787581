"""The summary of ``make bench``: tables, the best OMPL planner per metric, targets, plots.

Everything here reads run records (``results.json``'s ``runs``) and writes nothing
(``benchmarks.race.plot.write_outputs`` writes the files). The table is declared as data
(:data:`ROWS`), and
so are the targets (:data:`TARGETS`): each row or target is one small entry, each section
of ``summary.md`` one small function.

Conventions: times count a run without one (unsolved, or not certified) as +inf, so a
median over runs that mostly failed is infinite and shown as ``> T`` (the time limit);
other metrics are over solved runs only. Ratios are ours over the best OMPL planner's
median for that metric, with a 95 % percentile-bootstrap interval (:func:`ratio_interval`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from benchmarks.race.ompl_planners import OMPL_PLANNERS

Run = dict[str, Any]

OURS: tuple[str, ...] = ("ours", "ours-parallel")
THEIRS: tuple[str, ...] = tuple(OMPL_PLANNERS)
PLANNERS: tuple[str, ...] = OURS + THEIRS

#: the issue's targets (issue 10)
TIME_RATIO_TARGET = 0.4


# ---------------------------------------------------------------------------------------
# statistics


def _boot_medians(vals: list[float], n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """Medians of ``n_boot`` resamples (with replacement) of ``vals`` (+inf allowed)."""
    a = np.asarray(vals, dtype=np.float64)
    if a.size == 0:
        raise ValueError("a bootstrap interval needs a non-empty sample")
    return np.median(a[rng.integers(0, a.size, size=(n_boot, a.size))], axis=1)


def _interval(r: np.ndarray) -> tuple[float, float]:
    """The 2.5 % and 97.5 % order statistics of bootstrap values (no interpolation: an
    interpolation between inf and inf is nan)."""
    r = np.where(np.isfinite(r), r, np.inf)
    return float(np.quantile(r, 0.025, method="lower")), float(
        np.quantile(r, 0.975, method="higher")
    )


def ratio_interval(
    ours: list[float], theirs: list[float], n_boot: int = 2000, seed: int = 0
) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of median(ours) / median(theirs).

    Both samples are resampled with replacement, independently, ``n_boot`` times (fixed
    ``seed``: the same runs give the same interval). Unsolved runs (+inf) stay in the
    samples, as in the medians; a resample whose ratio is not finite counts as +inf.
    """
    if not ours or not theirs:
        raise ValueError("ratio_interval needs two non-empty samples")
    rng = np.random.default_rng(seed)
    a, b = _boot_medians(ours, n_boot, rng), _boot_medians(theirs, n_boot, rng)
    with np.errstate(invalid="ignore", divide="ignore"):
        return _interval(a / b)


def median_interval(vals: list[float], n_boot: int = 2000, seed: int = 0) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of median(vals) (+inf kept, as in the medians)."""
    return _interval(_boot_medians(vals, n_boot, np.random.default_rng(seed)))


def median(vals: list[float]) -> float | None:
    """Median of ``vals`` (+inf allowed: the middle order statistic), None when empty."""
    if not vals:
        return None
    s = sorted(vals)
    n = len(s)
    if n % 2:
        return float(s[n // 2])
    return 0.5 * (s[n // 2 - 1] + s[n // 2])


def _fmt(v: float | None, digits: int = 2, limit: float | None = None) -> str:
    if v is None:
        return "–"
    if math.isinf(v):
        return f"> {limit:g}" if limit is not None else "∞"
    if abs(v) >= 1000:
        return f"{v:,.0f}"
    return f"{v:.{digits}f}"


# ---------------------------------------------------------------------------------------
# the table, as data

Kind = Literal["time", "length", "value", "count"]


@dataclass(frozen=True)
class Row:
    """One metric row of the table.

    ``kind``: "time" or "length" (a run without the value counts as +inf: a planner
    that solves fewer than half of the seeds has no finite median), "value" (solved runs
    only) or "count" (runs whose field is true). ``best``: name the best OMPL planner on
    this row ("min" or "max" of its median or count). ``versus``: show ours' median over
    the best OMPL planner's median of this key (the row's own key, or another one).
    """

    label: str
    key: str
    kind: Kind
    digits: int = 0
    best: Literal["min", "max"] | None = None
    versus: str | None = None


ROWS: tuple[Row, ...] = (
    Row("solved", "solved", "count", best="max"),
    Row("certified (raw path)", "certified", "count"),
    Row("certified (shortened path)", "shortened_certified", "count"),
    Row("time to any path (s)", "time_to_path_s", "time", 2, "min", "time_to_path_s"),
    Row("time to certified path (s)", "time_to_certified_s", "time", 2, "min", "time_to_path_s"),
    Row("set-down certification (s)", "appended_certification_s", "value", 3),
    Row("discrete checks", "checks", "value"),
    Row("tree / roadmap vertices", "vertices", "value"),
    Row("path length, first found (mm)", "first_path_length_mm", "value"),
    Row("path length, raw (mm)", "length_mm", "value"),
    Row("rotation, raw (deg)", "rotation_deg", "value"),
    Row(
        "path length, shortened (mm)",
        "shortened_length_mm",
        "length",
        0,
        "min",
        "shortened_length_mm",
    ),
    Row("rotation, shortened (deg)", "shortened_rotation_deg", "value"),
    Row("min clearance, raw path (mm)", "min_clearance_mm", "value", 3),
)

#: the metrics the summary names a best OMPL planner for (the rows with ``best``)
BEST_ROWS: tuple[Row, ...] = tuple(r for r in ROWS if r.best)


def sample(runs: list[Run], key: str, kind: Kind) -> list[float]:
    """The values of ``key`` over ``runs`` as the row kind counts them."""
    if kind in ("time", "length"):
        return [float(r[key]) if r.get(key) is not None else math.inf for r in runs]
    if kind == "count":
        return [1.0 if r.get(key) else 0.0 for r in runs]
    return [float(r[key]) for r in runs if r.get("solved") and r.get(key) is not None]


@dataclass
class Bench:
    """The runs of one benchmark grouped by planner, with its configuration."""

    by: dict[str, list[Run]]
    config: dict[str, Any]

    @classmethod
    def of(cls, runs: list[Run], config: dict[str, Any]) -> Bench:
        """Group ``runs`` by planner (in :data:`PLANNERS` order)."""
        names = [p for p in PLANNERS if any(r["planner"] == p for r in runs)]
        return cls({p: [r for r in runs if r["planner"] == p] for p in names}, config)

    @property
    def planners(self) -> list[str]:
        """Every planner that ran."""
        return list(self.by)

    @property
    def ours(self) -> list[str]:
        """Our rows that ran."""
        return [p for p in self.by if p in OURS]

    @property
    def theirs(self) -> list[str]:
        """OMPL rows that ran."""
        return [p for p in self.by if p in THEIRS]

    @property
    def limit(self) -> float:
        """The per-run time limit (s)."""
        return float(self.config["time_limit_s"])

    def values(self, planner: str, key: str, kind: Kind) -> list[float]:
        """:func:`sample` of one planner's runs."""
        return sample(self.by[planner], key, kind)

    def stat(self, planner: str, key: str, kind: Kind) -> float | None:
        """The row statistic: a count for "count" rows, else the median."""
        vals = self.values(planner, key, kind)
        return float(sum(vals)) if kind == "count" else median(vals)

    def best(self, key: str, kind: Kind, how: str = "min") -> tuple[str | None, float | None]:
        """The best OMPL planner on a metric and its statistic; ties go to the faster
        median time to any path (then the planner order)."""
        scored = []
        for p in self.theirs:
            v = self.stat(p, key, kind)
            if v is not None:
                tie = median(self.values(p, "time_to_path_s", "time"))
                scored.append((-v if how == "max" else v, math.inf if tie is None else tie, p))
        if not scored:
            return None, None
        _, _, p = min(scored)
        return p, self.stat(p, key, kind)

    def best_of(self, row: Row) -> tuple[str | None, float | None]:
        """The best OMPL planner of a row with ``best``."""
        return self.best(row.key, row.kind, row.best or "min")

    def versus(self, key: str) -> tuple[str | None, float | None]:
        """The OMPL planner ours is compared with on ``key``: the one of the :data:`ROWS`
        entry for that key (best by its ``best`` rule)."""
        row = next(r for r in ROWS if r.key == key)
        return self.best_of(row)


def _cell(bench: Bench, planner: str, row: Row) -> str:
    vals = bench.values(planner, row.key, row.kind)
    if row.kind == "count":
        return f"{int(sum(vals))}/{len(vals)}"
    if not vals:
        return "–"
    limit = bench.limit if row.kind == "time" else None
    med = median(vals)
    return (
        f"{_fmt(med, row.digits, limit)} "
        f"({_fmt(min(vals), row.digits, limit)}–{_fmt(max(vals), row.digits, limit)})"
    )


def _best_cell(bench: Bench, row: Row) -> str:
    if not row.best:
        return ""
    p, v = bench.best_of(row)
    if p is None:
        return "–"
    if row.kind == "count":
        return f"{p} ({int(v or 0)}/{len(bench.by[p])})"
    return f"{p} ({_fmt(v, row.digits, bench.limit if row.kind == 'time' else None)})"


def _ratio_cell(bench: Bench, ours: str, row: Row) -> str:
    if not row.versus:
        return ""
    p, ref = bench.versus(row.versus)
    mine = bench.stat(ours, row.key, row.kind)
    if p is None or mine is None or ref is None or ref == 0 or math.isinf(ref):
        return "–"
    return f"{mine / ref:.2f}× ({p})" if math.isfinite(mine) else f"∞ ({p})"


def table_lines(bench: Bench) -> list[str]:
    """The metric table: one column per planner, the best OMPL planner, and ours / best."""
    ratio_cols = [f"{p} / best OMPL" for p in bench.ours] if bench.theirs else []
    cols = bench.planners + (["best OMPL"] if bench.theirs else []) + ratio_cols
    lines = [
        "| metric | " + " | ".join(cols) + " |",
        "| --- | " + " | ".join("---" for _ in cols) + " |",
    ]
    for row in ROWS:
        cells = [_cell(bench, p, row) for p in bench.planners]
        if bench.theirs:
            cells.append(_best_cell(bench, row))
            cells += [_ratio_cell(bench, p, row) for p in bench.ours]
        lines.append(f"| {row.label} | " + " | ".join(cells) + " |")
    return lines


def interval_lines(bench: Bench) -> list[str]:
    """Per planner, the median of each time and length row with its 95 % bootstrap
    interval (:func:`median_interval`)."""
    rows = [r for r in ROWS if r.kind in ("time", "length")]
    lines = [
        "| planner | " + " | ".join(r.label for r in rows) + " |",
        "| --- | " + " | ".join("---" for _ in rows) + " |",
    ]
    for p in bench.planners:
        cells = []
        for r in rows:
            vals = bench.values(p, r.key, r.kind)
            limit = bench.limit if r.kind == "time" else None
            lo, hi = median_interval(vals)
            cells.append(
                f"{_fmt(median(vals), r.digits, limit)} "
                f"[{_fmt(lo, r.digits, limit)}, {_fmt(hi, r.digits, limit)}]"
            )
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    return lines


def best_ompl(bench: Bench) -> dict[str, Any]:
    """The best OMPL planner per named metric, as data (``results.json``'s summary)."""
    out = {}
    for row in BEST_ROWS:
        p, v = bench.best_of(row)
        out[row.key] = {
            "metric": row.label,
            "planner": p,
            "value": v,
            "rule": f"{row.best} of the {'count' if row.kind == 'count' else 'median'}",
        }
    return out


# ---------------------------------------------------------------------------------------
# targets, as data


def _met(ok: bool | None) -> str:
    return "yes" if ok else "no" if ok is not None else "n/a"


def _ratio_text(bench: Bench, ours: str, key: str, ref_key: str, kind: Kind) -> tuple[str, Any]:
    """'ratio r× (95 % bootstrap interval lo–hi×)' of ours' ``key`` over the best OMPL
    planner's ``ref_key`` and the ratio as data (None when it is not finite)."""
    p, ref = bench.versus(ref_key)
    mine = bench.stat(ours, key, kind)
    if p is None or mine is None or ref is None or not (math.isfinite(mine) and ref > 0):
        return "", None
    if math.isinf(ref):
        return f"; ratio 0× ({p} has no median)", {"ratio": 0.0, "interval": [0.0, 0.0]}
    lo, hi = ratio_interval(bench.values(ours, key, kind), bench.values(p, ref_key, kind))
    return (
        f"; ratio {mine / ref:.2f}× (95 % bootstrap interval {lo:.2f}–{_fmt(hi)}×)",
        {"ratio": mine / ref, "interval": [lo, hi], "versus": p},
    )


def target_time(bench: Bench, p: str) -> dict[str, Any]:
    """Median time to a certified path ≤ 0.4× the best OMPL median time to any path."""
    best, ref = bench.versus("time_to_path_s")
    mine = bench.stat(p, "time_to_certified_s", "time")
    out: dict[str, Any] = {
        "target": f"median time to certified path ≤ {TIME_RATIO_TARGET:g}× the best OMPL "
        "planner's median time to any path",
        "planner": p,
    }
    if best is None or mine is None or ref is None:
        return out | {"result": "no OMPL rows", "met": None}
    text, data = _ratio_text(bench, p, "time_to_certified_s", "time_to_path_s", "time")
    met = math.isfinite(mine) and (math.isinf(ref) or mine <= TIME_RATIO_TARGET * ref)
    result = (
        f"median {_fmt(mine, 2, bench.limit)} s vs {TIME_RATIO_TARGET:g} × "
        f"{_fmt(ref, 2, bench.limit)} s ({best}){text}"
    )
    return out | {"result": result, "met": bool(met), "ratio": data}


def target_solved(bench: Bench, p: str) -> dict[str, Any]:
    """Every seed solved (a certified path within the time limit)."""
    n = int(bench.config["n"])
    done = sum(1 for r in bench.by[p] if r.get("time_to_certified_s") is not None)
    return {
        "target": f"{n}/{n} solved (certified within {bench.limit:g} s)",
        "planner": p,
        "result": f"{done}/{len(bench.by[p])}",
        "met": done == len(bench.by[p]) == n,
    }


def target_certified(bench: Bench, p: str) -> dict[str, Any]:
    """No path of ours fails our certified re-check."""
    solved = [r for r in bench.by[p] if r.get("solved")]
    bad = sum(1 for r in solved if not r.get("certified"))
    sbad = sum(1 for r in solved if r.get("shortened_certified") is False)
    return {
        "target": "0 uncertified paths",
        "planner": p,
        "result": f"{bad} raw, {sbad} shortened",
        "met": bad == 0 and sbad == 0,
    }


def target_length(bench: Bench, p: str) -> dict[str, Any]:
    """Shortened length ≤ the best OMPL planner's simplified median."""
    best, ref = bench.versus("shortened_length_mm")
    mine = bench.stat(p, "shortened_length_mm", "length")
    out: dict[str, Any] = {
        "target": "shortened length ≤ the best OMPL planner's simplifyMax median",
        "planner": p,
    }
    if best is None or mine is None or ref is None:
        return out | {"result": "–", "met": None}
    text, data = _ratio_text(bench, p, "shortened_length_mm", "shortened_length_mm", "length")
    return out | {
        "result": f"{_fmt(mine, 0)} mm vs {_fmt(ref, 0)} mm ({best}){text}",
        "met": bool(mine <= ref),
        "ratio": data,
    }


TARGETS: tuple[Callable[[Bench, str], dict[str, Any]], ...] = (
    target_time,
    target_solved,
    target_certified,
    target_length,
)


def targets(bench: Bench) -> list[dict[str, Any]]:
    """Every target for each of our rows."""
    return [t(bench, p) for p in bench.ours for t in TARGETS]


def target_lines(items: list[dict[str, Any]]) -> list[str]:
    """The targets table."""
    lines = ["| target | row | result | met |", "| --- | --- | --- | --- |"]
    lines += [
        f"| {t['target']} | {t['planner']} | {t['result']} | {_met(t['met'])} |" for t in items
    ]
    return lines


# ---------------------------------------------------------------------------------------
# other sections


def header_lines(bench: Bench, runs: list[Run], machine: dict[str, Any], date: str) -> list[str]:
    """Date, machine, seeds, task and code of the run."""
    cfg = bench.config
    lines = [
        f"- date: {date}",
        f"- machine: {machine.get('cpu')} ({machine.get('cores')} cores, host "
        f"{machine.get('host')}, load at start {machine.get('load_average_at_start')})",
        f"- seeds: {cfg['n']} per planner from {cfg['seed_base']}; time limit "
        f"{bench.limit:g} s per run; each seed runs every planner in turn, the order "
        "rotated seed by seed",
        f"- problem: {cfg.get('problem_file') or cfg.get('bench_problem')}; moving "
        f"{cfg.get('moving')}",
        f"- code: {cfg.get('code_version')}",
    ]
    loads = [r["load_average_1min_before"] for r in runs if r.get("load_average_1min_before")]
    if loads:
        lines.append(
            f"- machine load (1-min load average before each run, {machine.get('cores')} "
            f"cores): median {np.median(loads):.2f}, range {min(loads):.2f}–{max(loads):.2f} "
            "(a shared machine: a load above the core count slows every planner)"
        )
    return lines


def task_lines(problem: dict[str, Any] | None) -> list[str]:
    """The task every planner solved, as the problem states it."""
    if not problem:
        return []

    def pose(p: list[float]) -> str:
        return "[" + ", ".join(f"{v:.4g}" for v in p) + "]"

    lines = [
        f"- start (exact, touching): {pose(problem['start_pose'])}; "
        f"{len(problem['prefix'])} prefix pose(s), {problem['flagged_segments']} flagged "
        "release segment(s)",
        f"- every planner plans from {pose(problem['plan_start'])} to {pose(problem['plan_goal'])}",
    ]
    if problem["plan_goal"] != problem["goal_pose"]:
        lines.append(
            f"- then the same set-down to the goal {pose(problem['goal_pose'])}, certified "
            "and charged to every planner's times"
        )
    return lines


def _graze_line(r: Run, g: dict[str, Any], which: str) -> str:
    vol = g.get("max_intersection_volume_mm3")
    depth = g.get("depth_estimate_mm")
    spacing = g.get("sample_spacing_mm", 0.0)
    length = g.get("colliding_length_mm", (g.get("colliding_samples") or 0) * spacing)
    into = ", ".join(g.get("colliding_bodies") or [])
    return (
        f"  - seed {r['seed']}, {which} path, segment {g['segment']}: in collision over ≈ "
        f"{length:.2f} mm of body-point motion ({g.get('colliding_samples')} of "
        f"{g.get('samples')} samples at {spacing:.2f} mm; first to last "
        f"{g.get('colliding_stretch_mm', 0):.2f} mm)"
        + (f", into {into}" if into else "")
        + (f", max intersection volume {vol:.3g} mm³" if vol is not None else "")
        + (f", depth ≈ {depth:.3f} mm" if depth is not None else "")
    )


def failure_lines(bench: Bench) -> list[str]:
    """Per planner: how many raw and shortened paths fail certification, and where."""
    lines = []
    for p, runs in bench.by.items():
        solved = [r for r in runs if r.get("solved")]
        bad = [r for r in solved if not r.get("certified")]
        sbad = [r for r in solved if r.get("shortened_certified") is False]
        lines.append(
            f"- {p}: {len(bad)}/{len(solved)} raw paths and {len(sbad)}/{len(solved)} "
            "shortened paths of the solved runs fail our certified check"
        )
        for r in sorted(bad + [r for r in sbad if r not in bad], key=lambda x: x["seed"]):
            lines += [_graze_line(r, g, "raw") for g in r.get("grazing") or []]
            lines += [_graze_line(r, g, "shortened") for g in r.get("shortened_grazing") or []]
    return lines


def error_lines(runs: list[Run]) -> list[str]:
    """The runs that ended in an error."""
    errors = [f"- {r['planner']} seed {r['seed']}: {r['error']}" for r in runs if r.get("error")]
    return ["", "## Errors", "", *errors] if errors else []


NOTES = (
    "Cells: median (min–max). Times count unsolved/uncertified runs as the time limit "
    "exceeded (`> T`), and shortened lengths count them as infinitely long (`∞`: a planner "
    "that solves fewer than half of the seeds has no median length); other metrics are "
    "over solved runs. 'best OMPL' names the best OMPL planner on that metric (most solved; "
    "least median time; least median shortened length); the ratio columns divide our "
    "median by that planner's median (for time to certified path: by the best median time "
    "to *any* path, as the target says).",
    "The same task for all: every planner plans from the same start (the free end of the "
    "release or of its lift-off) to the same goal (the approach pose when the problem has "
    "a set-down), and every path is completed the same way: the exact start and the "
    "release before it (setup, outside everyone's clock), the set-down after it. The "
    "set-down is charged to every planner alike: its discrete check to the time to any "
    "path, its certification to the time to a certified path.",
    "How certified: every path (ours and OMPL's, raw and shortened) is re-checked segment "
    "by segment with `CollisionWorld.motion_is_free` (the certified, tunnelling-free "
    "check); the release's first segment, out of the touching start, is proven by the "
    "release search instead. OMPL plans the pose of a frame at the body's reference point, so its "
    "interpolation is exactly the one certified. For OMPL, time to certified path = time "
    "to path + the certification of its path, when every segment passes; for ours, the "
    "planner's own time to its certified path + the set-down's certification.",
    "Setup: each run is a fresh worker process; loading the world, the release search and "
    "goal resolution happen before the clock starts, for every planner. OMPL planners run "
    "untuned (their own defaults; SO(3) weight 2 × body radius) and stop at the first "
    "exact solution or the time limit. Checks: discrete pose checks while planning (for "
    "OMPL, state validity calls during the solve). Lengths: 'first found' is the tree "
    "path as first found; 'raw' is what the planner returns before shortening (ours: "
    "pre-smoothed while certifying lazily; OMPL: the same as first found); 'shortened' is "
    "after our shortcutting / OMPL's simplifyMax.",
)


@dataclass(frozen=True)
class Section:
    """One section of summary.md: its ``heading`` ("" for none) and its ``lines`` from the
    bench, the runs and the targets."""

    heading: str
    lines: Callable[[Bench, list[Run], list[dict[str, Any]]], list[str]]


#: summary.md after its header and task lines, section by section
SECTIONS: tuple[Section, ...] = (
    Section("", lambda bench, runs, items: [NOTES[0], "", *table_lines(bench)]),
    Section(
        "Medians with 95 % bootstrap intervals", lambda bench, runs, items: interval_lines(bench)
    ),
    Section("Targets (issue 10)", lambda bench, runs, items: target_lines(items)),
    Section(
        "Certification failures",
        lambda bench, runs, items: [*failure_lines(bench), *error_lines(runs)],
    ),
)


def summarize(
    runs: list[Run], config: dict[str, Any], machine: dict[str, Any], date: str
) -> tuple[str, dict[str, Any]]:
    """Return the Markdown summary (the header, the task, ``SECTIONS``, the notes) and its
    data (best OMPL planner per metric, targets)."""
    bench = Bench.of(runs, config)
    items = targets(bench)
    lines = [
        "# Benchmark: ours vs OMPL",
        "",
        *header_lines(bench, runs, machine, date),
        *task_lines(config.get("problem")),
    ]
    for section in SECTIONS:
        lines += ["", f"## {section.heading}", ""] if section.heading else [""]
        lines += section.lines(bench, runs, items)
    lines += ["", *[line for note in NOTES[1:] for line in (note, "")]]
    return "\n".join(lines), {"best_ompl": best_ompl(bench), "targets": items}
