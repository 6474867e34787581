"""OMPL benchmark logs from the C++ runner's runs (one experiment per problem).

Each planner becomes a ``geometric_<name>`` block (OMPL's naming) whose runs carry the
properties OMPL's Benchmark records that the runner measures (time, solved, status,
approximate solution, graph states and motions, solution length and segments, memory)
plus ``collision checks`` and ``seed``, and, when given, ``certified`` (our certificate's
verdict on the returned path: 1 certified, 0 rejected, empty without a path). ``solved``
is OMPL's exact solution flag.
"""

from __future__ import annotations

import platform
from collections.abc import Mapping, Sequence
from datetime import datetime

from benchmarks.cpp_runner import CppRun
from benchmarks.ompl_log import STATUS_NAMES, ExperimentLog, PlannerLog

#: run properties in OMPL's order (sorted by name, as saveResultsToStream writes them)
RUN_PROPERTIES = (
    "approximate solution BOOLEAN",
    "certified BOOLEAN",
    "collision checks INTEGER",
    "graph motions INTEGER",
    "graph states INTEGER",
    "memory REAL",
    "seed INTEGER",
    "solution length REAL",
    "solution segments INTEGER",
    "solved BOOLEAN",
    "status ENUM",
    "time REAL",
)


def _status_index(status: str) -> str:
    return str(STATUS_NAMES.index(status)) if status in STATUS_NAMES else "7"  # Crash


def _flag(value: bool | None) -> str:
    return "" if value is None else str(int(bool(value)))


def _run_values(run: CppRun, certified: bool | None) -> list[str]:
    r = run.result
    segments = "" if run.path is None else str(len(run.path) - 1)
    length = r.get("path_length")
    values = {
        "approximate solution BOOLEAN": _flag(run.approximate),
        "certified BOOLEAN": _flag(certified),
        "collision checks INTEGER": str(run.collision_checks),
        "graph motions INTEGER": str(r.get("graph_motions", "")),
        "graph states INTEGER": str(run.graph_states),
        "memory REAL": "" if r.get("peak_rss_mb") is None else repr(float(r["peak_rss_mb"])),
        "seed INTEGER": str(run.seed),
        "solution length REAL": "" if length is None else repr(float(length)),
        "solution segments INTEGER": segments,
        "solved BOOLEAN": _flag(run.solved),
        "status ENUM": _status_index(run.status),
        "time REAL": repr(float(run.time_s)),
    }
    return [values[p] for p in RUN_PROPERTIES]


def log_from_runs(
    name: str,
    runs: Sequence[CppRun],
    certified: Mapping[tuple[str, int], bool | None] | None = None,
    setup: str = "",
    total_time_s: float | None = None,
) -> ExperimentLog:
    """An ExperimentLog of ``runs`` (one problem); ``certified`` maps (planner, seed) to
    our certificate's verdict on that run's path."""
    verdicts = certified or {}
    planners: dict[str, PlannerLog] = {}
    for run in runs:
        block = planners.setdefault(
            run.planner, PlannerLog(name=f"geometric_{run.planner}", properties=[*RUN_PROPERTIES])
        )
        block.runs.append(_run_values(run, verdicts.get((run.planner, run.seed))))
    limits = {float(run.result.get("time_limit", run.time_s)) for run in runs}
    counts = {len(p.runs) for p in planners.values()}
    return ExperimentLog(
        name=name,
        version=str(runs[0].result.get("ompl_version", "1.5.2")) if runs else "1.5.2",
        host=platform.node() or "UNKNOWN",
        start_time=datetime.now().strftime("%Y-%m-%d %H:%M:%S"),
        setup=setup,
        seed=str(min((run.seed for run in runs), default=0)),
        time_limit=repr(max(limits, default=0.0)),
        memory_limit="0",
        run_count=str(max(counts)) if len(counts) == 1 else None,
        total_time=repr(
            float(total_time_s if total_time_s is not None else sum(r.time_s for r in runs))
        ),
        planners=list(planners.values()),
    )


__all__ = ["RUN_PROPERTIES", "log_from_runs"]
