"""A solid's pieces: shells with their cavities, the winding number, centre order."""

from __future__ import annotations

import manifold3d as mf
import numpy as np
import pytest

from geometry.solids import box_centre, solid_pieces, winding_number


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


def test_box_centre() -> None:
    np.testing.assert_allclose(box_centre(cube(2, (1, -3, 5))), (2.0, -2.0, 6.0))
