"""``times.png`` of ``make bench``: per planner, the metrics a best OMPL planner is named for.

One panel per :data:`benchmarks.race.summary.ROWS` entry with a ``best`` rule (time to any
path, time to a certified path, shortened length): every run as a dot over a box plot,
runs without a time as a red × at the time limit, the best OMPL planner marked ★ and named
in the panel's title.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.race.summary import ROWS, Bench, Row, Run, summarize
from geometry.formats.atomic import atomic_path, write_text_atomic

PANELS: tuple[Row, ...] = tuple(r for r in ROWS if r.best and r.kind != "count")


def _panel(ax: Any, bench: Bench, row: Row) -> None:
    """One strip/box panel of a row over every planner; misses drawn as red × at the limit."""
    planners = bench.planners
    best, _ = bench.best_of(row)
    data = []
    for j, p in enumerate(planners):
        vals = [r.get(row.key) for r in bench.by[p]]
        ok = [float(v) for v in vals if v is not None]
        data.append(ok if ok else [np.nan])
        jitter = np.random.default_rng(j).uniform(-0.12, 0.12, len(ok))
        ax.scatter(j + 1 + jitter, ok, s=12, alpha=0.7, zorder=3)
        miss = len(vals) - len(ok)
        if miss and row.kind == "time":
            ax.scatter([j + 1] * miss, [bench.limit] * miss, marker="x", color="red", zorder=4)
            ax.annotate(f"{miss}×", (j + 1.15, bench.limit), color="red", fontsize=8)
        elif miss:
            at = ("data", "axes fraction")
            ax.annotate(f"{miss}× none", (j + 1, 0.97), xycoords=at, color="red", fontsize=8)
    ax.boxplot(data, showfliers=False)
    labels = [f"★ {p}" if p == best else p for p in planners]
    ax.set_xticks(range(1, len(planners) + 1), labels, rotation=35, ha="right", fontsize=8)
    if row.kind == "time":
        ax.axhline(bench.limit, color="red", lw=0.8, ls="--")
        ax.set_yscale("log")
    ax.set_title(f"{row.label}\nbest OMPL: {best or '–'}", fontsize=10)
    ax.grid(True, which="both", axis="y", alpha=0.3)


def plot_times(runs: list[Run], config: dict[str, Any], dest: Path) -> None:
    """Write ``times.png``: time to any path, time to certified path and shortened length
    per planner, the best OMPL planner of each marked ★ and named in the panel title."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bench = Bench.of(runs, config)
    fig, axes = plt.subplots(1, len(PANELS), figsize=(5.2 * len(PANELS), 4.8))
    for ax, row in zip(np.atleast_1d(axes), PANELS, strict=True):
        _panel(ax, bench, row)
    fig.suptitle("Per planner, same task (red ×: none within the time limit; ★: best OMPL)")
    fig.tight_layout()
    with atomic_path(dest) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def write_outputs(
    out: Path, runs: list[Run], config: dict[str, Any], machine: dict[str, Any], date: str
) -> dict[str, Any]:
    """Write ``summary.md`` and ``times.png``; return the summary data."""
    text, data = summarize(runs, config, machine, date)
    write_text_atomic(out / "summary.md", text)
    plot_times(runs, config, out / "times.png")
    return data
