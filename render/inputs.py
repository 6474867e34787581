"""Load and validate the planner's outputs (plan.json, path.csv, trajectory.csv, tree.npz, scene).

Each file is read by its format module (``geometry.formats``: the same readers and checks
as every other stage, quaternions under one rule); this module cross-checks them. Every
problem raises :class:`geometry.errors.InputError` whose message names the file, before
anything is rendered, so a bad plan folder never leaves partial figures behind.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from numpy.typing import NDArray

from geometry.boxes import box_centre, placed_box
from geometry.errors import InputError
from geometry.formats.path_csv import read_path
from geometry.formats.plan_json import Plan, read_plan, scene_of
from geometry.formats.trajectory_csv import read_trajectory
from geometry.formats.tree_npz import TreeFile, read_tree
from geometry.pose import interpolate, matrix_to_pose, quat_angle, reference_point_world
from geometry.scene_sources import read_scene_source

Array = NDArray[np.float64]

POS_TOL_MM = 1e-2
ANGLE_TOL_RAD = 1e-4


@dataclass
class Body:
    """One scene body: its mesh in the local frame, placement and colours (floats 0..1)."""

    name: str
    mesh: trimesh.Trimesh
    placement: Array
    color: tuple[float, float, float, float]
    face_colors: NDArray[np.uint8] | None = None

    @property
    def alpha(self) -> float:
        """The body's main opacity (0..1)."""
        return float(self.color[3])


@dataclass
class Scene:
    """The bodies of scene.json, keyed by name, with the file they came from."""

    path: Path
    bodies: dict[str, Body]
    data: dict[str, Any] = field(default_factory=dict)


@dataclass
class PlanOutputs:
    """Everything the renderers need, validated and mutually consistent."""

    out_dir: Path
    plan: Plan
    scene: Scene
    moving: str
    path: Array
    times: Array
    trajectory: Array
    trees: TreeFile
    reference_point: Array
    files: dict[str, Path]
    #: (M, 6) reference-point and angular velocities from trajectory.csv (None: older file)
    velocity: Array | None = None

    @property
    def moving_body(self) -> Body:
        """The body that moves along the path."""
        return self.scene.bodies[self.moving]

    @property
    def static_bodies(self) -> list[Body]:
        """All other bodies, in scene order."""
        return [b for n, b in self.scene.bodies.items() if n != self.moving]

    @property
    def has_workbench(self) -> bool:
        """False when plan.json's ``world`` says the scene has no workbench."""
        return bool((self.plan.extra.get("world") or {}).get("workbench", True))

    @property
    def bench_z(self) -> float:
        """Top of the workbench: plan.json's ``world.workbench_top_mm``, else the lowest point
        of the static bodies as placed (without a workbench: that lowest point, a floor
        for the figures' extent only)."""
        top = (self.plan.extra.get("world") or {}).get("workbench_top_mm")
        if self.has_workbench and isinstance(top, int | float):
            return float(top)
        static = self.static_bodies
        if not static:
            return 0.0
        return float(placed_box((b.mesh.vertices, b.placement) for b in static)[0][2])

    def poses_at(self, t: ArrayLikeFloat) -> Array:
        """Poses at times t along the trajectory (reference point linear, orientation slerp)."""
        return sample_trajectory(self.times, self.trajectory, t, self.reference_point)


ArrayLikeFloat = float | list[float] | NDArray[np.float64]


def world_bounds(mesh: trimesh.Trimesh, placement: Array) -> tuple[Array, Array]:
    """Axis-aligned world bounds (lo, hi) of a local mesh under a 4x4 placement
    (``geometry.boxes.placed_box`` of the one body)."""
    return placed_box([(mesh.vertices, placement)])


def sample_trajectory(times: Array, poses: Array, t: ArrayLikeFloat, ref: Array) -> Array:
    """Interpolate the trajectory at time(s) t (clamped to its range); returns (7,) or (N, 7)."""
    t_arr = np.atleast_1d(np.asarray(t, dtype=np.float64))
    t_arr = np.clip(t_arr, times[0], times[-1])
    idx = np.clip(np.searchsorted(times, t_arr, side="right") - 1, 0, len(times) - 2)
    out = np.empty((len(t_arr), 7))
    for k, (i, tk) in enumerate(zip(idx, t_arr, strict=True)):
        dt = times[i + 1] - times[i]
        s = 0.0 if dt <= 0 else float((tk - times[i]) / dt)
        out[k] = interpolate(poses[i], poses[i + 1], min(max(s, 0.0), 1.0), ref)
    return out[0] if np.ndim(t) == 0 else out


def same_pose(a: Array, b: Array, ref: Array) -> bool:
    """True if two poses place the reference point and orientation within tolerance."""
    dc = np.linalg.norm(reference_point_world(a, ref) - reference_point_world(b, ref))
    return bool(dc <= POS_TOL_MM and float(quat_angle(a[3:7], b[3:7])) <= ANGLE_TOL_RAD)


def load_scene(path: Path) -> Scene:
    """Load a scene source (scene.json with its face colours, an OMPL.app cfg, a TOML of
    mesh files: ``geometry.scene_sources``) with its meshes for rendering.

    The checks are the readers' (InputError naming the bad file).
    Each body's mesh is a copy with duplicate vertices merged (face order kept, so the
    face colours still line up) so that shading shares normals across triangles.
    """
    scene = read_scene_source(path, with_face_colors=True)
    bodies: dict[str, Body] = {}
    for b in scene.bodies:
        mesh = b.mesh.copy()
        mesh.merge_vertices()
        bodies[b.name] = Body(b.name, mesh, b.placement, b.color, b.face_colors)
    return Scene(path=Path(path), bodies=bodies, data=scene.data)


def resolve_scene(plan_path: Path, plan: Plan, override: Path | None) -> Path:
    """The scene.json a plan names (``geometry.formats.plan_json.scene_of``: absolute, else
    relative to the working folder, the plan folder, its parent or the repository);
    ``override`` wins."""
    if override is not None:
        return Path(override)
    return scene_of(plan_path, plan)


def _expected_reference(plan_path: Path, plan: Plan, bbox_centre: Array) -> tuple[Array, str]:
    """The reference point plan.json's ``world.reference_point`` names (default: the
    moving mesh's bounding-box centre) and what it is called in messages."""
    from geometry.world_options import WorldOptions

    record = plan.extra.get("world")
    if record is None:
        return bbox_centre, "bounding-box centre"
    local = WorldOptions.from_json(record, f"{plan_path}: world").reference_point_local()
    if local is None:
        return bbox_centre, "bounding-box centre"
    return np.array(local, dtype=np.float64), "reference point named in plan.json's world"


def load_outputs(out_dir: Path, scene: Path | None = None) -> PlanOutputs:
    """Load and cross-check a plan folder; raises InputError naming the first bad file.

    Checks: every file present and well formed; the moving body exists in the scene;
    the path starts at the moving body's placement in the scene; the trajectory starts
    and ends where the path does, with non-decreasing time; the trees are non-empty and
    use the same reference point as plan.json and the scene's moving mesh.
    """
    out_dir = Path(out_dir)
    files = {
        "plan": out_dir / "plan.json",
        "path": out_dir / "path.csv",
        "trajectory": out_dir / "trajectory.csv",
        "tree": out_dir / "tree.npz",
    }
    for key in ("plan", "path", "trajectory", "tree"):
        if not files[key].is_file():
            raise InputError(f"{files[key]}: file not found (run `make plan` first)")
    plan = read_plan(files["plan"])
    files["scene"] = resolve_scene(files["plan"], plan, scene)
    sc = load_scene(files["scene"])
    moving = plan.moving
    if moving is None:
        raise InputError(f"{files['plan']}: missing key 'moving'")
    if moving not in sc.bodies:
        raise InputError(
            f"{files['plan']}: moving body {moving!r} is not in {files['scene']} "
            f"(bodies: {', '.join(sc.bodies)})"
        )
    body = sc.bodies[moving]
    bbox_centre = box_centre(body.mesh.bounds)  # trimesh's bounds: referenced vertices only
    if plan.reference_point is None:
        raise InputError(f"{files['plan']}: missing interpolation.reference_point")
    ref = np.array(plan.reference_point, dtype=np.float64)
    expected, what = _expected_reference(files["plan"], plan, bbox_centre)
    if np.linalg.norm(ref - expected) > 1e-3 * max(1.0, float(np.abs(expected).max())):
        raise InputError(
            f"{files['plan']}: reference point {ref.tolist()} is not the {what} "
            f"{expected.tolist()} of {moving!r} in {files['scene']} (plan for another scene?)"
        )
    path = read_path(files["path"])
    tf = read_trajectory(files["trajectory"])
    times, traj, velocity = tf.t, tf.poses, (tf.velocity if tf.has_velocity else None)
    trees = read_tree(files["tree"])
    for key, poses in (("raw_path", trees.raw_path), ("solution_path", trees.solution_path)):
        if len(poses) < 2:
            raise InputError(
                f"{files['tree']}: {key} holds {len(poses)} poses (a plan without a path?)"
            )
    if np.linalg.norm(trees.reference_point - ref) > 1e-6 * max(1.0, float(np.abs(ref).max())):
        raise InputError(
            f"{files['tree']}: reference_point {trees.reference_point.tolist()} differs from "
            f"{files['plan']} {ref.tolist()}"
        )
    try:
        start = matrix_to_pose(body.placement)
    except ValueError as exc:
        raise InputError(f"{files['scene']}: placement of {moving!r}: {exc}") from exc
    if not same_pose(path[0], start, ref):
        raise InputError(
            f"{files['path']}: first pose {np.round(path[0], 4).tolist()} is not the start "
            f"placement of {moving!r} in {files['scene']} (path for another scene?)"
        )
    if not same_pose(traj[0], path[0], ref):
        raise InputError(
            f"{files['trajectory']}: first pose differs from the first pose of "
            f"{files['path']} (trajectory for another scene or plan?)"
        )
    if not same_pose(traj[-1], path[-1], ref):
        raise InputError(
            f"{files['trajectory']}: last pose differs from the last pose of {files['path']}"
        )
    return PlanOutputs(
        out_dir=out_dir,
        plan=plan,
        scene=sc,
        moving=moving,
        path=path,
        times=times,
        trajectory=traj,
        trees=trees,
        reference_point=ref,
        files=files,
        velocity=velocity,
    )


__all__ = [
    "Body",
    "Scene",
    "PlanOutputs",
    "load_scene",
    "load_outputs",
    "resolve_scene",
    "sample_trajectory",
    "same_pose",
    "world_bounds",
]
