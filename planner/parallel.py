"""OR-parallel planning: k independent seeds race in separate processes; the first
certified path wins and the others are stopped.

Planning times are heavy-tailed (a few seeds take many times the median), so racing k
seeds cuts the tail. The workers are forked from the caller (they inherit the loaded
collision world); each runs ``planner.pipeline.plan_only`` with its own seed and sends its
``PlanResult`` back. The winner's result is post-processed (shortcuts, re-certification,
trajectory) in the caller, exactly as a single run. ``time_to_certified_s`` is wall time
from the start of the race (process start-up included) to the winner's certified path.
"""

from __future__ import annotations

import multiprocessing as mp
import queue as queue_mod
import time
from dataclasses import dataclass, replace
from typing import Any

from planner.pipeline import Outcome, Setup, plan_only, post_process
from planner.rrt import PlanResult

__all__ = ["solve_parallel", "worker_seeds", "ParallelOutcome"]

SEED_STRIDE = 100_003


def worker_seeds(seed: int, k: int) -> list[int]:
    """The k worker seeds of a race for ``seed``: seed, seed + 100003, seed + 2 * 100003, ..."""
    return [seed + j * SEED_STRIDE for j in range(k)]


@dataclass
class ParallelOutcome(Outcome):
    """A pipeline ``Outcome`` plus the race's facts."""

    winner_seed: int | None = None
    seeds: tuple[int, ...] = ()
    worker_iterations: dict[int, int] | None = None


def _worker(setup: Setup, seed: int, time_limit: float, out: Any) -> None:
    try:
        opts = replace(setup.problem.planner, seed=seed, time_limit=time_limit)
        res = plan_only(setup, opts)
        out.put((seed, res.solved, res))
    except BaseException as e:  # noqa: BLE001 - report and let the race go on
        out.put((seed, False, repr(e)))


def solve_parallel(
    setup: Setup,
    k: int = 2,
    seed: int | None = None,
    time_limit: float | None = None,
    stagger_s: float = 0.0,
) -> ParallelOutcome:
    """Race ``k`` seeds (``worker_seeds(seed, k)``; default the problem's seed and time
    limit) and post-process the first certified path; unsolved when none finds one.

    ``stagger_s`` > 0 starts the first worker alone and the others only if it has not
    finished after that many seconds (on few cores a race slows the typical run; staggering
    keeps the typical run alone and still cuts the heavy tail).
    """
    if k < 1:
        raise ValueError(f"k must be >= 1, got {k}")
    opts = setup.problem.planner
    seed = opts.seed if seed is None else int(seed)
    time_limit = opts.time_limit if time_limit is None else float(time_limit)
    seeds = worker_seeds(seed, k)
    ctx = mp.get_context("fork")
    results: Any = ctx.Queue()
    t0 = time.perf_counter()
    procs = [
        ctx.Process(target=_worker, args=(setup, s, time_limit, results), daemon=True)
        for s in seeds
    ]
    procs[0].start()
    started = 1
    winner: PlanResult | None = None
    winner_seed: int | None = None
    t_win: float | None = None
    last: PlanResult | None = None
    iters: dict[int, int] = {}
    pending = len(procs)
    deadline = t0 + time_limit + 30.0
    try:
        while pending and winner is None:
            if started < len(procs):
                wait = max(0.0, t0 + stagger_s - time.perf_counter())
            else:
                wait = max(0.05, deadline - time.perf_counter())
            try:
                s, solved, res = results.get(timeout=wait) if wait > 0 else results.get_nowait()
            except queue_mod.Empty:
                if started < len(procs):
                    for p in procs[started:]:
                        p.start()
                    started = len(procs)
                    continue
                break
            pending -= 1
            if isinstance(res, PlanResult):
                iters[s] = res.iterations
                last = res
                if solved:
                    winner, winner_seed, t_win = res, s, time.perf_counter() - t0
    finally:
        for p in procs[:started]:
            if p.is_alive():
                p.terminate()
        for p in procs[:started]:
            p.join(timeout=5.0)
        results.close()
    chosen = winner if winner is not None else last
    if chosen is None:
        raise RuntimeError("no worker of the parallel race reported a result")
    if winner is not None and t_win is not None:
        chosen.time_to_certified_s = t_win
        chosen.elapsed_s = t_win
    base = post_process(setup, chosen, t0, seed=winner_seed if winner_seed is not None else seed)
    return ParallelOutcome(
        result=base.result,
        raw_path=base.raw_path,
        path=base.path,
        trajectory=base.trajectory,
        shortcut_stats=base.shortcut_stats,
        min_clearance_mm=base.min_clearance_mm,
        timings=base.timings,
        dense_certified=base.dense_certified,
        winner_seed=winner_seed,
        seeds=tuple(seeds),
        worker_iterations=iters,
    )
