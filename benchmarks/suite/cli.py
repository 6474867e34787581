"""``make bench-suite``: every OMPL.app problem of a folder, ours against OMPL in Python and C++.

    python -m benchmarks.suite [--suite ../shared/benchmarks/omplapp] [--n 20 | --seeds 1-5]
        [--planners ours,py,cpp] [--problems Easy,cubicles] [--time-limit S] [--max-time S]
        [--scheduler ''|serial|tcp://host:8786] [--workers K] [--memory-mb 4096]
        [--grace 120] [--out bench/suite] [--fresh]

Each (problem, planner, seed) is one run in its own limited process (``isolate``), as a
task on Dask (``dispatch``). A run's time limit is the cfg's (``--time-limit`` replaces
it, ``--max-time`` caps it). Finished runs are appended to ``OUT/runs.jsonl`` as they
come, so an interrupted suite resumes where it stopped (``--fresh`` starts over); then
``OUT`` gets the logs, ``arena.db``, ``results.json``, ``summary.md`` and ``times.png``
(``outputs``). A peer family that is not installed (the PyPI ``ompl``, the C++ runner's
Debian packages) is left out with a warning, or is an error when ``--planners`` names it.
Bad options: one line naming the option and value, exit code 2, nothing written.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

from benchmarks.suite.dispatch import run_specs
from benchmarks.suite.spec import (
    DEFAULT_PLANNERS,
    RunSpec,
    family,
    parse_planners,
    parse_problems,
    run_order,
)
from geometry.arguments import ArgumentParser
from geometry.errors import InputError
from geometry.formats.jsonio import json_text, plain_json

DEFAULT_TIME_LIMIT_S = 10.0  # a cfg without [benchmark] time_limit
JOURNAL = "runs.jsonl"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    ap = ArgumentParser(prog="python -m benchmarks.suite", description=__doc__.split("\n")[0])
    ap.add_argument("--suite", type=Path, default=Path("../shared/benchmarks/omplapp"))
    ap.add_argument("--n", type=int, default=20, help="seeds 1..N (default 20)")
    ap.add_argument("--seeds", default="", help="explicit seeds: 1-5 or 1,3,7 (overrides --n)")
    ap.add_argument("--planners", default=DEFAULT_PLANNERS)
    ap.add_argument("--problems", default="", help="cfg stems, comma-separated (default: all)")
    ap.add_argument("--time-limit", type=float, default=None, help="replaces the cfg's (s)")
    ap.add_argument("--max-time", type=float, default=None, help="caps the time limit (s)")
    ap.add_argument("--scheduler", default="", help="'' LocalCluster, 'serial', or an address")
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster workers (cores)")
    ap.add_argument("--memory-mb", type=int, default=4096, help="address space per run (MiB)")
    ap.add_argument("--grace", type=float, default=120.0, help="s past the limit before a kill")
    ap.add_argument("--out", type=Path, default=Path("bench/suite"))
    ap.add_argument("--fresh", action="store_true", help="discard the runs of a previous call")
    return ap.parse_args(argv)


def parse_seeds(text: str, n: int) -> list[int]:
    """Seeds from ``--seeds`` ("1-5", "1,3,7") or 1..n; InputError for a bad value."""
    try:
        if not text:
            seeds = list(range(1, n + 1))
        elif "-" in text:
            a, b = text.split("-", 1)
            seeds = list(range(int(a), int(b) + 1))
        else:
            seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise InputError(f"--seeds: {text!r} is not 'A-B' or 'a,b,c'") from None
    if not seeds or min(seeds) < 1 or max(seeds) > 4_294_967_295:
        what = f"--seeds {text!r}" if text else f"--n {n}"
        raise InputError(f"{what}: needs at least one seed, each in 1..4294967295")
    return seeds


def _positive(name: str, value: float | None) -> None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise InputError(f"{name}: must be a positive number of seconds, got {value}")


def time_limits(cfgs: list[Path], limit: float | None, cap: float | None) -> list[float]:
    """Each problem's time limit: ``limit`` or the cfg's (default 10 s), at most ``cap``."""
    from geometry.omplapp import read_cfg

    out = []
    for cfg in cfgs:
        own = read_cfg(cfg).time_limit
        t = limit if limit is not None else float(own) if own else DEFAULT_TIME_LIMIT_S
        out.append(min(t, cap) if cap is not None else t)
    return out


def available_planners(
    labels: list[str], explicit: bool
) -> tuple[list[str], str | None, list[str]]:
    """Keep the labels whose family is installed: (labels, C++ runner path, notes on the
    families left out). InputError when an explicitly named family is missing."""
    notes: list[str] = []
    runner: str | None = None
    keep = list(labels)
    if any(family(x) == "py" for x in keep):
        from benchmarks.race.ompl_planners import ompl_available

        ok, why = ompl_available()
        if not ok:
            notes.append(f"Python-OMPL planners left out: {why}")
            keep = [x for x in keep if family(x) != "py"]
    if any(family(x) == "cpp" for x in keep):
        from benchmarks.ompl_build import RunnerUnavailable, build_runner

        try:
            runner = str(build_runner())
        except RunnerUnavailable as exc:
            notes.append(f"C++ OMPL planners left out: {exc}")
            keep = [x for x in keep if family(x) != "cpp"]
    if notes and explicit:
        raise InputError(f"--planners: {notes[0]}")
    return keep, runner, notes


def load_journal(path: Path, specs: list[RunSpec]) -> dict[int, dict[str, Any]]:
    """Records of a previous call for specs asked again (same spec, same limits)."""
    if not path.exists():
        return {}
    index = {json.dumps(s.to_json(), sort_keys=True): i for i, s in enumerate(specs)}
    done = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            entry = json.loads(line)
        except ValueError:
            continue  # a line cut short by an interruption
        i = index.get(json.dumps(entry.get("spec"), sort_keys=True))
        if i is not None:
            done[i] = entry["record"]
    return done


def progress_line(k: int, total: int, spec: RunSpec, record: dict[str, Any], t0: float) -> str:
    """One line per finished run, with the elapsed time of the suite."""
    verdict = {True: "certified", False: "REJECTED by our certificate", None: ""}
    cert = verdict[record.get("certified")] if record.get("solved") else ""
    what = f"{record['time_s']:.3f} s" if record.get("solved") else record["status"]
    return (
        f"[{k}/{total}, {time.perf_counter() - t0:,.0f} s] {spec.problem} {spec.planner} "
        f"seed {spec.seed}: {what} {cert}".rstrip()
    )


def _load() -> str:
    try:
        return ", ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def header_of(
    args: argparse.Namespace,
    seeds: list[int],
    planners: list[str],
    limits: dict[str, float],
    notes: list[str],
    run: dict[str, str],
) -> dict[str, Any]:
    """The run's facts, written at the top of summary.md and results.json; ``run`` holds
    the start date, the code, the load at the start and how the runs ran."""
    from benchmarks.race.cli import machine_info

    machine = machine_info()
    versions = ", ".join(f"{k} {v}" for k, v in machine["versions"].items() if v)
    return {
        "date": run["date"],
        "code": run["code"],
        "machine": f"{machine['cpu']}, {machine['cores']} cores, Python {machine['python']}",
        "load average (1, 5, 15 min)": f"{run['load']} at the start, {_load()} at the end",
        "versions": versions,
        "suite": str(args.suite),
        "seeds": f"{len(seeds)} ({seeds[0]}..{seeds[-1]})",
        "planners": ", ".join(planners),
        "time limits (s)": ", ".join(f"{k} {v:g}" for k, v in limits.items()),
        "limits per run": f"{args.memory_mb} MiB address space, killed {args.grace:g} s "
        "past the time limit",
        "ran": run["how"],
        **({"left out": "; ".join(notes)} if notes else {}),
    }


def main(argv: list[str] | None = None) -> int:
    """Run the suite; 0 when done, 2 for bad options."""
    args = parse_args(argv)
    try:
        seeds = parse_seeds(args.seeds, args.n)
        _positive("--time-limit", args.time_limit)
        _positive("--max-time", args.max_time)
        if args.memory_mb < 0 or args.grace <= 0:
            raise InputError("--memory-mb and --grace: must be >= 0 and > 0")
        cfgs = parse_problems(args.suite, args.problems)
        labels = parse_planners(args.planners)
        planners, runner, notes = available_planners(labels, args.planners != DEFAULT_PLANNERS)
        limits = dict(
            zip(
                (c.stem for c in cfgs),
                time_limits(cfgs, args.time_limit, args.max_time),
                strict=True,
            )
        )
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for note in notes:
        print(f"warning: {note}", file=sys.stderr)
    problems = [(c.stem, str(c.resolve()), limits[c.stem]) for c in cfgs]
    specs = run_order(problems, planners, seeds, args.memory_mb, args.grace, runner)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    journal = out / JOURNAL
    if args.fresh:
        journal.unlink(missing_ok=True)
    done = load_journal(journal, specs)
    todo = [s for i, s in enumerate(specs) if i not in done]
    print(f"{len(specs)} runs ({len(done)} already done), {len(todo)} to go", file=sys.stderr)
    from benchmarks.race.cli import code_version

    start = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "load": _load()}
    start["code"] = str(code_version())
    t0 = time.perf_counter()
    count = [len(done)]

    def on_record(spec: RunSpec, record: dict[str, Any]) -> None:
        count[0] += 1
        with journal.open("a", encoding="utf-8") as fh:
            fh.write(json_text({"spec": spec.to_json(), "record": record}) + "\n")
        print(progress_line(count[0], len(specs), spec, record, t0), file=sys.stderr, flush=True)

    try:
        fresh, how = run_specs(todo, args.scheduler, args.workers, on_record) if todo else ([], "–")
    except InputError as exc:  # an unreachable scheduler, a cluster without workers
        print(f"error: {exc}", file=sys.stderr)
        return 2
    by_spec = {s.key: r for s, r in zip(todo, fresh, strict=True)}
    records = [plain_json(done[i]) if i in done else by_spec[s.key] for i, s in enumerate(specs)]
    header = header_of(args, seeds, planners, limits, notes, {**start, "how": how})
    if done:
        header["resumed"] = f"{len(done)} of the {len(specs)} runs come from an earlier call"
    write_outputs_and_report(out, records, header)
    return 0


def write_outputs_and_report(
    out: Path, records: list[dict[str, Any]], header: dict[str, Any]
) -> None:
    """Write the outputs and say where they are."""
    from benchmarks.suite.outputs import write_outputs

    write_outputs(out, records, header)
    print(
        f"wrote {out / 'summary.md'} (and results.json, arena.db, the logs, times.png)",
        file=sys.stderr,
    )


if __name__ == "__main__":
    raise SystemExit(main())
