"""The library API: build a scene, load a problem, plan, verify a path (plain data in and out).

    from planner.api import build_scene, load_problem, plan, verify

    scene = build_scene("scad/sm465_assembled.scad", "build")   # Scene: scene.json, bodies
    problem = load_problem("problems/sm465.toml", seed=1)       # planner.problem.Problem
    result = plan(problem, "out")                               # Planned; out/ path.csv ...
    check = verify("out/path.csv")                              # Verification: ok, reason

Rendering the output folder is ``render.api.render_folder`` (render reads files only).
Each function raises ``geometry.errors.InputError`` (a one-line message naming the file,
key or option) for bad input and writes nothing then. ``plan`` writes what ``python -m
scripts.plan`` writes, byte for byte for the same problem and seed.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.problem import Problem
from planner.verification import Verification, verify_file

__all__ = [
    "Planned",
    "Problem",
    "Scene",
    "Verification",
    "build_scene",
    "load_problem",
    "plan",
    "verify",
]

PathLike = str | os.PathLike[str]


@dataclass(frozen=True)
class Scene:
    """A scene source ready for a problem's ``scene`` key: ``path`` (a scene.json, a TOML
    of mesh files or an OMPL.app cfg) and the names of its ``bodies``, in file order."""

    path: Path
    bodies: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class Planned:
    """The outcome of ``plan``: ``solved`` with a certified ``path`` ((N, 7) poses, x y z
    qw qx qy qz, mm), its trajectory's ``duration_s`` and smallest certified clearance
    (mm) and the search's ``time_to_certified_s``; else ``path`` None. ``iterations`` and
    ``tree_vertices`` (start tree, goal tree) are the search's; ``out_dir`` is where the
    files went (None: not written)."""

    solved: bool
    path: NDArray[np.float64] | None
    duration_s: float | None
    min_clearance_mm: float | None
    iterations: int
    elapsed_s: float
    out_dir: Path | None
    files: tuple[Path, ...] = ()
    time_to_certified_s: float | None = None
    tree_vertices: tuple[int, int] = (0, 0)


def build_scene(source: PathLike, out_dir: PathLike = "build") -> Scene:
    """The scene of ``source``: an OpenSCAD assembly (``.scad``) is built into
    ``out_dir/scene.json`` and ``out_dir/meshes/`` (skipped when up to date); any other
    scene source (scene.json, a TOML of mesh files, an OMPL.app ``.cfg``) is read and
    checked as it is. InputError names the file (and line and column for .scad)."""
    from geometry.scene_sources import read_scene_source

    path = Path(source)
    if path.suffix.lower() == ".scad":
        from geometry.openscad import build_scene as build

        path = Path(build(path, out_dir))
    bodies = tuple(b.name for b in read_scene_source(path).bodies)
    return Scene(path, bodies)


def load_problem(
    path: PathLike,
    *,
    scene: PathLike | Scene | None = None,
    seed: int | str | None = None,
    time_limit: float | str | None = None,
    planner: str | None = None,
    settings: Iterable[str] = (),
) -> Problem:
    """The problem of a problem file (TOML) or OMPL.app ``.cfg``, with the scene replaced
    (``scene``), ``SECTION.KEY=VALUE`` ``settings`` applied, then the seed, time limit
    (s) and planner, as ``python -m scripts.plan`` applies its options."""
    from planner.omplapp_problem import load_any_problem
    from planner.problem import apply_overrides, apply_settings

    problem = load_any_problem(path)
    if scene is not None:
        problem = replace(problem, scene=scene.path if isinstance(scene, Scene) else Path(scene))
    problem = apply_settings(problem, settings)
    return apply_overrides(problem, seed, time_limit, planner)


def plan(
    problem: Problem,
    out_dir: PathLike | None = None,
    progress: Callable[[Any], None] | None = None,
    *,
    on_ready: Callable[[Any], None] | None = None,
    write_guard: Callable[[], AbstractContextManager[Any]] | None = None,
) -> Planned:
    """Plan a certified path for ``problem``: set up (InputError for anything to fix),
    search, shorten, time-parameterise and re-certify. With ``out_dir``, write path.csv,
    trajectory.csv, tree.npz and plan.json there (tree.npz and plan.json only when
    unsolved, stale path files removed), each atomically. ``progress`` receives
    ``planner.rrt.Progress`` reports; ``on_ready`` the ``planner.setup.Setup`` once the
    problem is set up, before the search (the world, its release, the derived lengths: what
    a command prints); ``write_guard`` makes the context the files are written in (e.g.
    ``scripts.cli.signals_deferred``: all of them or none)."""
    from planner.output import remove_stale, write_failure, write_success
    from planner.pipeline import prepare, run

    t0 = time.perf_counter()
    setup = prepare(problem)
    if on_ready is not None:
        on_ready(setup)
    outcome = run(setup, progress)
    r = outcome.result
    folder = None if out_dir is None else Path(out_dir)
    files: tuple[Path, ...] = ()
    if folder is not None:
        with (write_guard or nullcontext)():
            if outcome.path is None:
                remove_stale(folder)
                write_failure(folder, setup, outcome, time.perf_counter() - t0)
                names: tuple[str, ...] = ("tree.npz", "plan.json")
            else:
                write_success(folder, setup, outcome, time.perf_counter() - t0)
                names = ("path.csv", "trajectory.csv", "tree.npz", "plan.json")
        files = tuple(folder / n for n in names)
    traj = outcome.trajectory
    return Planned(
        solved=outcome.path is not None,
        path=outcome.path,
        duration_s=None if traj is None else float(traj.duration),
        min_clearance_mm=outcome.min_clearance_mm,
        iterations=int(r.iterations),
        elapsed_s=time.perf_counter() - t0,
        out_dir=folder,
        files=files,
        time_to_certified_s=(
            None if r.time_to_certified_s is None else float(r.time_to_certified_s)
        ),
        tree_vertices=(
            int(r.counts["start_tree_vertices"]),
            int(r.counts["goal_tree_vertices"]),
        ),
    )


def verify(
    path_file: PathLike, *, scene: PathLike | Scene | None = None, **options: Any
) -> Verification:
    """Re-check ``path_file`` (path.csv, trajectory.csv or an OMPL.app .path) on its own:
    every motion certified free (``Verification.ok``) or the first failure, with the
    ``plan.json`` beside it read for the scene, reference point and release. ``options``
    are ``planner.verification.verify_file``'s: ``moving``, ``clearance_mm``,
    ``reference_point``, ``backend``, ``max_contact_travel_mm``, ``max_rows`` and
    ``progress`` (a callback getting ``planner.verification.Report``s). InputError for bad
    input (``scripts.verify``'s checks and limits)."""
    return verify_file(
        path_file, scene=scene.path if isinstance(scene, Scene) else scene, **options
    )
