"""geometry.boxes: placed vertices, the box of placed bodies, the default reference point."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from geometry.boxes import box_centre, placed_box, placed_vertices
from geometry.pose import make_pose, pose_to_matrix, quat_normalize


def test_placed_box_is_the_box_of_the_meshes_moved_by_trimesh() -> None:
    rng = np.random.default_rng(4)
    meshes = [trimesh.creation.box(extents=rng.uniform(1, 9, 3)) for _ in range(3)]
    placements = [
        pose_to_matrix(make_pose(rng.uniform(-50, 50, 3), quat_normalize(rng.normal(size=4))))
        for _ in meshes
    ]
    lo, hi = placed_box((m.vertices, p) for m, p in zip(meshes, placements, strict=True))
    moved = [m.copy().apply_transform(p).bounds for m, p in zip(meshes, placements, strict=True)]
    np.testing.assert_allclose(lo, np.min([b[0] for b in moved], axis=0), atol=1e-12)
    np.testing.assert_allclose(hi, np.max([b[1] for b in moved], axis=0), atol=1e-12)
    v = placed_vertices(meshes[0].vertices, placements[0])
    assert np.array_equal(v, meshes[0].vertices @ placements[0][:3, :3].T + placements[0][:3, 3])
    with pytest.raises(ValueError, match="at least one body"):
        placed_box([])


def test_box_centre_is_the_middle_of_the_extremes() -> None:
    v = np.array([[0.0, -2.0, 5.0], [4.0, 1.0, 5.0], [1.0, 0.0, 9.0]])
    assert box_centre(v).tolist() == [2.0, -0.5, 7.0]
    assert box_centre(np.array([[0.0, -2.0, 5.0], [4.0, 1.0, 9.0]])).tolist() == [2.0, -0.5, 7.0]
