"""Silhouettes of the 2-D tree figure: polygons for ordinary meshes, a painted image for
dense ones, the same outline."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
import pytest
import trimesh
from matplotlib.collections import PolyCollection

from render import silhouette as S


def test_a_dense_mesh_is_painted_with_its_outline_and_legend_swatch() -> None:
    ball = trimesh.creation.icosphere(subdivisions=6, radius=20.0)  # 81,920 triangles
    assert len(ball.faces) > S.VECTOR_TRIANGLES
    ball.apply_translation([5.0, -3.0, 40.0])
    fig, ax = plt.subplots()
    S.silhouette(ax, ball.vertices, ball.faces, (0, 2), (0.2, 0.4, 0.6), 1.0, "ball")
    (image,) = ax.get_images()
    left, right, bottom, top = image.get_extent()
    assert left == pytest.approx(-15.0, abs=0.05) and bottom == pytest.approx(20.0, abs=0.05)
    assert right - left == pytest.approx(40.0, rel=0.01) and top - bottom == pytest.approx(
        40.0, rel=0.01
    )
    rgba = np.asarray(image.get_array())
    filled = rgba[..., 3] > 0
    pixel = (right - left) / rgba.shape[1]
    assert filled.sum() * pixel**2 == pytest.approx(math.pi * 20.0**2, rel=0.01)
    assert np.all(rgba[filled][:, :3] == [51, 102, 153])
    rows, cols = np.nonzero(filled)  # centred where the ball is (x 5, z 40)
    assert left + (cols.mean() + 0.5) * pixel == pytest.approx(5.0, abs=0.1)
    assert bottom + (rows.mean() + 0.5) * pixel == pytest.approx(40.0, abs=0.1)
    assert [t.get_text() for t in ax.legend().get_texts()] == ["ball"]
    plt.close(fig)


def test_an_ordinary_mesh_is_drawn_as_polygons() -> None:
    box = trimesh.creation.box((10.0, 20.0, 30.0))
    fig, ax = plt.subplots()
    S.silhouette(ax, box.vertices, box.faces, (0, 1), (1.0, 0.0, 0.0), 1.0, "box")
    assert not ax.get_images()
    (pc,) = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(pc.get_paths()) == len(box.faces)
    plt.close(fig)
