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


def _real(value: float | None) -> str:
    return "" if value is None else repr(float(value))


def _int(value: int | None) -> str:
    return "" if value is None else str(int(value))


def run_row(
    *,
    status: str,
    solved: bool,
    time_s: float,
    seed: int,
    approximate: bool | None = None,
    certified: bool | None = None,
    collision_checks: int | None = None,
    graph_motions: int | None = None,
    graph_states: int | None = None,
    memory_mb: float | None = None,
    length: float | None = None,
    segments: int | None = None,
) -> list[str]:
    """One run's values in ``RUN_PROPERTIES`` order (None: the empty, missing value);
    ``status`` is a ``STATUS_NAMES`` entry (anything else is logged as "Crash")."""
    values = {
        "approximate solution BOOLEAN": _flag(approximate),
        "certified BOOLEAN": _flag(certified),
        "collision checks INTEGER": _int(collision_checks),
        "graph motions INTEGER": _int(graph_motions),
        "graph states INTEGER": _int(graph_states),
        "memory REAL": _real(memory_mb),
        "seed INTEGER": str(int(seed)),
        "solution length REAL": _real(length),
        "solution segments INTEGER": _int(segments),
        "solved BOOLEAN": _flag(solved),
        "status ENUM": _status_index(status),
        "time REAL": repr(float(time_s)),
    }
    return [values[p] for p in RUN_PROPERTIES]


def _run_values(run: CppRun, certified: bool | None) -> list[str]:
    r = run.result
    return run_row(
        status=run.status,
        solved=run.solved,
        time_s=run.time_s,
        seed=run.seed,
        approximate=run.approximate,
        certified=certified,
        collision_checks=run.collision_checks,
        graph_motions=r.get("graph_motions"),
        graph_states=run.graph_states,
        memory_mb=r.get("peak_rss_mb"),
        length=r.get("path_length"),
        segments=None if run.path is None else len(run.path) - 1,
    )


def experiment_log(
    name: str,
    blocks: Mapping[str, Sequence[Sequence[str]]],
    time_limit: float,
    seed: int,
    total_time_s: float,
    version: str = "1.5.2",
    setup: str = "",
) -> ExperimentLog:
    """An ExperimentLog of one problem: ``blocks`` maps a planner's log name to its runs'
    ``run_row`` values (the run count is written when every planner has as many runs)."""
    planners = [
        PlannerLog(name=n, properties=[*RUN_PROPERTIES], runs=[list(r) for r in rows])
        for n, rows in blocks.items()
    ]
    counts = {len(p.runs) for p in planners}
    return ExperimentLog(
        name=name,
        version=version,
        host=platform.node() or "UNKNOWN",
        start_time=datetime.now().strftime("%Y-%m-%d %H:%M:%S"),
        setup=setup,
        seed=str(seed),
        time_limit=repr(float(time_limit)),
        memory_limit="0",
        run_count=str(max(counts)) if len(counts) == 1 else None,
        total_time=repr(float(total_time_s)),
        planners=planners,
    )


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
    blocks: dict[str, list[list[str]]] = {}
    for run in runs:
        rows = blocks.setdefault(f"geometric_{run.planner}", [])
        rows.append(_run_values(run, verdicts.get((run.planner, run.seed))))
    limits = {float(run.result.get("time_limit", run.time_s)) for run in runs}
    return experiment_log(
        name,
        blocks,
        time_limit=max(limits, default=0.0),
        seed=min((run.seed for run in runs), default=0),
        total_time_s=total_time_s if total_time_s is not None else sum(r.time_s for r in runs),
        version=str(runs[0].result.get("ompl_version", "1.5.2")) if runs else "1.5.2",
        setup=setup,
    )


__all__ = ["RUN_PROPERTIES", "run_row", "experiment_log", "log_from_runs"]
