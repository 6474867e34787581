"""Plan a certified disassembly path for a problem file and write it to an output folder.

Usage::

    python -m scripts.plan --problem problems/sm465.toml [--seed 1] [--time-limit 60]
                           [--planner rrtconnect|rrt] [--set SECTION.KEY=VALUE ...]
                           [--out out] [--scene SCENE] [--no-render] [--no-progress]

Writes ``OUT/path.csv``, ``OUT/trajectory.csv``, ``OUT/tree.npz`` and ``OUT/plan.json``
(each atomically), then renders the figures when ``render.pipeline.render_all`` exists.

The time limit covers the search and the certification of the path it finds: a path
is accepted only when certified within the limit; shortening, the final re-checks and the
trajectory come after it.

Exit codes (``scripts.cli``): 0 solved and certified; 3 no path within the time limit
(tree.npz and plan.json still written); 2 bad input, one line naming the option, key,
value or file (nothing written; the output folder is checked before planning); 130
Ctrl-C, 143 SIGTERM (no temporary file left); 70 internal error (a bug).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from geometry.errors import InputError
from scripts import cli


def _declared_help(name: str) -> str:
    """The ``--help`` text of a planner option from its declaration: help, allowed values,
    the problem-file key it overrides."""
    from geometry.schema import declared
    from planner.options import PlannerOptions

    opt = next(o for n, o, _ in declared(PlannerOptions) if n == name)
    unit = f" ({opt.unit})" if opt.unit else ""
    return f"{opt.help}{unit}; {opt.check.describe()}; overrides planner.{opt.key}"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """Parse the command line (values are validated later, with InputError messages)."""
    ap = cli.ArgumentParser(prog="python -m scripts.plan", description=__doc__.split("\n")[0])
    ap.add_argument(
        "--problem", default="problems/sm465.toml", help="problem file (TOML) or OMPL.app .cfg"
    )
    ap.add_argument("--seed", default=None, help=_declared_help("seed"))
    ap.add_argument("--time-limit", default=None, help=_declared_help("time_limit"))
    ap.add_argument("--planner", default=None, help=_declared_help("planner"))
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override any option of the problem file, e.g. planner.clearance_mm=0.25 or "
        "bounds.lo=-10,-10,0 (repeatable; the README lists every key)",
    )
    ap.add_argument("--out", default="out", help="output folder (default: %(default)s)")
    ap.add_argument("--scene", default=None, help="scene.json (overrides the problem file)")
    ap.add_argument("--no-render", action="store_true", help="skip the figures")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap.parse_args(argv)


class _Bar:
    """tqdm progress display: iterations, tree sizes, checks, elapsed."""

    def __init__(self, enabled: bool) -> None:
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(
                desc="planning", unit="it", file=sys.stderr, mininterval=0.2, dynamic_ncols=True
            )
        self.last = 0

    def __call__(self, p: object) -> None:
        if self.bar is None:
            return
        self.bar.update(p.iterations - self.last)  # type: ignore[attr-defined]
        self.last = p.iterations  # type: ignore[attr-defined]
        self.bar.set_postfix(
            start=p.start_tree,
            goal=p.goal_tree,  # type: ignore[attr-defined]
            checks=p.checks,
            cert=p.certify_calls,  # type: ignore[attr-defined]
            t=f"{p.elapsed_s:.1f}s",
            refresh=False,
        )  # type: ignore[attr-defined]

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _render(out_dir: Path) -> None:
    """Call render.pipeline.render_all(out_dir) when it exists; never lose the plan on failure."""
    try:
        import importlib

        mod = importlib.import_module("render.pipeline")
    except ImportError:
        print("plan: render.pipeline not available; figures skipped", file=sys.stderr)
        return
    fn = getattr(mod, "render_all", None)
    if fn is None:
        print("plan: render.pipeline has no render_all; figures skipped", file=sys.stderr)
        return
    try:
        fn(out_dir)
    except Exception as e:  # noqa: BLE001 - rendering must not lose the plan
        print(
            f"plan: rendering failed ({type(e).__name__}: {e}); plan outputs are kept",
            file=sys.stderr,
        )


def _world_lines(setup: object) -> None:
    """Print what the world checks (open surfaces, no workbench) and the derived lengths."""
    from planner.world_checks import surface_note

    world = setup.world  # type: ignore[attr-defined]
    if not world.workbench:
        print("plan: no workbench in this scene", file=sys.stderr)
    if note := surface_note(world):
        print(f"plan: {note}", file=sys.stderr)
    scale = setup.scale_record  # type: ignore[attr-defined]
    derived = [
        f"{name} {v['value']:.4g}"
        for name, v in scale.get("values", {}).items()
        if v["source"] == "derived"
    ]
    if derived:
        print(
            f"plan: lengths derived from the body radius {scale['radius_mm']:.4g} mm and the "
            f"workspace {scale['workspace_mm']:.4g} mm: {', '.join(derived)}",
            file=sys.stderr,
        )


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    from dataclasses import replace

    from planner.omplapp_problem import load_any_problem as load_problem
    from planner.output import remove_stale, write_failure, write_success
    from planner.pipeline import prepare, run
    from planner.problem import apply_overrides, apply_settings

    args = parse_args(argv)
    t0 = time.perf_counter()
    out_dir = Path(args.out)
    try:
        cli.check_output_dir(out_dir)
        problem = load_problem(args.problem)
        if args.scene is not None:
            problem = replace(problem, scene=Path(args.scene))
        problem = apply_settings(problem, args.set)
        problem = apply_overrides(problem, args.seed, args.time_limit, args.planner)
        setup = prepare(problem)
    except InputError as e:
        print(f"plan: error: {e}", file=sys.stderr)
        return 2
    o = problem.planner
    print(
        f"plan: {problem.moving} in {problem.scene}: {o.planner}, seed {o.seed}, "
        f"time limit {o.time_limit:g} s",
        file=sys.stderr,
    )
    _world_lines(setup)
    if setup.release is not None:
        rel = setup.release
        print(
            f"plan: the start touches {', '.join(setup.start_contact['colliding'])}; the "
            f"release leaves every contact at once ({rel.contact_travel_mm:g} mm of contact "
            f"travel): {rel.direction}, {rel.distance_mm:.4g} mm to "
            f"{rel.end_clearance_mm:.4g} mm clearance in {setup.timings['release_s']:.3f} s",
            file=sys.stderr,
        )
    bar = _Bar(not args.no_progress)
    try:
        outcome = run(setup, bar)
    except InputError as e:  # limits only the found path reaches (trajectory.max_samples)
        print(f"plan: error: {e}", file=sys.stderr)
        return 2
    finally:
        bar.close()
    total = time.perf_counter() - t0
    if outcome.path is None:
        with cli.signals_deferred():  # all of the outputs or none
            remove_stale(out_dir)
            write_failure(out_dir, setup, outcome, total)
        r = outcome.result
        print(
            f"plan: no path found within the time limit of {o.time_limit:g} s "
            f"({r.iterations} iterations, trees {r.counts['start_tree_vertices']} + "
            f"{r.counts['goal_tree_vertices']} vertices); trees written to {out_dir}",
            file=sys.stderr,
        )
        return 3
    with cli.signals_deferred():
        write_success(out_dir, setup, outcome, time.perf_counter() - t0)
    r = outcome.result
    print(
        f"plan: certified path in {r.time_to_certified_s:.2f} s "
        f"({r.iterations} iterations), {len(outcome.path)} waypoints, trajectory "
        f"{outcome.trajectory.duration:.1f} s; wrote {out_dir}/",
        file=sys.stderr,
    )
    if not args.no_render:
        _render(out_dir)
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main, "plan"))
