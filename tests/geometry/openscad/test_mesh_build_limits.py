"""The mesh builder's guards: no non-finite or out-of-range coordinate reaches manifold3d
or Clipper2, fragment and slice counts, triangle budgets per body and in all, the time
limit, and CSG trees as deep as the nesting limit allows."""

from __future__ import annotations

import math

import pytest

from geometry.errors import ScadError
from geometry.openscad import csg
from geometry.openscad.limits import Budget, Limits
from geometry.openscad.mesh_build import MeshBuilder
from geometry.openscad.tessellation import check_coordinates

SRC = csg.SourceRef("m.scad", 4, 2)
IDENTITY = ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))


def shift(x: float) -> csg.Matrix4:
    return ((1.0, 0.0, 0.0, x), *IDENTITY[1:])


def scaled(k: float) -> csg.Matrix4:
    return ((k, 0.0, 0.0, 0.0), (0.0, k, 0.0, 0.0), (0.0, 0.0, k, 0.0), IDENTITY[3])


def cube(size: float = 1.0) -> csg.Cube:
    return csg.Cube((size, size, size))


def fails(node: csg.Node, limits: Limits | None = None) -> ScadError:
    with pytest.raises(ScadError) as info:
        MeshBuilder(Budget(limits or Limits())).build(node)
    err = info.value
    assert (err.file, err.line, err.column) == ("m.scad", 4, 2), str(err)
    return err


@pytest.mark.parametrize(
    ("node", "fragment"),
    [
        (csg.Transform(shift(math.inf), (cube(),), src=SRC), "non-finite coordinate (inf)"),
        (csg.Transform(shift(math.nan), (cube(),), src=SRC), "non-finite coordinate (nan)"),
        (csg.Transform(scaled(1e6), (cube(1e4),), src=SRC), "coordinate of 1e10 mm"),
        (csg.Transform(shift(2e9), (cube(),), src=SRC), "coordinate of 2e9 mm"),
        (csg.Cube((1.0, math.nan, 1.0), src=SRC), "non-finite coordinate (nan)"),
        (csg.Sphere(2e9, 8, src=SRC), "a coordinate of 1.84776e9 mm"),
        (
            csg.Polyhedron(
                ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1e300)),
                ((0, 1, 2), (0, 3, 1), (0, 2, 3), (1, 3, 2)),
                src=SRC,
            ),
            "coordinate of 1e300 mm",
        ),
        (csg.Square((1e300, 1.0), src=SRC), "coordinate of 1e300 mm"),
        (csg.Polygon(((0.0, 0.0), (1e12, 0.0), (0.0, 1.0)), src=SRC), "coordinate of 1e12 mm"),
        (
            csg.Transform(scaled(1e5), (csg.Circle(1e5, 8),), src=SRC),
            "a coordinate of -1e10 mm",
        ),
        (
            csg.LinearExtrude(1.0, (csg.Square((10.0, 10.0)),), scale=(1e9, 1e9), src=SRC),
            "a coordinate of 1e10 mm",
        ),
    ],
)
def test_coordinates_outside_the_kernels_range_are_located(node: csg.Node, fragment: str) -> None:
    err = fails(node)
    assert fragment in err.message
    assert "±1e9 mm the geometry kernels handle" in err.message or "non-finite" in err.message


def test_coordinates_at_the_range_build() -> None:
    shape = MeshBuilder().build(csg.Transform(shift(1e9 - 1.0), (cube(),)))
    assert shape is not None and shape.volume() == pytest.approx(1.0, rel=1e-6)
    assert check_coordinates(__import__("numpy").array([1e9, -1e9]), None) is not None


@pytest.mark.parametrize(
    ("node", "fragment"),
    [
        (csg.Sphere(1.0, 20_000, src=SRC), "sphere(): 20,000 fragments per circle"),
        (csg.Circle(1.0, 20_000, src=SRC), "circle(): 20,000 fragments per circle"),
        (csg.Cylinder(1.0, 1.0, 1.0, 20_000, src=SRC), "cylinder(): 20,000 fragments"),
        (
            csg.RotateExtrude((csg.Square((1.0, 1.0)),), fn=20_000.0, src=SRC),
            "rotate_extrude(): 20,000 fragments per circle",
        ),
        (
            csg.LinearExtrude(1.0, (csg.Square((1.0, 1.0)),), twist=1e300, src=SRC),
            "linear_extrude(): 1.23413e298 slices",
        ),
        (
            csg.LinearExtrude(1.0, (csg.Square((1.0, 1.0)),), slices=50_000, src=SRC),
            "linear_extrude(): 50,000 slices",
        ),
    ],
)
def test_fragment_and_slice_limit(node: csg.Node, fragment: str) -> None:
    err = fails(node)
    assert fragment in err.message
    assert "(limit 10,000; set SCAD_MAX_FRAGMENTS to raise it)" in err.message


def test_body_triangles_counted_before_they_are_made() -> None:
    """A $fn = 5000 sphere would be 25 million triangles: refused before a list of them."""
    err = fails(csg.Sphere(1.0, 5000, src=SRC))
    assert err.message == (
        "the body's primitives have 25,000,000 triangles or more "
        "(limit 1,000,000; set SCAD_MAX_BODY_TRIANGLES to raise it)"
    )
    many = csg.Group(tuple(csg.Transform(shift(2.0 * i), (cube(),)) for i in range(10)), src=SRC)
    with pytest.raises(ScadError, match="108 triangles or more .limit 100;"):
        MeshBuilder(Budget(Limits(body_triangles=100))).build(many)
    assert MeshBuilder(Budget(Limits(body_triangles=120))).build(many) is not None


def test_all_bodies_share_the_triangle_budget() -> None:
    budget = Budget(Limits(triangles=30))
    MeshBuilder(budget).build(cube())
    MeshBuilder(budget).build(cube())
    with pytest.raises(
        ScadError, match="the bodies have 36 triangles or more .limit 30; set SCAD_MAX_TRIANGLES"
    ):
        MeshBuilder(budget).build(cube())


def test_hull_results_counted() -> None:
    spheres = tuple(csg.Transform(shift(30.0 * i), (csg.Sphere(10.0, 60),)) for i in range(2))
    node = csg.Hull(spheres, src=SRC)
    limits = Limits(body_triangles=9000)  # the spheres fit (2 x 3,600), their hull too not
    with pytest.raises(ScadError, match="primitives have [0-9,]+ triangles or more .limit 9,000;"):
        MeshBuilder(Budget(limits)).build(node)
    assert MeshBuilder(Budget(Limits(body_triangles=20_000))).build(node) is not None


def test_building_checks_the_time_limit() -> None:
    class Clock:
        now = 0.0

        def __call__(self) -> float:
            self.now += 1.0
            return self.now

    nodes = tuple(csg.Transform(shift(2.0 * i), (cube(),), src=SRC) for i in range(600))
    with pytest.raises(ScadError) as info:
        MeshBuilder(Budget(Limits(seconds=3), clock=Clock())).build(csg.Group(nodes))
    assert (
        info.value.message
        == "out of time while building meshes (limit 3 s; set SCAD_TIME_LIMIT to raise it)"
    )
    assert info.value.line == 4


def test_a_tree_as_deep_as_the_limits_allow_builds() -> None:
    """3,000 nested groups (2,000 source levels + 1,000 calls) hit RecursionError before."""
    node: csg.Node = cube()
    for i in range(3000):
        node = csg.Group((node,)) if i % 2 else csg.Transform(shift(0.001), (node,))
    shape = MeshBuilder(Budget(Limits(depth=2000))).build(node)
    assert shape.volume() == pytest.approx(1.0)
