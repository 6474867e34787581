"""The collision world of a problem, from any scene source, with its ``[world]`` options.

``world_from_source`` builds the ``CollisionWorld`` of a scene source
(``geometry.scene_sources``: scene.json, OMPL.app cfg, mesh files) for one moving body:
its reference point, the workbench (on, at a height, or off: then a numerical floor
below everything the body can reach and left out of the reports), and the open-mesh
policy. ``build_world`` adds the planning bounds of a problem (given, or the static
bodies' box grown by the body's length, not below a workbench). The same functions
rebuild the world in ``scripts.verify`` from plan.json's record, so a path is checked
against the world it was planned in.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry.boxes import box_centre, placed_box
from geometry.errors import InputError
from geometry.formats.scene_json import SceneBody, SceneFile
from geometry.pose import matrix_to_pose, reference_point_world
from geometry.world_options import WorldOptions
from planner.bounds import body_length, default_bounds

Array = NDArray[np.float64]

__all__ = [
    "BuiltWorld",
    "build_world",
    "moving_body",
    "static_box_of",
    "unreachable_floor",
    "world_from_source",
]


@dataclass(frozen=True)
class BuiltWorld:
    """A problem's world: the CollisionWorld, the static bodies' box (lo, hi), the
    reference-point bounds (lo, hi) and the scene source it was read from."""

    world: Any
    box: tuple[Array, Array]
    lo: Array
    hi: Array
    scene: SceneFile


def moving_body(scene: SceneFile, moving: str) -> SceneBody:
    """The body named ``moving`` of ``scene``; InputError listing the bodies otherwise."""
    for b in scene.bodies:
        if b.name == moving:
            return b
    raise InputError(
        f"moving: {moving!r} is not a body of {scene.path}; "
        f"bodies: {', '.join(b.name for b in scene.bodies)}"
    )


def static_box_of(
    scene: SceneFile, moving: str, around: tuple[str, ...] | None
) -> tuple[Array, Array]:
    """World bounding box (lo, hi) of the static bodies named ``around`` (default: all)."""
    bodies = {b.name: b for b in scene.bodies if b.name != moving}
    names = list(bodies) if around is None else list(around)
    for n in names:
        if n not in bodies:
            raise InputError(
                f"bounds.around: body {n!r} is not a static body of the scene; "
                f"bodies: {', '.join(bodies)}"
            )
    if not names:
        raise InputError("bounds: the scene has no static bodies; give bounds.lo and bounds.hi")
    return placed_box((bodies[n].mesh.vertices, bodies[n].placement) for n in names)


def unreachable_floor(
    vertices: Array, reference_point: Array | None, reference_z_lo: float
) -> float:
    """A height (mm) the body cannot reach while its reference point stays at or above
    ``reference_z_lo``: that minus twice the body's radius about the reference point
    (default: its bounding-box centre), minus 1. Where a world without a workbench puts
    the (never touched) half-space."""
    v = np.asarray(vertices, dtype=np.float64)
    ref = box_centre(v) if reference_point is None else reference_point
    radius = float(np.linalg.norm(v - np.asarray(ref, dtype=np.float64), axis=1).max())
    return float(reference_z_lo) - 2.0 * radius - 1.0


def world_from_source(
    scene: SceneFile,
    moving: str,
    options: WorldOptions,
    reference_z_lo: float | None = None,
    poses: Array | None = None,
    **kwargs: Any,
) -> Any:
    """The CollisionWorld of ``scene`` with ``moving`` as the moving body (its placement
    the start pose), built per ``options``; without a workbench, its floor goes below
    what the body reaches with its reference point above ``reference_z_lo``, or at the
    ``poses`` (N, 7) to be checked (one of them required then). Other keyword arguments
    go to CollisionWorld. InputError for an unknown body or, with ``open_meshes =
    "error"``, a body that is not a closed solid."""
    from geometry.collision import CollisionWorld

    body = moving_body(scene, moving)
    moving_mesh, start = body.mesh, matrix_to_pose(body.placement)
    obstacles = {
        b.name: b.mesh.copy().apply_transform(b.placement) for b in scene.bodies if b.name != moving
    }
    ref = options.reference_point_local()
    ref_arr = None if ref is None else np.asarray(ref, dtype=np.float64)
    if options.workbench:
        bench_z = options.workbench_z
    else:
        if reference_z_lo is None and poses is not None:
            local = box_centre(moving_mesh.vertices) if ref_arr is None else ref_arr
            at = reference_point_world(np.asarray(poses, dtype=np.float64).reshape(-1, 7), local)
            reference_z_lo = float(at[:, 2].min())
        if reference_z_lo is None:
            raise ValueError("a world without a workbench needs reference_z_lo or poses")
        bench_z = unreachable_floor(moving_mesh.vertices, ref_arr, reference_z_lo)
    world = CollisionWorld(
        moving_mesh,
        obstacles,
        bench_z=bench_z,
        start_pose=start,
        moving_name=moving,
        reference_point=ref_arr,
        workbench=options.workbench,
        **kwargs,
    )
    world.scene_path = Path(scene.path)
    if options.open_meshes == "error" and (opened := world.open_meshes):
        raise InputError(
            f"{scene.path}: {', '.join(opened)} {'is' if len(opened) == 1 else 'are'} not a "
            f'closed solid (world.open_meshes = "error"; "surface" checks surfaces only)'
        )
    return world


def build_world(problem: Any) -> BuiltWorld:
    """The world, static box and bounds of a ``planner.problem.Problem``."""
    from geometry.scene_sources import read_scene_source

    scene = read_scene_source(problem.scene)
    body = moving_body(scene, problem.moving)
    options: WorldOptions = problem.world
    world = None
    if options.workbench:  # the bench first: the default bounds stop at it
        world = world_from_source(scene, problem.moving, options)
    bounds = problem.bounds
    box = static_box_of(scene, problem.moving, bounds.around)
    if bounds.lo is not None and bounds.hi is not None:
        lo, hi = bounds.lo, bounds.hi
    else:
        margin = bounds.margin if bounds.margin is not None else body_length(body.mesh.vertices)
        lo, hi = default_bounds(box[0], box[1], margin, None if world is None else world.bench_z)
    if world is None:
        world = world_from_source(scene, problem.moving, options, reference_z_lo=float(lo[2]))
    return BuiltWorld(world, box, lo, hi, scene)
