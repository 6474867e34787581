"""Small worlds shared by the collision tests."""

from __future__ import annotations

import numpy as np
import trimesh

from geometry.collision import CollisionWorld
from geometry.pose import make_pose


def box(extents, center=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    """An axis-aligned box mesh."""
    return trimesh.creation.box(extents=extents).apply_translation(center)


def clutter_world() -> CollisionWorld:
    """A small L-shaped body among three blocks."""
    body = trimesh.util.concatenate(
        [box((8.0, 2.0, 2.0), (3.0, 0.0, 0.0)), box((2.0, 6.0, 2.0), (0.0, 2.0, 0.0))]
    )
    obstacles = {
        "a": box((4.0, 30.0, 30.0), (10.0, 0.0, 0.0)),
        "b": box((30.0, 4.0, 30.0), (0.0, -9.0, 0.0)),
        "c": box((6.0, 6.0, 6.0), (-6.0, 8.0, 3.0)),
    }
    return CollisionWorld.from_meshes(body, obstacles, bench_z=-12.0)


def clutter_pose(rng: np.random.Generator) -> np.ndarray:
    """A random pose of the clutter world's body among its blocks."""
    return make_pose(rng.uniform((-6.0, -4.0, -6.0), (6.0, 6.0, 6.0)), rng.normal(size=4))
