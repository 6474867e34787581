"""OpenSCAD 2021.01's resolution rules: fragments of a circle, slices of an extrusion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geometry.openscad import csg
from geometry.openscad.fragments import extrude_slices, fragments_from_r


def ngon_points(r: float, n: int, phase: float = 0.0) -> tuple[tuple[float, float], ...]:
    return tuple(
        (
            r * math.cos(math.radians(phase + 360 * i / n)),
            r * math.sin(math.radians(phase + 360 * i / n)),
        )
        for i in range(n)
    )


@pytest.mark.parametrize(
    "r, fn, fs, fa, expected",
    [
        (18, 0, 2, 12, 30),
        (9, 0, 2, 12, 29),
        (1, 0, 2, 12, 5),
        (5, 0, 2, 12, 16),
        (40, 0, 2, 12, 30),
        (10, 0, 0.5, 1, 126),
        (10, 7, 2, 12, 7),
        (10, 2, 2, 12, 3),
        (1e-7, 50, 2, 12, 3),
    ],
)
def test_fragments_from_r(r, fn, fs, fa, expected):
    assert fragments_from_r(r, fn, fs, fa) == expected


def extrusion(r: float, **kw) -> tuple[csg.LinearExtrude, np.ndarray]:
    pts = np.array(ngon_points(r, 100))
    height = kw.pop("height", 10)
    return csg.LinearExtrude(
        height=height, children=(csg.Polygon(tuple(map(tuple, pts))),), **kw
    ), pts


# Slice counts measured by exporting each case with the openscad 2021.01 binary and counting
# the vertex layers (a 100-gon of radius r extruded 10 tall unless a height is given).
@pytest.mark.parametrize(
    "r, kw, expected",
    [
        (45, dict(twist=15), 2),
        (70, dict(twist=15), 2),
        (5, dict(twist=15), 2),
        (45, dict(twist=100), 9),
        (45, dict(twist=15, fn=100), 5),
        (1, dict(twist=15, fa=1), 6),
        (45, dict(twist=360, fs=0.5), 30),
        (45, dict(twist=7), 1),
        (1, dict(twist=360), 6),
        (1, dict(twist=100, fa=1), 6),
        (45, dict(twist=-15), 2),
        (45, dict(slices=5), 5),
        (45, dict(scale=(2, 1)), 24),
        (45, dict(scale=(2, 2)), 1),
        (45, dict(scale=(2, 2), twist=90), 8),
        (45, dict(scale=(0.5, 0.5), twist=90), 8),
        (20, dict(scale=(0.5, 0.7), twist=30), 3),
        (45, dict(scale=(1.5, 1), fn=7), 7),
        (45, dict(scale=(0, 0), twist=90), 8),
        (10, dict(scale=(2, 2), twist=90, fa=0.5), 9),
        (10, dict(scale=(0.5, 0.5), twist=90, fa=0.5), 9),
        (10, dict(scale=(0.5, 0.7), twist=90, fa=0.5), 10),
        (10, dict(scale=(0, 0), twist=90, fa=0.5), 9),
        (10, dict(scale=(3, 1), height=5), 11),
        (10, dict(twist=90, fa=0.5), 10),
        (10, dict(scale=(3, 3), twist=200, fa=0.5, height=30), 20),
        (10, dict(scale=(2, 1), twist=20, fa=0.5), 6),
    ],
)
def test_default_slices_match_openscad_2021(r, kw, expected):
    node, pts = extrusion(r, **kw)
    assert extrude_slices(node, pts) == expected
