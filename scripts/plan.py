"""Plan a certified disassembly path for a problem file and write it to an output folder.

Usage::

    python -m scripts.plan --problem problems/sm465.toml [--seed 1] [--time-limit 60]
                           [--planner rrtconnect|rrt] [--set SECTION.KEY=VALUE ...]
                           [--out out] [--scene SCENE] [--no-render] [--no-progress]

Writes ``OUT/path.csv``, ``OUT/trajectory.csv``, ``OUT/tree.npz`` and ``OUT/plan.json``
(each atomically: ``planner.api.plan``), then renders the figures
(``render.api.render_folder``; a failure there keeps the plan).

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
from pathlib import Path
from typing import Any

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
    """tqdm progress display: iterations, tree sizes, checks, elapsed (drawn from
    ``start``, when enabled)."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.bar = None
        self.last = 0

    def start(self) -> None:
        """Draw the bar (tqdm draws at once: after the set-up lines)."""
        if self.enabled:
            from tqdm import tqdm

            self.bar = tqdm(
                desc="planning", unit="it", file=sys.stderr, mininterval=0.2, dynamic_ncols=True
            )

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
    """Render the figures (``render.api.render_folder``); never lose the plan on failure."""
    try:
        from render.api import render_folder

        render_folder(out_dir, progress=True)
    except ImportError:
        print("plan: render.pipeline not available; figures skipped", file=sys.stderr)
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


def _ready_lines(setup: Any) -> None:
    """Print what was set up (a ``planner.setup.Setup``): the problem, the world, the
    release."""
    problem = setup.problem
    o = problem.planner
    print(
        f"plan: {problem.moving} in {problem.scene}: {o.planner}, seed {o.seed}, "
        f"time limit {o.time_limit:g} s",
        file=sys.stderr,
    )
    _world_lines(setup)
    from geometry.collision import native

    native_checks = native.world_status(setup.world)
    if native_checks != "on":
        print(
            f"plan: the native checks are {native_checks}: the Python checks run (the "
            "same path, slower)",
            file=sys.stderr,
        )
    rel = setup.release
    if rel is not None:
        print(
            f"plan: the start touches {', '.join(setup.start_contact['colliding'])}; the "
            f"release leaves every contact at once ({rel.contact_travel_mm:g} mm of contact "
            f"travel): {rel.direction}, {rel.distance_mm:.4g} mm to "
            f"{rel.end_clearance_mm:.4g} mm clearance in {setup.timings['release_s']:.3f} s"
            + (
                f" (a tight fit: {rel.target_clearance_mm:g} mm is out of reach; the "
                "planner starts from there)"
                if rel.tight
                else ""
            ),
            file=sys.stderr,
        )


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    from planner.api import load_problem, plan

    args = parse_args(argv)
    out_dir = Path(args.out)
    bar = _Bar(not args.no_progress)

    def ready(setup: Any) -> None:
        _ready_lines(setup)
        bar.start()

    try:
        cli.check_output_dir(out_dir)
        problem = load_problem(
            args.problem,
            scene=args.scene,
            seed=args.seed,
            time_limit=args.time_limit,
            planner=args.planner,
            settings=args.set,
        )
        result = plan(
            problem,
            out_dir,
            bar,
            on_ready=ready,
            write_guard=cli.signals_deferred,  # all of the outputs or none
        )
    finally:
        bar.close()
    if not result.solved:
        start, goal = result.tree_vertices
        print(
            f"plan: no path found within the time limit of {problem.planner.time_limit:g} s "
            f"({result.iterations} iterations, trees {start} + {goal} vertices); trees "
            f"written to {out_dir}",
            file=sys.stderr,
        )
        return cli.EXIT_NO_PATH
    print(
        f"plan: certified path in {result.time_to_certified_s:.2f} s "
        f"({result.iterations} iterations), {len(result.path)} waypoints, trajectory "
        f"{result.duration_s:.1f} s; wrote {out_dir}/",
        file=sys.stderr,
    )
    if not args.no_render:
        _render(out_dir)
    return 0


def entry(argv: list[str] | None = None) -> int:
    """The command as ``python -m scripts.plan`` runs it: ``main`` with ``cli.run``'s
    one-line exits (what the fuzz harness calls too)."""
    return cli.run(main, "plan", argv)


if __name__ == "__main__":
    sys.exit(entry())
