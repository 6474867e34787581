"""A collision world for an OMPL.app problem, on which our certificate checks its paths.

``load_scene`` reads a ``.cfg`` and its meshes (``geometry.mesh_files``) and recentres
the robot at OMPL.app's robot centre, so a robot-frame pose (``geometry.omplapp``) is
directly the placement of the recentred mesh: our pose convention, no conversion
beyond the quaternion order the ``.path`` reader already handles.

``collision_world`` builds ``CollisionWorld.from_meshes(robot, {"env": environment},
bench_z=...)`` with the workbench put far below anything the robot can reach (OMPL.app
problems have none). The motion between two states is interpolated like OMPL's SE(3)
space (frame origin linear, orientation slerp) when the reference point is the robot
frame's origin (``reference="frame"``, the default); ``reference="bbox"`` uses our
planner's default, the centre of the robot's bounding box: same end poses, a different
motion in between.

OMPL.app meshes are open triangle soups: only surface queries mean anything (collision,
distance, certified motions); the volume queries of the world must not be used.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

from geometry.collision import CollisionWorld
from geometry.errors import InputError
from geometry.mesh_files import MeshFile, load_mesh_file
from geometry.omplapp import OmplAppProblem, read_cfg

Array = NDArray[np.float64]
ENVIRONMENT = "env"


@dataclass(frozen=True)
class OmplAppScene:
    """An OMPL.app problem with its meshes loaded; ``robot_mesh`` is in the robot frame."""

    problem: OmplAppProblem
    robot: MeshFile
    environment: MeshFile | None
    robot_mesh: trimesh.Trimesh

    @property
    def centre(self) -> Array:
        """OMPL.app's robot centre (file coordinates): the robot frame's origin."""
        return self.robot.vertex_mean

    @property
    def robot_radius(self) -> float:
        """Largest distance of a robot vertex from the robot frame's origin."""
        return float(np.linalg.norm(self.robot_mesh.vertices, axis=1).max())

    def far_below_z(self) -> float:
        """A height below every obstacle and every point the robot can reach inside the
        bounds: where the (non-existent) workbench is put."""
        low = float(self.problem.bounds_min[2])
        if self.environment is not None:
            low = min(low, float(self.environment.mesh.bounds[0][2]))
        span = float(np.max(self.problem.bounds_max - self.problem.bounds_min))
        return low - 2.0 * self.robot_radius - span - 1.0


def load_scene(cfg: str | os.PathLike[str]) -> OmplAppScene:
    """Read a cfg and its meshes; the robot recentred at its vertex mean."""
    problem = read_cfg(cfg)
    robot = load_mesh_file(problem.robot)
    env = load_mesh_file(problem.world) if problem.world is not None else None
    local = robot.mesh.copy()
    local.apply_translation(-robot.vertex_mean)
    return OmplAppScene(problem, robot, env, local)


def collision_world(
    scene: OmplAppScene,
    reference: Literal["frame", "bbox"] | ArrayLike = "frame",
    **kwargs: Any,
) -> CollisionWorld:
    """The scene's CollisionWorld (robot frame = local frame, no workbench in reach).

    ``reference``: "frame" (OMPL's interpolation), "bbox" (our default) or a point in
    the robot frame. Other keyword arguments go to ``CollisionWorld``.
    """
    if scene.environment is None:
        raise InputError(f"{scene.problem.path}: the problem has no world mesh to check against")
    if isinstance(reference, str):
        if reference not in ("frame", "bbox"):
            raise ValueError(f"reference must be 'frame', 'bbox' or a point, got {reference!r}")
        point = np.zeros(3) if reference == "frame" else None
    else:
        point = np.asarray(reference, dtype=np.float64).reshape(3)
    return CollisionWorld.from_meshes(
        scene.robot_mesh,
        {ENVIRONMENT: scene.environment.mesh},
        bench_z=scene.far_below_z(),
        start_pose=scene.problem.start_state,
        moving_name="robot",
        reference_point=point,
        **kwargs,
    )


__all__ = [
    "ENVIRONMENT",
    "OmplAppScene",
    "load_scene",
    "collision_world",
]
