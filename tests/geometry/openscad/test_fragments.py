"""OpenSCAD 2021.01's resolution rules: fragments of a circle, slices of an extrusion."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from geometry.openscad import csg
from geometry.openscad.fragments import F_MINIMUM, extrude_slices, fragments_from_r
from tests.geometry.openscad.reference import needs_openscad, openscad_export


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
        (60, 0, 2, 12, 30),
        (1e-7, 100, 2, 12, 3),
        (5, 2.7, 2, 12, 3),
        (5, 7.9, 2, 12, 7),
        (10, -5, 2, 12, 30),
    ],
)
def test_fragments_from_r(r, fn, fs, fa, expected):
    assert fragments_from_r(r, fn, fs, fa) == expected


INF, NAN = math.inf, math.nan

#: ($fn, $fs, $fa) -> fragments of a circle of radius 10, as OpenSCAD 2021.01 makes them
#: (measured with its binary: the facets of cylinder(r = 10, h = 1), 4 n - 4 for n)
SPECIALS = [
    ((INF, 2.0, 12.0), 3),
    ((-INF, 2.0, 12.0), 3),
    ((NAN, 2.0, 12.0), 3),
    ((0.0, 2.0, NAN), 32),  # a NaN $fa: the $fs rule alone
    ((0.0, NAN, 12.0), 30),  # a NaN $fs: the $fa rule alone
    ((0.0, NAN, NAN), 5),
    ((0.0, 2.0, INF), 5),
    ((0.0, INF, 12.0), 5),
    ((0.0, 0.0, 12.0), 30),  # $fs raised to 0.01
    ((0.0, 2.0, 0.0), 32),  # $fa raised to 0.01
    ((2.5, 2.0, 12.0), 3),
    ((7.9, 2.0, 12.0), 7),
]


def _raised(value: float) -> float:
    """OpenSCAD's floor on $fa and $fs (a NaN passes it)."""
    return F_MINIMUM if value < F_MINIMUM else value


@pytest.mark.parametrize("specials, expected", SPECIALS)
def test_fragments_of_infinite_and_nan_specials(specials, expected):
    """One formula for the builtins and the builder, with 2021.01's answer where $fn, $fs
    or $fa is infinite or NaN (our evaluator refuses those; the builder takes them)."""
    fn, fs, fa = specials
    assert fragments_from_r(10.0, fn, _raised(fs), _raised(fa)) == expected


def _scad_number(x: float) -> str:
    return {INF: "1/0", -INF: "-1/0"}.get(x, "0/0" if math.isnan(x) else repr(x))


@needs_openscad
def test_special_cases_are_openscad_2021s(tmp_path: Path):
    """The table above, measured again with the binary."""
    for k, ((fn, fs, fa), expected) in enumerate(SPECIALS):
        scad = tmp_path / f"c{k}.scad"
        pairs = zip(("$fn", "$fs", "$fa"), (fn, fs, fa), strict=True)
        values = ", ".join(f"{name} = {_scad_number(v)}" for name, v in pairs)
        scad.write_text(f"cylinder(r = 10, h = 1, {values});\n")
        facets = openscad_export(scad, ".stl", tmp_path).count("facet normal")
        assert (facets + 4) // 4 == expected, (fn, fs, fa)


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
