"""A body's pieces: solids with their cavities, the winding number, per-piece overlaps."""

from __future__ import annotations

import manifold3d as mf
import numpy as np
import pytest

from geometry.collision.pieces import piece_overlaps, solid_pieces, winding_number

IDENTITY = np.hstack([np.eye(3), np.zeros((3, 1))])


def cube(size: float, at=(0.0, 0.0, 0.0)) -> mf.Manifold:
    return mf.Manifold.cube([size] * 3).translate(list(at))


def triangles(solid: mf.Manifold) -> np.ndarray:
    mesh = solid.to_mesh64()
    v = np.asarray(mesh.vert_properties)[:, :3]
    return v[np.asarray(mesh.tri_verts).reshape(-1, 3)]


def test_winding_number_inside_outside_and_in_a_cavity() -> None:
    tri = triangles(mf.Manifold.sphere(2.0, 24))
    assert winding_number(np.zeros(3), tri) == pytest.approx(1.0, abs=1e-9)
    assert winding_number(np.array([0.3, -0.5, 1.2]), tri) == pytest.approx(1.0, abs=1e-9)
    assert winding_number(np.array([5.0, 0.0, 0.0]), tri) == pytest.approx(0.0, abs=1e-9)
    assert winding_number(np.array([0.0, 2.1, 0.0]), tri) == pytest.approx(0.0, abs=1e-9)
    hollow = cube(6, (-3, -3, -3)) - mf.Manifold.sphere(2.0, 24)
    assert winding_number(np.zeros(3), triangles(hollow)) == pytest.approx(0.0, abs=1e-9)
    assert winding_number(np.array([2.5, 2.5, 2.5]), triangles(hollow)) == pytest.approx(1.0)


def test_a_cavity_belongs_to_its_shell() -> None:
    """decompose() splits a hollow cube into its shell and its cavity; a piece is both."""
    hollow = cube(4) - cube(2, (1, 1, 1))
    assert len(hollow.decompose()) == 2
    (piece,) = solid_pieces(hollow)
    assert piece.volume() == pytest.approx(56.0)


def test_pieces_nested_and_apart_in_centre_order() -> None:
    """A loose cube in a cavity is a piece of its own; numbering follows the box centres."""
    hollow = cube(4) - cube(2, (1, 1, 1))
    body = cube(1, (10, 0, 0)) + hollow + cube(1, (1.5, 1.5, 1.5)) + cube(1, (-5, 0, 0))
    pieces = solid_pieces(body)
    assert [round(p.volume(), 9) for p in pieces] == [1.0, 56.0, 1.0, 1.0]
    assert [p.bounding_box()[0] for p in pieces] == [-5.0, 0.0, 1.5, 10.0]
    assert sum(p.volume() for p in pieces) == pytest.approx(body.volume())
    assert solid_pieces(mf.Manifold()) == []


def test_cavities_of_nested_shells() -> None:
    """Shell in a cavity in a shell, each hollow: every cavity goes to its nearest shell."""
    outer = cube(10) - cube(8, (1, 1, 1))
    inner = cube(4, (3, 3, 3)) - cube(2, (4, 4, 4))
    pieces = solid_pieces(outer + inner)
    assert sorted(round(p.volume(), 9) for p in pieces) == [56.0, 488.0]


def test_overlaps_name_the_piece_inside() -> None:
    """Two lugs; the second wholly inside a block, the first clear of it."""
    body = solid_pieces(cube(2) + cube(2, (20, 0, 0)))
    block = {"block": solid_pieces(cube(10, (15, -4, -4)))}
    (hit,) = piece_overlaps(body, IDENTITY, block, 1e-6)
    assert (hit.obstacle, hit.kind, hit.body_piece, hit.body_pieces) == ("block", "inside", 2, 2)
    assert hit.volume_mm3 == pytest.approx(8.0)
    np.testing.assert_allclose(hit.body_centre, (21.0, 1.0, 1.0))
    assert hit.describe() == (
        "piece 2 of 2 of the body (centre [21, 1, 1] mm, local) lies wholly inside block"
    )
    moved = np.hstack([np.eye(3), np.array([[0.0], [30.0], [0.0]])])
    assert piece_overlaps(body, moved, block, 1e-6) == []


def test_overlaps_name_an_obstacle_piece_inside_the_body() -> None:
    body = solid_pieces(cube(10))
    obstacle = {"pins": solid_pieces(cube(1, (4, 4, 4)) + cube(1, (40, 0, 0)))}
    (hit,) = piece_overlaps(body, IDENTITY, obstacle, 1e-6)
    assert hit.kind == "around" and hit.obstacle_piece == 1 and hit.obstacle_pieces == 2
    assert hit.describe() == "piece 1 of 2 of pins lies wholly inside the body"


def test_overlaps_partial_and_tolerance() -> None:
    body = solid_pieces(cube(2))
    wall = {"wall": solid_pieces(cube(2, (1, 0, 0)))}
    (hit,) = piece_overlaps(body, IDENTITY, wall, 1e-6)
    assert hit.kind == "penetrates" and hit.volume_mm3 == pytest.approx(4.0)
    assert hit.describe() == "the body penetrates wall (intersection volume 4 mm^3)"
    assert piece_overlaps(body, IDENTITY, wall, 5.0) == []
    touching = {"wall": solid_pieces(cube(2, (2, 0, 0)))}
    assert piece_overlaps(body, IDENTITY, touching, 1e-6) == []
