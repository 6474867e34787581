"""The files a suite run writes: OMPL logs, the Planner Arena database, results, a plot.

In ``OUT``: ``<problem>.log`` (OMPL's benchmark log format, one experiment per problem,
one block per planner: ``ours``, ``pyompl_<Name>``, ``geometric_<Name>``), ``arena.db``
(built from those logs, for ``plannerarena``), ``results.json`` (strict JSON: the run's
facts and every record), ``summary.md`` and ``times.png`` (time distributions per problem
and planner, off-screen). Every file is written atomically.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.arena_db import build_database
from benchmarks.ompl_log import STATUS_NAMES, ExperimentLog, write_log
from benchmarks.run_log import experiment_log, run_row
from benchmarks.suite.record import FIELDS
from benchmarks.suite.spec import family, planner_name
from benchmarks.suite.stats import Row, rows_of
from benchmarks.suite.summary import summary_text
from geometry.formats.atomic import atomic_path, write_text_atomic
from geometry.formats.jsonio import json_text

Record = dict[str, Any]
LOG_PREFIX = {"ours": "", "py": "pyompl_", "cpp": "geometric_"}


def log_name(label: str) -> str:
    """A planner label's name in the OMPL log ("ours", "pyompl_RRT", "geometric_RRT")."""
    return LOG_PREFIX[family(label)] + planner_name(label)


def _status(record: Record) -> str:
    status = str(record["status"])
    if status in STATUS_NAMES:
        return status
    return "Abort" if status == "Killed" else "Crash"


def problem_log(problem: str, records: Sequence[Record]) -> ExperimentLog:
    """The OMPL log of one problem's records."""
    blocks: dict[str, list[list[str]]] = {}
    for r in records:
        path_states = r.get("path_states")
        blocks.setdefault(log_name(r["planner"]), []).append(
            run_row(
                status=_status(r),
                solved=bool(r["solved"]),
                time_s=float(r["time_s"]),
                seed=int(r["seed"]),
                approximate=r["status"] == "Approximate solution",
                certified=r.get("certified"),
                collision_checks=r.get("checks"),
                graph_motions=r.get("graph_motions"),
                graph_states=r.get("graph_states"),
                memory_mb=r.get("memory_mb"),
                length=r.get("length"),
                segments=None if path_states is None else int(path_states) - 1,
            )
        )
    setup = "ours: our planner to a certified path; pyompl_*: OMPL 2.0.1 (PyPI) with a "
    setup += "python-fcl validity checker; geometric_*: OMPL 1.5.2 + FCL (C++ runner)"
    return experiment_log(
        problem,
        blocks,
        time_limit=max(float(r["time_limit"]) for r in records),
        seed=min(int(r["seed"]) for r in records),
        total_time_s=sum(float(r.get("wall_s") or r["time_s"]) for r in records),
        setup=setup,
    )


def plot_times(rows: Sequence[Row], dest: Path) -> None:
    """One panel per problem: each planner's run times (log scale) as points over a box,
    unsolved runs as red crosses at the time limit."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, NullFormatter

    old = tuple(int(x) for x in matplotlib.__version__.split(".")[:2]) < (3, 10)
    horizontal: dict[str, Any] = {"vert": False} if old else {"orientation": "horizontal"}
    problems = list(dict.fromkeys(r.problem for r in rows))
    n_planners = max(sum(r.problem == p for r in rows) for p in problems)
    cols = min(3, len(problems))
    lines = (len(problems) + cols - 1) // cols
    fig, axes = plt.subplots(
        lines, cols, figsize=(5.2 * cols, 0.28 * n_planners * lines + 1.5 * lines), squeeze=False
    )
    for ax, problem in zip(axes.flat, problems, strict=False):
        mine = [r for r in rows if r.problem == problem]
        limit = mine[0].time_limit
        for y, r in enumerate(mine):
            done = [t for t in r.times if np.isfinite(t)]
            jitter = np.random.default_rng(y).uniform(-0.18, 0.18, len(done))
            colour = (
                "black" if r.planner == "ours" else "tab:blue" if r.family == "py" else "tab:green"
            )
            ax.scatter(done, y + jitter, s=10, color=colour, alpha=0.7, zorder=3)
            if done:
                ax.boxplot(done, positions=[y], widths=0.6, showfliers=False, **horizontal)
            missed = r.runs - len(done)
            if missed:
                ax.scatter([limit], [y], marker="x", color="red", zorder=4)
                ax.annotate(f"{missed}×", (limit, y), xytext=(4, -3), textcoords="offset points",
                            color="red", fontsize=7)  # fmt: skip
        ax.axvline(limit, color="red", lw=0.7, ls="--")
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        fastest = min((t for r in mine for t in r.times if np.isfinite(t)), default=limit)
        ax.set_xlim(min(fastest, limit) / 2.0, limit * 1.6)
        ax.set_ylim(-0.7, len(mine) - 0.3)
        ax.set_yticks(range(len(mine)), [r.planner for r in mine], fontsize=7)
        ax.set_title(f"{problem} (limit {limit:g} s)", fontsize=9)
        ax.grid(True, which="both", axis="x", alpha=0.3)
        ax.set_xlabel("time to path, s (ours: certified)", fontsize=8)
    for ax in list(axes.flat)[len(problems) :]:
        ax.set_visible(False)
    fig.tight_layout()
    with atomic_path(dest) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)


def results_doc(records: Sequence[Record], header: dict[str, Any]) -> dict[str, Any]:
    """results.json's content: the run's facts and every record (fields in FIELDS order,
    then the family's extras, then the path)."""
    ordered = []
    for r in records:
        head = {k: r.get(k) for k in FIELDS}
        extra = {k: v for k, v in r.items() if k not in head and k != "path"}
        ordered.append({**head, **extra, "path": r.get("path")})
    return {**header, "runs": ordered}


def write_outputs(out: Path, records: Sequence[Record], header: dict[str, Any]) -> list[Row]:
    """Write every output of ``records`` into ``out``; return the summary's rows."""
    out.mkdir(parents=True, exist_ok=True)
    logs = []
    for problem in sorted({r["problem"] for r in records}):
        log = problem_log(problem, [r for r in records if r["problem"] == problem])
        write_log(out / f"{problem}.log", log)
        logs.append(log)
    build_database(out / "arena.db", logs)
    write_text_atomic(
        out / "results.json", json_text(results_doc(records, header), indent=1) + "\n"
    )
    rows = rows_of(records)
    write_text_atomic(out / "summary.md", summary_text(rows, header))
    plot_times(rows, out / "times.png")
    return rows


__all__ = ["log_name", "problem_log", "plot_times", "results_doc", "write_outputs"]
