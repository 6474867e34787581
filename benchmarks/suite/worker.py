"""One suite run in a process of its own: ``python -m benchmarks.suite.worker SPEC OUT``.

``SPEC`` is a ``RunSpec`` as JSON; the worker loads the problem (``geometry.omplapp_world``),
plans with the run's planner (ours, a PyPI OMPL planner, or the C++ runner in a child
process), then re-certifies the returned path with our certificate. It writes its record
twice, atomically: ``OUT/planned.json`` as soon as the planner returns (so a run killed
while its path is being certified keeps its planning result) and ``OUT/result.json`` when
done. Loading is not counted in any planner's time. The process ends with ``os._exit``
(OMPL's nanobind bindings print a leak report at a normal interpreter exit).
"""

from __future__ import annotations

import json
import resource
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.certify import certify_poses, ompl_length
from benchmarks.suite.record import base_record, failure_status
from benchmarks.suite.spec import RunSpec, family, planner_name
from geometry.formats.atomic import write_text_atomic
from geometry.formats.jsonio import json_text

PLANNED = "planned.json"
RESULT = "result.json"


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def plan(spec: RunSpec, world: Any, scene: Any) -> dict[str, Any]:
    """Run the spec's planner; the planner's part of the record (path as an (N, 7) array)."""
    fam, name = family(spec.planner), planner_name(spec.planner)
    if fam == "ours":
        from benchmarks.suite.ours import run_ours

        return run_ours(world, scene.problem, spec.seed, spec.time_limit)
    if fam == "py":
        from benchmarks.suite.peer_py import run_py

        return run_py(world, scene.problem, name, spec.seed, spec.time_limit)
    from benchmarks.cpp_runner import run_planner

    with tempfile.TemporaryDirectory(prefix="suite_cpp_") as tmp:
        binary = Path(spec.runner) if spec.runner else None
        run = run_planner(spec.cfg, name, spec.seed, tmp, spec.time_limit, binary=binary)
    return {
        "status": run.status,
        "solved": run.solved,
        "time_s": run.time_s,
        "checks": run.collision_checks,
        "graph_states": run.graph_states,
        "graph_motions": run.result.get("graph_motions"),
        "path": run.path if run.solved else None,
        "ompl_length": run.path_length,
        "runner_memory_mb": run.result.get("peak_rss_mb"),
        "cpu_time_s": run.result.get("cpu_time"),
    }


def load_world(scene: Any) -> Any:
    """The scene's collision world with its certification backend built (coal imported,
    its BVHs made), as ``make plan`` loads a world (``planner.setup.load_world``): that is
    loading, like OMPL's FCL models built before its clock starts, not planning."""
    from geometry.omplapp_world import collision_world

    world = collision_world(scene)
    world.backend  # noqa: B018 -- build the certification backend with the world
    return world


def execute(spec: RunSpec, out: Path) -> dict[str, Any]:
    """Load, plan, write ``planned.json``, certify; return the finished record."""
    from geometry.omplapp_world import load_scene

    t0 = time.perf_counter()
    record = base_record(spec)
    scene = load_scene(spec.cfg)
    world = load_world(scene)
    record["load_s"] = time.perf_counter() - t0
    result = plan(spec, world, scene)
    path = result.pop("path")
    record.update(result)
    record["status"] = result["status"]
    if path is not None:
        poses = np.asarray(path, dtype=np.float64)
        record["path"] = poses.tolist()
        record["path_states"] = len(poses)
        record["length"] = ompl_length(poses)
    record["memory_mb"] = max(_peak_rss_mb(), float(result.get("runner_memory_mb") or 0.0))
    write_text_atomic(out / PLANNED, json_text(record))
    if path is not None:
        record.update(certify_poses(world, record["path"]))
    record["wall_s"] = time.perf_counter() - t0
    return record


def limit_memory(memory_mb: int) -> None:
    """Limit this process's address space (and its children's) to ``memory_mb`` MiB
    (0: no limit)."""
    if memory_mb > 0:
        size = int(memory_mb) * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (size, size))


def main(argv: list[str] | None = None) -> int:
    """Run the spec of ``argv[0]`` into the folder ``argv[1]``; always writes a record."""
    args = sys.argv[1:] if argv is None else argv
    spec = RunSpec.from_json(json.loads(Path(args[0]).read_text(encoding="utf-8")))
    limit_memory(spec.memory_mb)
    out = Path(args[1])
    t0 = time.perf_counter()
    try:
        record = execute(spec, out)
    except Exception as exc:  # noqa: BLE001 - the record says what went wrong
        traceback.print_exc()
        why = f"{type(exc).__name__}: {exc}"
        record = {**base_record(spec), "status": failure_status(why), "error": why}
    record.setdefault("wall_s", time.perf_counter() - t0)
    write_text_atomic(out / RESULT, json_text(record))
    return 0


if __name__ == "__main__":
    from benchmarks.hard_exit import hard_exit

    hard_exit(main())
