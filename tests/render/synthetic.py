"""A tiny synthetic scene and plan in the contract formats, for fast render tests.

Open-top box case (translucent blue), a countershaft cylinder, and a "mainshaft"
(shaft, gear, synchro ring, with per-face colours) that releases, lifts, tilts, leaves
the case and comes to rest on the bench. Real SM-465 dimensions, few triangles.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import trimesh

from geometry.formats.path_csv import write_path
from geometry.formats.plan_json import Interpolation, PathLength, Plan, Release
from geometry.formats.plan_json import write_plan as write_plan_json
from geometry.formats.scene_json import BodyRecord, write_scene_json
from geometry.formats.trajectory_csv import write_trajectory
from geometry.formats.tree_npz import TreeFile, write_tree
from geometry.pose import (
    interpolate,
    make_pose,
    matrix_to_pose,
    pose_to_matrix,
    quat_conjugate,
    quat_multiply,
    reference_point_world,
)

MOVING = "primary_shaft_assembly"
SHAFT_GREY = (128, 128, 128, 255)
GEAR_WHITE = (255, 255, 255, 242)
RING_YELLOW = (196, 186, 33, 255)


def _ry(deg: float) -> np.ndarray:
    a = np.radians(deg)
    m = np.eye(4)
    m[0, 0], m[0, 2], m[2, 0], m[2, 2] = np.cos(a), np.sin(a), -np.sin(a), np.cos(a)
    return m


def _translate(x: float, y: float, z: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def _cyl(r: float, z0: float, h: float, sections: int = 24) -> trimesh.Trimesh:
    c = trimesh.creation.cylinder(radius=r, height=h, sections=sections)
    c.apply_translation((0, 0, z0 + h / 2))
    return c


def mainshaft() -> tuple[trimesh.Trimesh, np.ndarray]:
    """The moving body along local +z (0..330) and its per-face RGBA uint8 colours."""
    parts = [
        (_cyl(18, 0, 330), SHAFT_GREY),
        (_cyl(65, 187, 25, 40), GEAR_WHITE),
        (_cyl(45, 66, 25, 32), GEAR_WHITE),
        (_cyl(48, 116, 8), RING_YELLOW),
    ]
    mesh = trimesh.util.concatenate([p for p, _ in parts])
    colors = np.concatenate([np.tile(c, (len(p.faces), 1)) for p, c in parts]).astype(np.uint8)
    return mesh, colors


def case() -> trimesh.Trimesh:
    """Open-top case: base, two end plates, two side plates (world frame)."""
    plates = [
        ((280, 210, 25), (0, 0, 0)),
        ((25, 210, 325), (152.49, 0, 150)),
        ((25, 210, 325), (-152.49, 0, 150)),
        ((280, 25, 300), (0, -92.5, 162.49)),
        ((280, 25, 300), (0, 92.5, 162.49)),
    ]
    boxes = []
    for ext, centre in plates:
        b = trimesh.creation.box(extents=ext)
        b.apply_translation(centre)
        boxes.append(b)
    return trimesh.util.concatenate(boxes)


def countershaft() -> trimesh.Trimesh:
    """Countershaft along local +z with two gears."""
    return trimesh.util.concatenate([_cyl(18, 0, 330), _cyl(50, 38, 25), _cyl(70, 159, 25)])


START_PLACEMENT = _translate(-85, 0, 227.5) @ _ry(90)


def key_path() -> np.ndarray:
    """Waypoints: start, release, lift, tilt, clear, rest on the bench."""
    start = matrix_to_pose(START_PLACEMENT)
    q_start = start[3:]
    q_tilt = matrix_to_pose(_ry(115))[3:]
    return np.array(
        [
            start,
            make_pose((-125, 0, 227.5), q_start),
            make_pose((-125, 0, 300), q_start),
            make_pose((-60, 0, 380), q_tilt),
            make_pose((-80, 0, 560), q_tilt),
            make_pose((-600, 0, 52.5), q_start),
        ]
    )


def write_synthetic(root: Path, *, n_traj: int = 60) -> Path:
    """Write build/ (scene.json, meshes) and out/ (plan files) under root; return out/."""
    build = root / "build"
    (build / "meshes").mkdir(parents=True, exist_ok=True)
    out = root / "out"
    out.mkdir(parents=True, exist_ok=True)
    ms, ms_colors = mainshaft()
    bodies = [
        ("case", case(), np.eye(4), [0.5, 0.5, 1.0, 0.45], None),
        (
            "countershaft",
            countershaft(),
            _translate(165, 0, 112.5) @ _ry(-90),
            [0.5, 0.5, 0.5, 1.0],
            None,
        ),
        (MOVING, ms, START_PLACEMENT, [0.5, 0.5, 0.5, 1.0], ms_colors),
    ]
    records = []
    for name, mesh, placement, color, fc in bodies:
        mesh.export(build / "meshes" / f"{name}.stl")
        if fc is not None:
            np.save(build / "meshes" / f"{name}.colors.npy", fc)
        records.append(
            BodyRecord(
                name=name,
                mesh=f"meshes/{name}.stl",
                face_colors=None if fc is None else f"meshes/{name}.colors.npy",
                placement=placement,
                color=tuple(color),
                triangles=len(mesh.faces),
                volume=float(mesh.volume),
                pieces=1,
                sha256=hashlib.sha256((build / "meshes" / f"{name}.stl").read_bytes()).hexdigest(),
            )
        )
    write_scene_json(build / "scene.json", records, "synthetic", "0" * 64)

    ref = (ms.bounds[0] + ms.bounds[1]) / 2.0
    path = key_path()
    write_plan(out, path, ref, n_traj=n_traj)
    return out


def write_plan(
    out: Path, path: np.ndarray, ref: np.ndarray, *, n_traj: int = 60, scene: str | None = None
) -> None:
    """Write path.csv, trajectory.csv, tree.npz and plan.json for the given waypoints."""
    seg = np.linspace(0.0, 1.0, len(path))
    ts = np.linspace(0.0, 1.0, n_traj)
    rows = []
    for t in ts:
        i = min(int(np.searchsorted(seg, t, side="right") - 1), len(path) - 2)
        s = (t - seg[i]) / (seg[i + 1] - seg[i])
        rows.append(interpolate(path[i], path[i + 1], s, ref))
    traj = np.array(rows)
    traj[0], traj[-1] = path[0], path[-1]
    times = ts * 6.0
    write_path(out / "path.csv", path)
    write_trajectory(out / "trajectory.csv", times, traj, _velocities(times, traj, ref))
    rng = np.random.default_rng(0)

    def tree(root_pose: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
        poses = [root_pose]
        parents = [-1]
        for k in range(1, n):
            p = int(rng.integers(0, k))
            step = np.concatenate([rng.normal(0, 40, 3), rng.normal(0, 0.05, 4)])
            child = poses[p] + step
            child[3:] /= np.linalg.norm(child[3:])
            poses.append(child)
            parents.append(p)
        return np.array(poses), np.array(parents)

    sp, spar = tree(path[1], 30)
    gp, gpar = tree(path[-1], 20)
    write_tree(out / "tree.npz", TreeFile(sp, spar, gp, gpar, path, path, ref))
    plan = Plan(
        certified=True,
        timings={"to_certified_path_s": 1.25, "total_s": 2.5},
        interpolation=Interpolation(reference_point=tuple(ref.tolist())),
        start_contact={
            "in_collision": True,
            "colliding": ["countershaft"],
            "touching_only": True,
            "intersection_volume_mm3": 0.0,
            "obstacles": [
                {
                    "name": "countershaft",
                    "in_collision": True,
                    "distance_mm": 0.0,
                    "contact_count": 12,
                },
                {"name": "case", "in_collision": False, "distance_mm": 13.0, "contact_count": 0},
            ],
        },
        release_segment=True,
        scene=scene or str((out.parent / "build" / "scene.json").resolve()),
        moving=MOVING,
        seed=1,
        options={"planner": {"planner": "rrtconnect", "step_size_mm": 120.0, "time_limit_s": 60.0}},
        counts={
            "iterations": 99,
            "start_tree_vertices": 30,
            "goal_tree_vertices": 20,
            "discrete_checks": 1234,
            "world_stats": {"collide_calls": 2345},
        },
        lengths={
            "raw": PathLength(translation_mm=1500.0, rotation_deg=30.0),
            "shortened": PathLength(translation_mm=1234.5, rotation_deg=25.0),
        },
        min_clearance_mm=0.5,
        goal_pose=tuple(path[-1].tolist()),
        release=Release.from_json(_release_json(path), "synthetic release"),
        versions={"python": "3.11"},
    )
    write_plan_json(out / "plan.json", plan)


def _release_json(path: np.ndarray) -> dict:
    """What ``ReleaseSegment.to_json`` gives for a 40 mm release along -x from the start
    (the proof's numbers made up), as the pipeline hands it to the plan record."""
    return {
        "direction": "translation (-1.0000, 0.0000, 0.0000) mm per mm of travel",
        "distance_mm": 40.0,
        "start": path[0].tolist(),
        "end": path[1].tolist(),
        "segments": 1,
        "contact_travel_mm": 0.0,
        "end_clearance_mm": 0.5,
        "target_clearance_mm": 0.5,
        "separation": {
            "ok": True,
            "within_mm": 0.5,
            "pairs": 20,
            "touching": 12,
            "min_normal_speed": 1.0,
            "first_part_mm": 0.01,
            "lower_bound_mm": 0.01,
            "dense": {"samples": 23, "min_distance_mm": 1e-6},
        },
        "certificate": {"from_mm": 0.01, "to_mm": 40.0, "backend": "coal", "free": True},
        "second_segment": None,
        "verification": "first-order argument, then the standard certificate",
    }


def _velocities(times: np.ndarray, poses: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Reference-point and angular velocities (M, 6) of sampled poses, by differences."""
    v = np.gradient(reference_point_world(poses, ref), times, axis=0)
    dq = np.gradient(poses[:, 3:], times, axis=0)
    w = 2.0 * quat_multiply(dq, quat_conjugate(poses[:, 3:]))[:, 1:]
    return np.hstack([v, w])


def start_pose() -> np.ndarray:
    """The moving body's start placement as a pose."""
    return matrix_to_pose(START_PLACEMENT)


__all__ = ["write_synthetic", "write_plan", "key_path", "start_pose", "pose_to_matrix", "MOVING"]
