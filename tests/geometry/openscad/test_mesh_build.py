"""The mesh builder on hand-made CSG trees: OpenSCAD 2021.01's tessellation rules, closed-form
volumes, booleans, transforms and colours."""

from __future__ import annotations

import math

import manifold3d as mf
import numpy as np
import pytest
import trimesh

from geometry.errors import ScadError
from geometry.openscad import csg
from geometry.openscad.extrude import linear_extrude_mesh
from geometry.openscad.fragments import fragments_from_r
from geometry.openscad.mesh_arrays import DEFAULT_RGBA, mesh_arrays, rgba_to_uint8
from geometry.openscad.mesh_build import build
from geometry.openscad.tessellation import snap_2d
from tests.geometry.openscad.test_fragments import extrusion, ngon_points

REL = 1e-9
RED = (1.0, 0.0, 0.0, 1.0)
BLUE = (0.0, 0.0, 1.0, 1.0)


def solid(node: csg.Node) -> mf.Manifold:
    shape, _ = build(node)
    assert isinstance(shape, mf.Manifold)
    return shape


def verts(shape: mf.Manifold) -> np.ndarray:
    return np.asarray(shape.to_mesh64().vert_properties)[:, :3]


def as_trimesh(shape: mf.Manifold) -> trimesh.Trimesh:
    mesh = shape.to_mesh64()
    return trimesh.Trimesh(
        np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts), process=False
    )


def ngon_area(r: float, n: int) -> float:
    return 0.5 * n * r * r * math.sin(2 * math.pi / n)


def shoelace(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def tooth_points(n: int, radii: list[float]) -> np.ndarray:
    """The SM-465 tooth profile, computed like OpenSCAD (exact at multiples of 90 degrees)."""
    pts = []
    for i in range(n):
        a = 360 * i / n
        c, s = (
            (0.0, 1.0)
            if a == 90
            else (-1.0, 0.0)
            if a == 180
            else (0.0, -1.0)
            if a == 270
            else (math.cos(math.radians(a)), math.sin(math.radians(a)))
        )
        r = radii[i % len(radii)]
        pts.append((r * c, r * s))
    return np.array(pts)


def assert_closed(shape: mf.Manifold) -> None:
    m = as_trimesh(shape)
    assert m.is_watertight and m.is_winding_consistent
    assert m.volume > 0
    assert len(shape.decompose()) == 1


# ---- extrusion slices ----------------------------------------------------------------


def test_slice_layers_in_the_mesh():
    node, _ = extrusion(45, twist=100)
    z = np.unique(np.round(verts(solid(node))[:, 2], 9))
    assert len(z) == 10  # 9 slices


# ---- 3D primitives ---------------------------------------------------------------------


def test_cube_corner_and_centre():
    a = solid(csg.Cube((1, 2, 3)))
    assert np.allclose(a.bounding_box(), (0, 0, 0, 1, 2, 3))
    b = solid(csg.Cube((1, 2, 3), center=True))
    assert np.allclose(b.bounding_box(), (-0.5, -1, -1.5, 0.5, 1, 1.5))
    assert b.volume() == pytest.approx(6, rel=REL)
    assert_closed(b)


def test_degenerate_primitives_are_empty():
    for node in (
        csg.Cube((0, 1, 1)),
        csg.Cylinder(0, 1, 1, 10),
        csg.Sphere(0, 10),
        csg.Cylinder(1, 0, 0, 10),
    ):
        assert build(node)[0] is None


@pytest.mark.parametrize("n", [3, 5, 29, 30, 64])
def test_cylinder_is_an_ngon_prism_with_vertex_0_on_x(n):
    c = solid(csg.Cylinder(h=7, r1=3, r2=3, fragments=n))
    v = verts(c)
    assert len(v) == 2 * n
    assert np.any(np.all(np.isclose(v, [3, 0, 0]), axis=1))
    angles = np.sort(np.round(np.degrees(np.arctan2(v[:, 1], v[:, 0])) % 360, 9))
    assert np.allclose(np.unique(angles), 360 * np.arange(n) / n)
    assert c.volume() == pytest.approx(ngon_area(3, n) * 7, rel=REL)
    assert_closed(c)


def test_cylinder_centre_and_frustum_volume():
    n, r1, r2, h = 30, 54.0, 60.0, 10.5
    f = solid(csg.Cylinder(h=h, r1=r1, r2=r2, fragments=n, center=True))
    assert np.allclose(f.bounding_box()[2::3], (-h / 2, h / 2))
    a1, a2 = ngon_area(r1, n), ngon_area(r2, n)
    assert f.volume() == pytest.approx(h / 3 * (a1 + a2 + math.sqrt(a1 * a2)), rel=REL)
    assert_closed(f)


def test_cone_has_an_apex():
    c = solid(csg.Cylinder(h=4, r1=2, r2=0, fragments=12))
    assert len(verts(c)) == 13
    assert c.volume() == pytest.approx(ngon_area(2, 12) * 4 / 3, rel=REL)


@pytest.mark.parametrize("n", [5, 8, 30])
def test_sphere_rings_like_openscad(n):
    r = 10.0
    s = solid(csg.Sphere(r, n))
    v = verts(s)
    rings = (n + 1) // 2
    phis = 180.0 * (np.arange(rings) + 0.5) / rings
    assert len(v) == rings * n
    assert np.allclose(
        np.sort(np.unique(np.round(v[:, 2], 9))), np.sort(np.round(r * np.cos(np.radians(phis)), 9))
    )
    # vertex 0 of each ring on +X
    top = v[np.isclose(v[:, 2], r * math.cos(math.radians(phis[0])))]
    assert np.any(np.isclose(top[:, 1], 0) & (top[:, 0] > 0))
    # closed form: a stack of n-gon frusta between consecutive rings
    radii, zs = r * np.sin(np.radians(phis)), r * np.cos(np.radians(phis))
    vol = 0.0
    for i in range(rings - 1):
        a1, a2 = ngon_area(radii[i], n), ngon_area(radii[i + 1], n)
        vol += (zs[i] - zs[i + 1]) / 3 * (a1 + a2 + math.sqrt(a1 * a2))
    assert s.volume() == pytest.approx(vol, rel=REL)
    assert_closed(s)


def test_polyhedron_openscad_winding():
    pts = ((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1))
    faces = (
        (0, 1, 2, 3),
        (4, 5, 1, 0),
        (7, 6, 5, 4),
        (5, 6, 2, 1),
        (6, 7, 3, 2),
        (7, 4, 0, 3),
    )  # the OpenSCAD manual's cube: clockwise seen from outside
    p = solid(csg.Polyhedron(pts, faces))
    assert p.volume() == pytest.approx(1.0, rel=REL)
    assert_closed(p)


def test_open_polyhedron_is_an_error():
    pts = ((0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1))
    with pytest.raises(ScadError, match="manifold"):
        build(csg.Polyhedron(pts, ((0, 1, 2), (0, 3, 1), (0, 2, 3))))


# ---- 2D and extrusions ---------------------------------------------------------------


def _area(node: csg.Node) -> float:
    shape, _ = build(node)
    assert isinstance(shape, mf.CrossSection)
    return shape.area()


def test_polygon_either_winding():
    ccw = ((0, 0), (2, 0), (2, 1), (0, 1))
    assert _area(csg.Polygon(ccw)) == pytest.approx(2)
    assert _area(csg.Polygon(ccw[::-1])) == pytest.approx(2)


def test_polygon_paths_even_odd():
    pts = ((0, 0), (4, 0), (4, 4), (0, 4), (1, 1), (1, 3), (3, 3), (3, 1))
    # the hole winds the same way as the outline: even-odd still makes it a hole
    same = csg.Polygon(pts, paths=((0, 1, 2, 3), (4, 7, 6, 5)))
    other = csg.Polygon(pts, paths=((0, 1, 2, 3), (4, 5, 6, 7)))
    assert _area(same) == pytest.approx(12)
    assert _area(other) == pytest.approx(12)
    assert _area(csg.Polygon(pts, paths=((4, 5, 6, 7),))) == pytest.approx(4)


def test_circle_square():
    assert _area(csg.Circle(2, 7)) == pytest.approx(ngon_area(2, 7), rel=REL)
    shape, _ = build(csg.Square((2, 3), center=True))
    assert np.allclose(shape.bounds(), (-1, -1.5, 1, 1.5))


def test_polygon_snapped_to_openscad_clipper_grid():
    p = np.array([[-1 / 3, -1 / 7], [1 / 3, 0], [0, 1 / 3]])
    shape, _ = build(csg.Polygon(tuple(map(tuple, p))))
    got = np.vstack(shape.to_polygons())
    # measured: openscad 2021.01 exports -0.333328, -0.142853, 0.333328 (2^-16, toward 0)
    for want in snap_2d(p):
        assert np.min(np.abs(got - want).sum(axis=1)) < 1e-9
    assert np.allclose(snap_2d(p)[0], [-0.3333282470703125, -0.142852783203125])


@pytest.mark.parametrize(
    "n, radii, h",
    [
        (100, [40.5, 45, 45, 40.5], 25),
        (100, [54, 60, 60, 54], 25),
        (200, [45, 42.75, 42.75, 45], 8),
        (200, [48, 45.6, 45.6, 48], 8),
    ],
)
def test_tooth_profile_prism_closed_form(n, radii, h):
    pts = tooth_points(n, radii)
    s = solid(csg.LinearExtrude(height=h, children=(csg.Polygon(tuple(map(tuple, pts))),)))
    assert s.volume() == pytest.approx(shoelace(snap_2d(pts)) * h, rel=REL)
    assert s.volume() == pytest.approx(shoelace(pts) * h, rel=1e-6)  # grid shift is tiny
    assert len(s.to_mesh64().vert_properties) == 2 * n
    assert_closed(s)


def test_extrude_centre_and_scale():
    sq = csg.Square((2, 2), center=True)
    s = solid(csg.LinearExtrude(height=6, children=(sq,), center=True, scale=(0.5, 0.5)))
    assert np.allclose(s.bounding_box(), (-1, -1, -3, 1, 1, 3))
    a1, a2 = 4.0, 1.0
    assert s.volume() == pytest.approx(6 / 3 * (a1 + a2 + math.sqrt(a1 * a2)), rel=REL)
    cone = solid(csg.LinearExtrude(height=3, children=(sq,), scale=(0, 0)))
    assert cone.volume() == pytest.approx(4.0, rel=REL)
    assert_closed(cone)


def test_twist_is_clockwise():
    sq = csg.Polygon(((1, 0), (0, 1), (-1, 0), (0, -1)))
    s = solid(csg.LinearExtrude(height=1, children=(sq,), twist=45, slices=1))
    v = verts(s)
    top = v[np.isclose(v[:, 2], 1)]
    want = (math.cos(math.radians(-45)), math.sin(math.radians(-45)))
    assert np.min(np.hypot(top[:, 0] - want[0], top[:, 1] - want[1])) < 1e-12


def _twisted_volume(twist: float, diagonal: str | None = None) -> float:
    """Volume of the r 45 100-gon extruded 10 tall with ``twist``; ``diagonal`` forces every
    side quad's split: 'up' = bottom prev -> top curr, 'down' = bottom curr -> top prev."""
    pts = np.array(ngon_points(45, 100))
    node = csg.LinearExtrude(
        height=10, children=(csg.Polygon(tuple(map(tuple, pts))),), twist=twist
    )
    outline = snap_2d(pts)
    v, t = linear_extrude_mesh(node, [outline])
    if diagonal is not None:
        n, slices = len(outline), len(np.unique(v[:, 2])) - 1
        sides = []
        for j in range(slices):
            for k in range(n):
                p1, q1 = j * n + k, j * n + (k + 1) % n
                p2, q2 = p1 + n, q1 + n
                sides += (
                    [(p1, q1, q2), (p1, q2, p2)]
                    if diagonal == "up"
                    else [(p1, q1, p2), (q1, q2, p2)]
                )
        t = np.vstack([np.array(sides), t[len(sides) :]])
    return abs(trimesh.Trimesh(v, t, process=False).volume)


@pytest.mark.parametrize("twist, openscad_diagonal", [(15, "up"), (-15, "down")])
def test_twisted_quad_diagonal_matches_openscad(twist, openscad_diagonal):
    # openscad 2021.01 -o of linear_extrude(height=10, twist=+-15) of this 100-gon (r 45):
    # 63481.001693 mm^3 both ways (its ASCII STL rounds to 6 digits, hence 1e-6)
    reference = 63481.001693247
    other = "down" if openscad_diagonal == "up" else "up"
    assert _twisted_volume(twist) == pytest.approx(reference, rel=1e-6)
    assert _twisted_volume(twist, openscad_diagonal) == pytest.approx(reference, rel=1e-6)
    assert abs(_twisted_volume(twist, other) - reference) / reference > 1e-3


def test_extrude_with_hole():
    ring = csg.Boolean("difference", (csg.Circle(10, 40), csg.Circle(5, 40)))
    s = solid(csg.LinearExtrude(height=2, children=(ring,), twist=30))
    assert_closed(s)
    flat = solid(csg.LinearExtrude(height=2, children=(ring,)))
    assert flat.volume() == pytest.approx(2 * (ngon_area(10, 40) - ngon_area(5, 40)), rel=1e-6)


@pytest.mark.parametrize("angle", [360.0, 90.0, -120.0])
def test_rotate_extrude_rectangle(angle):
    rect = csg.Polygon(((10, 0), (14, 0), (14, 3), (10, 3)))
    s = solid(csg.RotateExtrude(children=(rect,), angle=angle))
    n = max(int(fragments_from_r(14, 0, 2, 12) * abs(angle) / 360), 1)
    wedge = math.radians(abs(angle)) / n
    want = 0.5 * n * math.sin(wedge) * (14**2 - 10**2) * 3
    assert s.volume() == pytest.approx(want, rel=REL)
    assert_closed(s)
    v = verts(s)
    if angle == 360.0:  # OpenSCAD starts a full revolution on -X
        assert np.any(np.all(np.isclose(v, [-14, 0, 0]), axis=1))


def test_rotate_extrude_fragments_from_max_x_and_odd_counts():
    tri = csg.Polygon(((0, 0), (3, 0), (0, 3)))
    s = solid(csg.RotateExtrude(children=(tri,), fn=7))
    v = verts(s)
    ring = v[np.isclose(v[:, 2], 0) & (np.hypot(v[:, 0], v[:, 1]) > 1)]
    assert len(ring) == 7
    ang = np.degrees(np.arctan2(ring[:, 1], ring[:, 0])) % 360
    assert np.any(np.isclose(ang, 180)) and not np.any(np.isclose(ang, 0))
    assert_closed(s)


def test_rotate_extrude_rejects_both_sides_of_the_axis():
    sq = csg.Square((4, 1), center=True)
    with pytest.raises(ScadError, match="same X coordinate sign"):
        build(csg.RotateExtrude(children=(sq,)))


# ---- operations ----------------------------------------------------------------------


def _cube_at(x: float, size: float = 2.0) -> csg.Node:
    return csg.Transform(
        ((1, 0, 0, x), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1)), (csg.Cube((size, size, size)),)
    )


def test_booleans():
    a, b = _cube_at(0), _cube_at(1)
    assert solid(csg.Boolean("union", (a, b))).volume() == pytest.approx(12)
    assert solid(csg.Boolean("difference", (a, b))).volume() == pytest.approx(4)
    assert solid(csg.Boolean("intersection", (a, b))).volume() == pytest.approx(4)
    assert build(csg.Boolean("intersection", (a, _cube_at(5))))[0] is None
    assert build(csg.Boolean("difference", (a, csg.Cube((9, 9, 9)))))[0] is None


def test_hull_3d_and_2d():
    h = solid(csg.Hull((csg.Cube((1, 1, 1)), _cube_at(3, 1))))
    assert h.volume() == pytest.approx(4)
    flat, _ = build(
        csg.Hull(
            (
                csg.Square((1, 1)),
                csg.Transform(
                    ((1, 0, 0, 3), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1)), (csg.Square((1, 1)),)
                ),
            )
        )
    )
    assert flat.area() == pytest.approx(4)


def test_projection():
    box = csg.Transform(
        ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, -1), (0, 0, 0, 1)), (csg.Cube((2, 3, 4)),)
    )
    shadow, _ = build(csg.Projection((box,)))
    assert shadow.area() == pytest.approx(6)
    cone = csg.Cylinder(h=2, r1=2, r2=0, fragments=4, center=True)
    cut, _ = build(csg.Projection((cone,), cut=True))
    assert cut.area() == pytest.approx(2.0)  # the square of circumradius 1 at z = 0


def test_mirror_transform_keeps_a_valid_solid():
    tri = csg.Polygon(((0, 0), (3, 0), (0, 2)))
    body = csg.LinearExtrude(height=1, children=(tri,), twist=20)
    mirror = ((-1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))
    m = solid(csg.Transform(mirror, (body,)))
    assert m.volume() == pytest.approx(solid(body).volume(), rel=REL)
    assert m.bounding_box()[0] < -2.9 and m.bounding_box()[3] <= 1e-12
    assert_closed(m)
    flat, _ = build(csg.Transform(mirror, (tri,)))
    assert flat.area() == pytest.approx(3.0, rel=1e-6)


def test_mixing_2d_and_3d_is_an_error():
    with pytest.raises(ScadError, match="mixing 2D and 3D"):
        build(csg.Boolean("union", (csg.Cube((1, 1, 1)), csg.Square((1, 1)))))


def test_unknown_node_is_an_error():
    class Weird(csg.Node):
        pass

    with pytest.raises(ScadError, match="unsupported"):
        build(Weird())


# ---- colour --------------------------------------------------------------------------


def _colors_of(node: csg.Node) -> set[tuple[int, ...]]:
    shape, table = build(node)
    arrays = mesh_arrays(shape, table)
    assert arrays.face_colors.shape == (len(arrays.triangles), 4)
    return {tuple(int(x) for x in c) for c in arrays.face_colors}


def test_colours_survive_booleans():
    red, blue = csg.Color(RED, (_cube_at(0),)), csg.Color(BLUE, (_cube_at(1),))
    assert _colors_of(csg.Boolean("union", (red, blue))) == {(255, 0, 0, 255), (0, 0, 255, 255)}
    cut = _colors_of(csg.Boolean("difference", (red, blue)))
    assert cut == {(255, 0, 0, 255), (0, 0, 255, 255)}  # the cut face keeps the cutter's


def test_inner_colour_wins_and_default_colour():
    inner = csg.Color(RED, (csg.Color(BLUE, (csg.Cube((1, 1, 1)),)),))
    assert _colors_of(inner) == {(0, 0, 255, 255)}
    plain = _colors_of(csg.Cube((1, 1, 1)))
    assert plain == {tuple(int(x) for x in rgba_to_uint8(DEFAULT_RGBA))}
    assert plain == {(249, 215, 44, 255)}


def test_colour_of_an_extrusion_and_a_hull():
    ext = csg.Color(RED, (csg.LinearExtrude(height=1, children=(csg.Square((1, 1)),)),))
    assert _colors_of(ext) == {(255, 0, 0, 255)}
    hull = csg.Color(BLUE, (csg.Hull((csg.Cube((1, 1, 1)), _cube_at(3, 1))),))
    assert _colors_of(hull) == {(0, 0, 255, 255)}
