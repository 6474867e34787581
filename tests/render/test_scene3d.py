"""render.scene3d: the scene's meshes, views and camera fits (geometry only; the plotter
test needs an off-screen renderer and skips without one)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from geometry.pose import reference_point_world
from render.inputs import PlanOutputs, load_outputs
from render.scene3d import (
    SceneMeshes,
    choose_views,
    fit_distance,
    oblique_direction,
    polyline,
    tree_edges,
    view_basis,
)


@pytest.fixture
def outputs(plan_copy: Path) -> PlanOutputs:
    """The synthetic plan folder, loaded."""
    return load_outputs(plan_copy)


@pytest.mark.parametrize("direction", [(1, 0, 0), (0.3, -1, 0.4), (0, 0, 1), (0, 0, -2)])
def test_view_basis_is_right_handed_and_orthonormal(direction: tuple[float, ...]) -> None:
    d, right, up = view_basis(np.array(direction, dtype=float))
    basis = np.vstack([right, up, d])
    np.testing.assert_allclose(basis @ basis.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.cross(right, up), d, atol=1e-12)
    np.testing.assert_allclose(d, np.asarray(direction) / np.linalg.norm(direction))


def test_fit_distance_puts_every_point_in_the_frustum() -> None:
    rng = np.random.default_rng(3)
    pts = rng.uniform(-100.0, 100.0, (200, 3)) * [3.0, 1.0, 0.5]
    centre = pts.mean(axis=0)
    direction = oblique_direction(22.0, -62.0)
    aspect, angle = 16 / 9, 30.0
    dist = fit_distance(pts, centre, direction, aspect, view_angle_deg=angle, margin=0.0)
    d, right, up = view_basis(direction)
    rel = pts - centre
    depth = dist - rel @ d
    t = np.tan(np.radians(angle) / 2)
    assert np.all(depth > 0)
    assert np.all(np.abs(rel @ up) <= depth * t * (1 + 1e-9))
    assert np.all(np.abs(rel @ right) <= depth * t * aspect * (1 + 1e-9))
    # tight: a tenth closer, some point leaves the view
    closer = depth - 0.1 * dist
    inside = (np.abs(rel @ up) <= closer * t) & (np.abs(rel @ right) <= closer * t * aspect)
    assert not inside.all()


def test_oblique_direction_is_a_unit_vector_at_its_angles() -> None:
    v = oblique_direction(30.0, 90.0)
    np.testing.assert_allclose(v, [0.0, np.cos(np.radians(30)), 0.5], atol=1e-12)


def test_tree_edges_join_each_node_to_its_parent() -> None:
    poses = np.tile([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], (4, 1))
    poses[:, 0] = [0.0, 10.0, 20.0, 30.0]
    ref = np.array([1.0, 2.0, 3.0])
    edges = tree_edges(poses, np.array([-1, 0, 1, 1]), ref)
    np.testing.assert_allclose(edges.points, reference_point_world(poses, ref))
    assert edges.lines.reshape(-1, 3).tolist() == [[2, 0, 1], [2, 1, 2], [2, 1, 3]]
    assert tree_edges(poses[:1], np.array([-1]), ref).n_lines == 0
    assert polyline(poses[:, :3]).n_points == 4


def test_scene_meshes_convert_every_body(outputs: PlanOutputs) -> None:
    meshes = SceneMeshes(outputs)
    assert list(meshes.bodies) == list(outputs.scene.bodies)
    for name, bm in meshes.bodies.items():
        assert bm.poly.n_cells == len(outputs.scene.bodies[name].mesh.faces)
    assert meshes.moving.body.name == outputs.moving
    assert meshes.moving.has_cell_colors  # the mainshaft's gear and ring have their colours
    assert {b.body.name for b in meshes.static} == {"case", "countershaft"}
    # the bench slab's top is the workbench plane
    assert meshes.bench.bounds[5] == pytest.approx(outputs.bench_z)


def test_content_points_cover_the_motion(outputs: PlanOutputs) -> None:
    meshes = SceneMeshes(outputs)
    static = meshes.content_points()
    moving = meshes.content_points(outputs.path)
    assert len(moving) > len(static)
    ref_route = reference_point_world(outputs.path, outputs.reference_point)
    lo, hi = moving.min(axis=0), moving.max(axis=0)
    assert np.all(ref_route >= lo - 1e-9) and np.all(ref_route <= hi + 1e-9)


def test_views_follow_the_withdrawal(outputs: PlanOutputs) -> None:
    views = choose_views(outputs)
    c = reference_point_world(outputs.trajectory, outputs.reference_point)
    d = (c[-1] - c[0])[:2]
    # the side view looks along the axis across the withdrawal
    assert views.horizontal == int(np.argmax(np.abs(d)))
    assert views.side_axis == 1 - views.horizontal
    assert -180.0 <= views.azimuth_deg <= 180.0


def test_new_plotter_renders_the_scene_off_screen(outputs: PlanOutputs) -> None:
    from render.offscreen import OffscreenUnavailable, ensure_offscreen
    from render.scene3d import add_body, new_plotter, view_setup

    try:
        ensure_offscreen()
    except OffscreenUnavailable as exc:  # pragma: no cover - depends on the machine
        pytest.skip(str(exc))
    meshes = SceneMeshes(outputs)
    pl = new_plotter((160, 120), ssaa=False)
    try:
        meshes.add_static(pl)
        add_body(pl, meshes.moving, np.eye(4))
        view_setup(pl, meshes.content_points(outputs.path), direction=oblique_direction())
        img = np.asarray(pl.screenshot(return_img=True))
    finally:
        pl.close()
    assert img.shape[:2] == (120, 160)
    assert (img[..., :3] < 250).any(axis=-1).mean() > 0.05  # something drawn on white
