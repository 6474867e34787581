"""Per-piece overlaps of a body with its obstacles (the pieces: tests/geometry/test_solids.py)."""

from __future__ import annotations

import numpy as np
import pytest

from geometry.collision.pieces import piece_overlaps
from geometry.solids import solid_pieces
from tests.geometry.test_solids import cube

IDENTITY = np.hstack([np.eye(3), np.zeros((3, 1))])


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
