"""A suite run's record: its fields, and strict JSON for it.

A record is a flat dict of plain data, one per (problem, planner, seed). ``status`` is one
of OMPL's status names ("Exact solution", "Timeout", "Approximate solution", ...) or, for a
run that did not finish, "Crash" (the process failed or exited without a record),
"Killed" (it outlived its time limit plus grace), "Out of memory" (it hit its address-space
limit); ``solved`` is an exact path found (ours: a certified one). ``time_s`` is the time to
that path (ours: to the certified path; the peers: to any path), the time spent otherwise.
"""

from __future__ import annotations

from typing import Any

from benchmarks.suite.spec import RunSpec, family

#: every field of a record, in the order results.json writes them
FIELDS = (
    "problem",
    "planner",
    "family",
    "seed",
    "time_limit",
    "status",
    "solved",
    "time_s",
    "time_to_path_s",
    "checks",
    "graph_states",
    "iterations",
    "path_states",
    "length",
    "ompl_length",
    "certified",
    "colliding_states",
    "rejected_motions",
    "real_collision_motions",
    "min_clearance",
    "certification_s",
    "memory_mb",
    "load_s",
    "wall_s",
    "error",
)
#: the fields that must be equal whichever worker ran the run (the rest are measurements
#: of time and memory)
REPRODUCIBLE = (
    "problem",
    "planner",
    "seed",
    "status",
    "solved",
    "checks",
    "graph_states",
    "iterations",
    "path_states",
    "length",
    "certified",
    "colliding_states",
    "rejected_motions",
    "real_collision_motions",
    "path",
)
UNFINISHED = ("Crash", "Killed", "Out of memory")
#: what a process that hit its address-space limit says (Python, C++, the dynamic loader)
MEMORY_MARKERS = ("MemoryError", "bad_alloc", "Cannot allocate memory", "failed to map segment")


def failure_status(message: str) -> str:
    """The status of a run that failed with ``message``: "Out of memory" when it says so,
    else "Crash"."""
    return "Out of memory" if any(m in message for m in MEMORY_MARKERS) else "Crash"


def base_record(spec: RunSpec) -> dict[str, Any]:
    """The record of ``spec`` before anything ran: every field present, unsolved."""
    record: dict[str, Any] = dict.fromkeys(FIELDS)
    record.update(
        problem=spec.problem,
        planner=spec.planner,
        family=family(spec.planner),
        seed=spec.seed,
        time_limit=spec.time_limit,
        status="Crash",
        solved=False,
        time_s=spec.time_limit,
    )
    return record


__all__ = [
    "FIELDS",
    "REPRODUCIBLE",
    "UNFINISHED",
    "MEMORY_MARKERS",
    "base_record",
    "failure_status",
]
