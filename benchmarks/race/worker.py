"""One benchmark run in its own process: ``python -m benchmarks.race.worker --problem ...``.

The parent (:mod:`benchmarks.race`) starts one worker per run, so every planner gets a fresh
process (no warm caches carried between runs, and OMPL's nanobind leak report at exit is
avoided by ending with ``os._exit``). The worker loads the collision world from the
problem's scene, runs the planner, and writes one JSON run record to ``--result``.
Timings are measured inside the worker from the start of planning; loading the world is
not counted for anyone. ``--memory-limit-gb`` caps the worker's address space (a lazy
planner that never connects its trees, such as LBKPIECE1 on the SM-465, grows ~70 MB of
states per second): a run that exceeds it ends with an error record, not a swapping
machine.
"""

from __future__ import annotations

import time
import traceback
from typing import Any

from benchmarks.race.common import BenchProblem, empty_run, jsonable, load_world
from geometry.arguments import ArgumentParser
from geometry.formats.atomic import write_text_atomic
from geometry.formats.jsonio import json_text


def run_one(problem: BenchProblem, planner: str, seed: int, time_limit: float) -> dict[str, Any]:
    """Run one planner on ``problem`` in this process and return its run record."""
    world = load_world(problem)
    if planner.startswith("ompl-"):
        from benchmarks.race.ompl_planners import run_ompl

        return run_ompl(problem, world, planner, seed, time_limit)
    from benchmarks.race.ours import run_ours

    return run_ours(problem, world, planner, seed, time_limit)


def main(argv: list[str] | None = None) -> int:
    """Parse the options, run, write the record; always exit through ``os._exit``."""
    ap = ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", required=True, help="problem.json written by benchmarks.race")
    ap.add_argument("--planner", required=True)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--time-limit", type=float, required=True)
    ap.add_argument("--result", required=True, help="where to write the run record (JSON)")
    ap.add_argument("--memory-limit-gb", type=float, default=None)
    args = ap.parse_args(argv)
    if args.memory_limit_gb:
        import resource

        cap = int(args.memory_limit_gb * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    t0 = time.perf_counter()
    try:
        problem = BenchProblem.load(args.problem)
        run = run_one(problem, args.planner, args.seed, args.time_limit)
    except Exception as exc:  # noqa: BLE001 - the record says what went wrong
        traceback.print_exc()
        run = empty_run(args.planner, args.seed)
        run["error"] = f"{type(exc).__name__}: {exc}"
    run["wall_s"] = time.perf_counter() - t0
    write_text_atomic(args.result, json_text(run, default=jsonable))
    return 0


if __name__ == "__main__":
    from benchmarks.hard_exit import hard_exit

    hard_exit(main())
