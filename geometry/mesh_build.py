"""CSG tree -> manifold3d solids, reproducing OpenSCAD 2021.01's tessellation exactly.

Every primitive and extrusion is built here as an explicit indexed mesh with OpenSCAD's
vertex placement (vertex 0 at angle 0, its sphere rings, its twisted-extrusion slice count
and quad diagonals, its rotate_extrude rings); only the booleans, hulls and 2D polygon
clipping are left to manifold3d / Clipper2. Nothing here knows the OpenSCAD language.

Colour: every leaf solid gets its own manifold "original ID" (reserved and passed in the
MeshGL run table), mapped to the RGBA in force at its statement. manifold keeps the
original ID of every output triangle through booleans, so ``face_colors`` recovers a
per-triangle colour of any result. Uncoloured geometry gets ``DEFAULT_RGBA``: OpenSCAD's
own default face colour (#f9d72c, the CGAL render's yellow).

Limits (``geometry.scad_limits``): no vertex that is not finite or lies beyond
``MAX_COORDINATE`` reaches manifold3d or Clipper2 (they crash or silently lose geometry
there), checked on every leaf mesh, 2D outline and transform result; fragment and slice
counts stay within ``fragments``; the triangles of a body's leaves (counted before they
are made) and of each boolean or hull result stay within ``body_triangles``, all leaves
of a build within ``triangles``; the build checks the time limit as it goes.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import manifold3d as mf
import numpy as np

from geometry import csg
from geometry.errors import ScadError
from geometry.scad_limits import (
    COORDINATE_RANGE,
    MAX_COORDINATE,
    Budget,
    count_text,
    number_text,
    run_deep,
)

DEFAULT_RGBA: csg.RGBA = (249 / 255, 215 / 255, 44 / 255, 1.0)
GRID_FINE = 0.00000095367431640625  # OpenSCAD's GRID_FINE: radii below it count as zero
CLIPPER_SCALE = 65536.0  # OpenSCAD 2021.01 runs 2D geometry through Clipper on a 2^-16 grid

Shape = mf.Manifold | mf.CrossSection | None


# ---- OpenSCAD's numeric rules ----------------------------------------------------------


def fragments_from_r(r: float, fn: float, fs: float, fa: float) -> int:
    """OpenSCAD 2021.01 ``Calc::get_fragments_from_r``."""
    if r < GRID_FINE or math.isinf(fn) or math.isnan(fn):
        return 3
    if fn > 0.0:
        return int(fn) if fn >= 3 else 3
    return int(math.ceil(max(min(360.0 / fa, r * 2 * math.pi / fs), 5)))


def _min_twist_slices(twist: float) -> int:
    return max(int(math.ceil(abs(twist) / 120.0)), 1)


def helix_slices(r: float, height: float, twist: float, fn: float, fs: float, fa: float) -> int:
    """Default slices of a twisted, unscaled extrusion (OpenSCAD ``get_helix_slices``).

    The helix a vertex at radius ``r`` traces has length ``T * sqrt(r^2 + c^2)`` with
    ``T`` the twist in radians and ``c = height / T``; one slice per ``$fs`` of it, but
    no more than one per ``$fa`` of twist, and at least one per 120 degrees.
    """
    twist = abs(twist)
    min_slices = _min_twist_slices(twist)
    if r < GRID_FINE or math.isinf(fn) or math.isnan(fn):
        return min_slices
    if fn > 0.0:
        return max(int(math.ceil(twist / 360.0 * fn)), min_slices)
    t = math.radians(twist)
    c = height / t
    length = t * math.sqrt(r * r + c * c)
    if not math.isfinite(length):  # a tiny twist: c * c overflows; t * c is the height
        length = math.hypot(t * r, height)
    fs_slices = int(math.ceil(length / fs))
    fa_slices = int(math.ceil(twist / fa))
    return max(min(fa_slices, fs_slices), min_slices)


def _conical_spiral_length(r0: float, r1: float, height: float, t: float) -> float:
    """Arc length of r(θ) = r0 + (r1 - r0)·θ/t, z = height·θ/t over θ ∈ [0, t]."""
    a = (r1 - r0) / t
    b2 = (height / t) ** 2
    if abs(a) < 1e-15:
        return t * math.sqrt(r0 * r0 + b2)
    k2 = (a * a + b2) / (a * a)  # integrand |a| * sqrt(u^2 + k2) with u = r / a

    def antiderivative(u: float) -> float:
        s = math.sqrt(u * u + k2)
        return 0.5 * (u * s + k2 * math.log(u + s))

    u0, u1 = sorted((r0 / a, r1 / a))
    return abs(a) * (antiderivative(u1) - antiderivative(u0))


def conical_helix_slices(
    r: float, height: float, twist: float, scale: float, fn: float, fs: float, fa: float
) -> int:
    """Default slices of a twisted extrusion with a uniform top scale.

    Measured against OpenSCAD 2021.01: the length of the conical spiral a vertex traces,
    between radius ``r`` and ``r * s`` where ``s = min(scale, 1/scale)`` (2021.01 treats a
    growing extrusion like the equally shrinking one), one slice per ``$fs``, capped by
    ``$fa`` as for a helix.
    """
    twist = abs(twist)
    min_slices = _min_twist_slices(twist)
    if r < GRID_FINE or math.isinf(fn) or math.isnan(fn):
        return min_slices
    if fn > 0.0:
        return max(int(math.ceil(twist * fn / 360.0)), min_slices)
    s = scale if scale <= 1.0 else 1.0 / scale
    try:
        length = _conical_spiral_length(r, r * s, height, math.radians(twist))
    except (OverflowError, ValueError, ZeroDivisionError):
        length = math.inf
    if not math.isfinite(length):  # a tiny twist: the spiral is the straight slant
        length = math.hypot(height, r - r * s)
    fs_slices = int(math.ceil(length / fs))
    fa_slices = int(math.ceil(twist / fa))
    return max(min(fa_slices, fs_slices), min_slices)


def diagonal_slices(delta: float, height: float, fn: float, fs: float) -> int:
    """Default slices of an untwisted extrusion with a non-uniform top scale.

    ``delta`` is the largest distance a vertex moves between bottom and top (in XY);
    one slice per ``$fs`` of the diagonal ``sqrt(delta^2 + height^2)`` (``$fn`` if set).
    """
    if delta < GRID_FINE or math.isinf(fn) or math.isnan(fn):
        return 1
    if fn > 0.0:
        return max(int(fn), 1)
    return max(int(math.ceil(math.sqrt(delta * delta + height * height) / fs)), 1)


def extrude_slices(node: csg.LinearExtrude, points: np.ndarray) -> int:
    """OpenSCAD 2021.01's slice count for ``node`` extruding a shape with vertices ``points``."""
    if node.slices is not None:
        return max(int(node.slices), 1)
    sx, sy = node.scale
    r = float(np.sqrt((points**2).sum(axis=1).max())) if len(points) else 0.0
    if node.twist != 0.0:
        if sx == 1.0 and sy == 1.0:
            return helix_slices(r, node.height, node.twist, node.fn, node.fs, node.fa)
        if sx != sy:
            return helix_slices(r, node.height, node.twist, node.fn, node.fs, node.fa)
        return conical_helix_slices(r, node.height, node.twist, sx, node.fn, node.fs, node.fa)
    if sx != sy:
        moved = points - points * np.array([sx, sy])
        delta = float(np.sqrt((moved**2).sum(axis=1).max())) if len(points) else 0.0
        return diagonal_slices(delta, node.height, node.fn, node.fs)
    return 1


def _cos_sin_deg(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of angles in degrees, exact at multiples of 90 (as OpenSCAD's)."""
    rad = np.radians(angles)
    c, s = np.cos(rad), np.sin(rad)
    quarter = np.isclose(np.mod(angles, 90.0), 0.0, atol=0.0, rtol=0.0)
    if quarter.any():
        k = (np.round(angles[quarter] / 90.0).astype(int)) % 4
        c[quarter] = np.array([1.0, 0.0, -1.0, 0.0])[k]
        s[quarter] = np.array([0.0, 1.0, 0.0, -1.0])[k]
    return c, s


def circle_points(r: float, n: int) -> np.ndarray:
    """OpenSCAD's ``n``-gon of circumradius ``r``: vertex i at angle 360·i/n."""
    c, s = _cos_sin_deg(360.0 * np.arange(n) / n)
    return np.column_stack([r * c, r * s])


# ---- the builder ---------------------------------------------------------------------


@dataclass
class ColorTable:
    """Maps manifold original IDs of leaf solids to their RGBA (None: uncoloured)."""

    rgba: dict[int, csg.RGBA | None] = field(default_factory=dict)

    def lookup(self, original_id: int, default: csg.RGBA = DEFAULT_RGBA) -> csg.RGBA:
        """Colour of ``original_id``; ``default`` when unknown or uncoloured."""
        c = self.rgba.get(original_id)
        return default if c is None else c


class MeshBuilder:
    """Builds CSG nodes into manifold3d shapes, remembering each leaf's colour.

    One builder makes one body: ``triangles`` counts the triangles of its leaves against
    the ``body_triangles`` limit; ``budget`` (default: a new one from the environment) is
    shared by every body of a build for the time and ``triangles`` limits.
    """

    def __init__(self, budget: Budget | None = None) -> None:
        self.colors = ColorTable()
        self.budget = Budget() if budget is None else budget
        self.limits = self.budget.limits
        self.triangles = 0

    # -- entry points --

    def build(self, node: csg.Node, color: csg.RGBA | None = None) -> Shape:
        """Build ``node`` (colour ``color`` in force) to a Manifold, CrossSection or None."""
        return self._deep(lambda: self._build(node, color), node)

    def build_solid(self, nodes: Sequence[csg.Node], color: csg.RGBA | None = None) -> Shape:
        """Union of ``nodes`` (3D or 2D; mixing is an error)."""
        first = nodes[0] if nodes else None
        return self._deep(lambda: self._union(self._children(nodes, color), None), first)

    def _deep(self, work: Callable[[], Shape], node: csg.Node | None) -> Shape:
        """``work()`` on a stack sized for the nesting limits (a located error if even
        that runs out)."""
        try:
            return run_deep(self.budget, work)
        except RecursionError:
            raise ScadError("CSG tree nested too deeply to build", *_where(node)) from None

    def _build(self, node: csg.Node, color: csg.RGBA | None) -> Shape:
        method = getattr(self, f"_build_{type(node).__name__}", None)
        if method is None:
            raise ScadError(f"unsupported CSG node {type(node).__name__}", *_where(node))
        if self.budget.due():
            self.budget.check_time("building meshes", _where(node))
        return method(node, color)

    # -- limits --

    def reserve(self, count: int, node: csg.Node | None) -> None:
        """Count ``count`` triangles of a leaf about to be made, against the limits."""
        self.triangles += count
        if self.triangles > self.limits.body_triangles:
            what = f"the body's primitives have {self.triangles:,} triangles or more"
            raise self.budget.error(what, "body_triangles", _where(node))
        self.budget.add_triangles(count, _where(node))

    def _result(self, shape: Shape, node: csg.Node | None) -> Shape:
        """``shape`` (a boolean or hull result), checked against the body's triangle limit."""
        if isinstance(shape, mf.Manifold) and shape.num_tri() > self.limits.body_triangles:
            what = f"a boolean result has {shape.num_tri():,} triangles"
            raise self.budget.error(what, "body_triangles", _where(node))
        return shape

    def _fragment_count(self, count: int, what: str, node: csg.Node) -> int:
        if count > self.limits.fragments:
            name = re.sub(r"(?<!^)([A-Z])", r"_\1", type(node).__name__).lower()
            what = f"{name}(): {count_text(count)} {what}"
            raise self.budget.error(what, "fragments", _where(node))
        return count

    # -- leaves --

    def leaf(
        self,
        verts: np.ndarray,
        tris: np.ndarray,
        color: csg.RGBA | None,
        node: csg.Node | None = None,
    ) -> mf.Manifold | None:
        """A new original solid from an indexed mesh (outward CCW winding fixed by volume)."""
        if len(tris) == 0:
            return None
        verts = check_coordinates(np.array(verts, dtype=np.float64, order="C"), node)
        tris = np.array(tris, dtype=np.uint64, order="C")
        if _signed_volume(verts, tris) < 0:
            tris = np.array(tris[:, ::-1], order="C")
        oid = mf.Manifold.reserve_ids(1)
        mesh = mf.Mesh64(
            vert_properties=verts,
            tri_verts=tris,
            run_index=np.array([0, tris.size], dtype=np.uint64),
            run_original_id=np.array([oid], dtype=np.uint32),
        )
        solid = mf.Manifold(mesh)
        if solid.status() != mf.Error.NoError:
            raise ScadError(
                f"could not build a manifold solid ({solid.status().name})", *_where(node)
            )
        self.colors.rgba[oid] = color
        return solid

    def _retag(
        self, solid: mf.Manifold, color: csg.RGBA | None, node: csg.Node
    ) -> mf.Manifold | None:
        """Re-create ``solid`` as a new original of one colour (for hull results)."""
        if solid.is_empty():
            return None
        mesh = solid.to_mesh64()
        return self.leaf(
            np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts), color, node
        )

    def _build_Cube(self, node: csg.Cube, color: csg.RGBA | None) -> Shape:
        size = np.asarray(node.size, dtype=np.float64)
        if (size <= 0).any():
            return None
        self.reserve(12, node)
        corners = (
            np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=np.float64)
            * size
        )
        if node.center:
            corners -= size / 2
        tris = np.array(
            [
                [0, 2, 1],
                [1, 2, 3],
                [4, 5, 6],
                [5, 7, 6],
                [0, 1, 4],
                [1, 5, 4],
                [2, 6, 3],
                [3, 6, 7],
                [0, 4, 2],
                [2, 4, 6],
                [1, 3, 5],
                [3, 7, 5],
            ]
        )
        return self.leaf(corners, tris, color, node)

    def _build_Cylinder(self, node: csg.Cylinder, color: csg.RGBA | None) -> Shape:
        if node.h <= 0 or (node.r1 <= 0 and node.r2 <= 0) or node.r1 < 0 or node.r2 < 0:
            return None
        z1, z2 = (-node.h / 2, node.h / 2) if node.center else (0.0, node.h)
        rings = [(node.r1, z1), (node.r2, z2)]
        self._fragment_count(node.fragments, "fragments per circle", node)
        self.reserve(4 * node.fragments, node)
        return self._stacked_rings(rings, node.fragments, color, node)

    def _build_Sphere(self, node: csg.Sphere, color: csg.RGBA | None) -> Shape:
        if node.r <= 0:
            return None
        n = self._fragment_count(node.fragments, "fragments per circle", node)
        count = (n + 1) // 2
        self.reserve(2 * n * count, node)
        phi = 180.0 * (np.arange(count) + 0.5) / count
        c, s = _cos_sin_deg(phi)
        rings = [(node.r * s[i], node.r * c[i]) for i in range(count)]
        return self._stacked_rings(rings, n, color, node)

    def _stacked_rings(
        self, rings: list[tuple[float, float]], n: int, color: csg.RGBA | None, node: csg.Node
    ) -> Shape:
        """Solid of revolution from (radius, z) rings of n-gons (radius 0: an apex)."""
        verts: list[np.ndarray] = []
        index: list[np.ndarray] = []
        count = 0
        for r, z in rings:
            if r <= 0:
                verts.append(np.array([[0.0, 0.0, z]]))
                index.append(np.full(n, count))
                count += 1
            else:
                pts = circle_points(r, n)
                verts.append(np.column_stack([pts, np.full(n, z)]))
                index.append(np.arange(count, count + n))
                count += n
        tris: list[tuple[int, int, int]] = []
        _cap(tris, index[0], flip=True)
        for lo, hi in zip(index, index[1:], strict=False):
            for i in range(n):
                j = (i + 1) % n
                tris.append((lo[i], lo[j], hi[j]))
                tris.append((lo[i], hi[j], hi[i]))
        _cap(tris, index[-1], flip=False)
        clean = [t for t in tris if len(set(t)) == 3]
        return self.leaf(np.vstack(verts), np.array(clean), color, node)

    def _build_Polyhedron(self, node: csg.Polyhedron, color: csg.RGBA | None) -> Shape:
        pts = check_coordinates(np.asarray(node.points, dtype=np.float64).reshape(-1, 3), node)
        self.reserve(sum(max(len(f) - 2, 0) for f in node.faces), node)
        tris: list[tuple[int, int, int]] = []
        for face in node.faces:
            if any(i < 0 or i >= len(pts) for i in face):
                raise ScadError("polyhedron face index out of range", *_where(node))
            tris.extend(_triangulate_face(pts, list(face)[::-1]))  # OpenSCAD faces are CW
        if not tris:
            return None
        mesh = mf.Mesh64(
            vert_properties=np.ascontiguousarray(pts),
            tri_verts=np.ascontiguousarray(np.array(tris), dtype=np.uint64),
        )
        mesh.merge()
        verts = np.asarray(mesh.vert_properties)
        tri = np.asarray(mesh.tri_verts).astype(np.int64)
        merge_to = dict(zip(mesh.merge_from_vert, mesh.merge_to_vert, strict=True))
        if merge_to:
            remap = np.arange(len(verts))
            for a, b in merge_to.items():
                remap[a] = b
            tri = remap[tri]
        return self.leaf(verts, tri, color, node)

    # -- 2D leaves --

    def _build_Square(self, node: csg.Square, color: csg.RGBA | None) -> Shape:
        check_coordinates(np.asarray(node.size, dtype=np.float64), node)
        if node.size[0] <= 0 or node.size[1] <= 0:
            return None
        return mf.CrossSection.square(tuple(node.size), node.center)

    def _build_Circle(self, node: csg.Circle, color: csg.RGBA | None) -> Shape:
        if node.r <= 0:
            return None
        n = self._fragment_count(node.fragments, "fragments per circle", node)
        return _cross_section([check_coordinates(circle_points(node.r, n), node)])

    def _build_Polygon(self, node: csg.Polygon, color: csg.RGBA | None) -> Shape:
        pts = check_coordinates(np.asarray(node.points, dtype=np.float64).reshape(-1, 2), node)
        paths = node.paths if node.paths is not None else [range(len(pts))]
        contours = []
        for path in paths:
            idx = list(path)
            if any(i < 0 or i >= len(pts) for i in idx):
                raise ScadError("polygon path index out of range", *_where(node))
            if len(idx) >= 3:
                contours.append(snap_2d(pts[idx]))
        return _cross_section(contours)

    # -- groups and operations --

    def _children(self, nodes: Sequence[csg.Node], color: csg.RGBA | None) -> list[Shape]:
        return [self._build(child, color) for child in nodes]

    def _build_Empty(self, node: csg.Empty, color: csg.RGBA | None) -> Shape:
        return None

    def _build_Group(self, node: csg.Group, color: csg.RGBA | None) -> Shape:
        return self._union(self._children(node.children, color), node)

    def _build_Color(self, node: csg.Color, color: csg.RGBA | None) -> Shape:
        return self._union(self._children(node.children, tuple(node.rgba)), node)

    def _build_Transform(self, node: csg.Transform, color: csg.RGBA | None) -> Shape:
        shape = self._union(self._children(node.children, color), node)
        m = check_coordinates(np.asarray(node.matrix, dtype=np.float64), node)
        if isinstance(shape, mf.Manifold):
            moved = shape.transform(m[:3, :4].tolist())
            check_coordinates(np.asarray(moved.bounding_box()), node)
            return moved
        if isinstance(shape, mf.CrossSection):
            t2 = [[m[0, 0], m[0, 1], m[0, 3]], [m[1, 0], m[1, 1], m[1, 3]]]
            moved = shape.transform(t2)
            check_coordinates(np.asarray(moved.bounds()), node)
            if m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0] <= 0:  # OpenSCAD re-sanitizes mirrors
                moved = _snapped(moved)
            return _nonempty(moved)
        return None

    def _build_Boolean(self, node: csg.Boolean, color: csg.RGBA | None) -> Shape:
        shapes = self._children(node.children, color)
        _check_dims(shapes, node)
        if node.op == "union":
            return self._union(shapes, node)
        if node.op == "difference":
            if not shapes or shapes[0] is None:
                return None
            rest = [s for s in shapes[1:] if s is not None]
            if not rest:
                return shapes[0]
            return self._result(_boolean([shapes[0], *rest], mf.OpType.Subtract), node)
        if node.op == "intersection":
            if not shapes or any(s is None for s in shapes):
                return None
            return self._result(_boolean(shapes, mf.OpType.Intersect), node)
        raise ScadError(f"unknown boolean operation {node.op!r}", *_where(node))

    def _union(self, shapes: list[Shape], node: csg.Node | None) -> Shape:
        _check_dims(shapes, node)
        present = [s for s in shapes if s is not None]
        if not present:
            return None
        if len(present) == 1:
            return present[0]
        return self._result(_boolean(present, mf.OpType.Add), node)

    def _build_Hull(self, node: csg.Hull, color: csg.RGBA | None) -> Shape:
        shapes = [s for s in self._children(node.children, color) if s is not None]
        _check_dims(shapes, node)
        if not shapes:
            return None
        if isinstance(shapes[0], mf.CrossSection):
            return _nonempty(mf.CrossSection.batch_hull(shapes))
        hull = self._result(mf.Manifold.batch_hull(shapes), node)
        self.reserve(hull.num_tri(), node)
        return self._retag(hull, color, node)

    def _build_Projection(self, node: csg.Projection, color: csg.RGBA | None) -> Shape:
        solid = self._union(self._children(node.children, color), node)
        if solid is None:
            return None
        if not isinstance(solid, mf.Manifold):
            raise ScadError("projection() needs 3D children", *_where(node))
        return _nonempty(solid.slice(0.0) if node.cut else solid.project())

    # -- extrusions --

    def _flat(
        self, node: csg.Node, children: Sequence[csg.Node], what: str
    ) -> mf.CrossSection | None:
        shape = self._union(self._children(children, None), node)
        if shape is not None and not isinstance(shape, mf.CrossSection):
            raise ScadError(f"{what}() needs 2D children", *_where(node))
        return shape

    def _build_LinearExtrude(self, node: csg.LinearExtrude, color: csg.RGBA | None) -> Shape:
        section = self._flat(node, node.children, "linear_extrude")
        if section is None or node.height <= 0:
            return None
        outlines = _outlines(section)
        if not outlines:
            return None
        points = sum(len(o) for o in outlines)
        slices = extrude_slices(node, np.vstack(outlines))
        self._fragment_count(slices, "slices", node)
        self.reserve(2 * points * (slices + 1), node)
        verts, tris = linear_extrude_mesh(node, outlines, slices)
        return self.leaf(verts, tris, color, node)

    def _build_RotateExtrude(self, node: csg.RotateExtrude, color: csg.RGBA | None) -> Shape:
        section = self._flat(node, node.children, "rotate_extrude")
        if section is None or node.angle == 0:
            return None
        outlines = _outlines(section)
        if not outlines:
            return None
        frags = self._fragment_count(
            rotate_extrude_fragments(node, np.vstack(outlines)), "fragments per circle", node
        )
        self.reserve(2 * sum(len(o) for o in outlines) * (frags + 1), node)
        verts, tris = rotate_extrude_mesh(node, outlines)
        return self.leaf(verts, tris, color, node)


# ---- extrusion meshes ------------------------------------------------------------------


def linear_extrude_mesh(
    node: csg.LinearExtrude, outlines: list[np.ndarray], slices: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of OpenSCAD 2021.01's linear_extrude of ``outlines``.

    Outlines are CCW (solid) or CW (hole). Layer j is the profile rotated *clockwise*
    by twist·j/slices and scaled by 1 - (1 - scale)·j/slices. A side quad between layers
    j and j+1 over the outline edge prev -> curr is split along prev(j)–curr(j+1) when
    ``sin(rot_j - rot_j+1) >= 0`` (no or negative twist) for a solid outline, else along
    prev(j+1)–curr(j); hole outlines use the opposite diagonal (OpenSCAD ``add_slice``).
    ``slices`` is ``extrude_slices(node, outlines)`` unless given.
    """
    profile = np.vstack(outlines)
    n = len(profile)
    if slices is None:
        slices = extrude_slices(node, profile)
    h1, h2 = (-node.height / 2, node.height / 2) if node.center else (0.0, node.height)
    sx, sy = node.scale
    apex = sx == 0.0 and sy == 0.0
    layers = []
    for j in range(slices + 1 - int(apex)):
        rot = node.twist * j / slices
        scale = np.array([1 - (1 - sx) * j / slices, 1 - (1 - sy) * j / slices])
        c, s = _cos_sin_deg(np.array([-rot]))
        rmat = np.array([[c[0], -s[0]], [s[0], c[0]]])
        xy = (profile @ rmat.T) * scale
        layers.append(np.column_stack([xy, np.full(n, h1 + (h2 - h1) * j / slices)]))
    if apex:
        layers.append(np.array([[0.0, 0.0, h2]]))
    verts = np.vstack(layers)

    def vid(layer: int, i: int) -> int:
        return verts.shape[0] - 1 if apex and layer == slices else layer * n + i

    tris: list[tuple[int, int, int]] = []
    start = 0
    for outline in outlines:
        m = len(outline)
        positive = _signed_area(outline) > 0
        for j in range(slices):
            rot1, rot2 = node.twist * j / slices, node.twist * (j + 1) / slices
            split_first = math.sin(math.radians(rot1 - rot2)) >= 0.0
            for k in range(m):
                p, q = start + k, start + (k + 1) % m
                p1, q1, p2, q2 = vid(j, p), vid(j, q), vid(j + 1, p), vid(j + 1, q)
                # OpenSCAD's triangles, reversed to manifold's outward-CCW winding
                if split_first == (not positive):
                    quad = [(q1, q2, p1), (p2, p1, q2)]
                else:
                    quad = [(q1, p2, p1), (q1, q2, p2)]
                tris.extend(t for t in quad if len(set(t)) == 3)
        start += m
    caps = np.asarray(mf.triangulate(outlines), dtype=np.int64).reshape(-1, 3)
    tris_arr = np.array(tris, dtype=np.int64).reshape(-1, 3)
    parts = [tris_arr, caps[:, ::-1]]
    if not apex:
        parts.append(caps + slices * n)
    return verts, np.vstack(parts)


def rotate_extrude_fragments(node: csg.RotateExtrude, profile: np.ndarray) -> int:
    """OpenSCAD 2021.01's fragment count of ``node`` revolving a shape with vertices
    ``profile``: ``max(floor(fragments_from_r(max_x - min_x) * |angle| / 360), 1)``."""
    width = max(0.0, float(profile[:, 0].max())) - min(0.0, float(profile[:, 0].min()))
    turn = min(abs(node.angle), 360.0)
    return max(int(fragments_from_r(width, node.fn, node.fs, node.fa) * turn / 360.0), 1)


def rotate_extrude_mesh(
    node: csg.RotateExtrude, outlines: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of OpenSCAD 2021.01's rotate_extrude of ``outlines``.

    Fragments: ``max(floor(fragments_from_r(max_x - min_x) * |angle| / 360), 1)``. A full
    turn puts ring j at polar angle 180 - 360·j/n (OpenSCAD starts on -X "for legacy
    support"); a partial one at angle·j/n starting on +X, with end caps.
    """
    profile = np.vstack(outlines)
    min_x, max_x = min(0.0, profile[:, 0].min()), max(0.0, profile[:, 0].max())
    if max_x - min_x > max_x and max_x - min_x > abs(min_x):
        raise ScadError(
            "rotate_extrude: all points must have the same X coordinate sign", *_where(node)
        )
    full = abs(node.angle) >= 360.0  # OpenSCAD treats angles beyond a turn as 360
    frags = rotate_extrude_fragments(node, profile)
    if full:
        thetas = 180.0 - 360.0 * np.arange(frags) / frags
        rings = frags
    else:
        thetas = node.angle * np.arange(frags + 1) / frags
        rings = frags + 1
    c, s = _cos_sin_deg(thetas)
    n = len(profile)
    on_axis = profile[:, 0] == 0.0
    ring_verts = np.stack(
        [
            np.column_stack([profile[:, 0] * c[j], profile[:, 0] * s[j], profile[:, 1]])
            for j in range(rings)
        ]
    )
    index = np.arange(rings * n).reshape(rings, n)
    index[:, on_axis] = index[0, on_axis]
    verts = ring_verts.reshape(-1, 3)
    tris: list[tuple[int, int, int]] = []
    start = 0
    for outline in outlines:
        m = len(outline)
        for j in range(frags):
            lo, hi = index[j], index[(j + 1) % rings]
            for k in range(m):
                a, b = start + k, start + (k + 1) % m
                tris.append((lo[a], hi[b], lo[b]))
                tris.append((lo[a], hi[a], hi[b]))
        start += m
    tris_arr = np.array([t for t in tris if len(set(t)) == 3], dtype=np.int64).reshape(-1, 3)
    parts = [tris_arr]
    if not full:
        caps = np.asarray(mf.triangulate(outlines), dtype=np.int64).reshape(-1, 3)
        parts += [index[0][caps], index[-1][caps][:, ::-1]]
    tri = np.vstack(parts)
    used = np.unique(tri)
    remap = np.full(len(verts), -1)
    remap[used] = np.arange(len(used))
    return verts[used], remap[tri]


# ---- helpers -------------------------------------------------------------------------


def _where(node: csg.Node | None) -> tuple[str | None, int | None, int | None]:
    src = getattr(node, "src", None)
    return (src.file, src.line, src.column) if src is not None else (None, None, None)


def check_coordinates(values: np.ndarray, node: csg.Node | None) -> np.ndarray:
    """``values`` (coordinates, sizes or a matrix), or a ScadError at ``node`` when one is
    not finite or lies beyond ±MAX_COORDINATE (what manifold3d and Clipper2 handle)."""
    if values.size and not np.abs(values).max() <= MAX_COORDINATE:  # nan fails too
        bad = float(values[~(np.abs(values) <= MAX_COORDINATE)].flat[0])
        if not math.isfinite(bad):
            what = f"a non-finite coordinate ({number_text(bad)})"
        else:
            what = (
                f"a coordinate of {number_text(bad)} mm, beyond the {COORDINATE_RANGE} "
                "the geometry kernels handle"
            )
        raise ScadError(what, *_where(node))
    return values


def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _signed_volume(verts: np.ndarray, tris: np.ndarray) -> float:
    a, b, c = (verts[tris[:, i].astype(np.int64)] for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0


def _cap(tris: list[tuple[int, int, int]], ring: np.ndarray, flip: bool) -> None:
    """Fan-triangulate a convex ring (no-op for an apex)."""
    if len(set(ring.tolist())) < 3:
        return
    for i in range(1, len(ring) - 1):
        t = (int(ring[0]), int(ring[i]), int(ring[i + 1]))
        tris.append(t[::-1] if flip else t)


def _triangulate_face(pts: np.ndarray, face: list[int]) -> list[tuple[int, int, int]]:
    """Triangles (CCW about the face's Newell normal) of a planar polygon face."""
    if len(face) < 3:
        return []
    if len(face) == 3:
        return [tuple(face)]
    poly = pts[face]
    normal = np.cross(poly - poly.mean(axis=0), np.roll(poly, -1, axis=0) - poly.mean(axis=0))
    normal = normal.sum(axis=0)
    axis = int(np.argmax(np.abs(normal)))
    keep = [i for i in range(3) if i != axis]
    flat = poly[:, keep]
    if normal[axis] < 0:
        flat = flat[:, ::-1]
    local = np.asarray(mf.triangulate([flat]), dtype=np.int64).reshape(-1, 3)
    return [tuple(face[i] for i in t) for t in local]


def _cross_section(contours: list[np.ndarray]) -> mf.CrossSection | None:
    """CrossSection of ``contours`` filled with the even-odd rule (either winding)."""
    if not contours:
        return None
    section = mf.CrossSection(
        [np.ascontiguousarray(c, dtype=np.float64) for c in contours], mf.FillRule.EvenOdd
    )
    return _nonempty(section)


def _outlines(section: mf.CrossSection) -> list[np.ndarray]:
    return [np.asarray(p, dtype=np.float64) for p in section.to_polygons() if len(p) >= 3]


def _nonempty(shape: Shape) -> Shape:
    return None if shape is None or shape.is_empty() else shape


def _boolean(shapes: list[Shape], op: mf.OpType) -> Shape:
    """Boolean of several shapes; 2D ones on OpenSCAD's Clipper grid like ClipperUtils::apply."""
    if len(shapes) == 1:
        return shapes[0]
    if isinstance(shapes[0], mf.CrossSection):
        result = mf.CrossSection.batch_boolean([_snapped(s) for s in shapes], op)
        return _nonempty(_snapped(result, truncate=False))
    return _nonempty(mf.Manifold.batch_boolean(shapes, op))


def snap_2d(points: np.ndarray, truncate: bool = True) -> np.ndarray:
    """Points on OpenSCAD 2021.01's 2^-16 Clipper grid.

    OpenSCAD converts coordinates to Clipper integers by C++ truncation (toward zero);
    intersection points Clipper computes are rounded.
    """
    scaled = np.asarray(points, dtype=np.float64) * CLIPPER_SCALE
    return (np.trunc(scaled) if truncate else np.round(scaled)) / CLIPPER_SCALE


def _snapped(section: mf.CrossSection, truncate: bool = True) -> mf.CrossSection:
    polys = [snap_2d(p, truncate) for p in section.to_polygons()]
    if not polys:
        return section
    return mf.CrossSection([np.ascontiguousarray(p) for p in polys], mf.FillRule.Positive)


def _check_dims(shapes: Sequence[Shape], node: csg.Node | None) -> None:
    kinds = {type(s) for s in shapes if s is not None}
    if len(kinds) > 1:
        raise ScadError("mixing 2D and 3D objects is not supported", *_where(node))


# ---- results -------------------------------------------------------------------------


@dataclass(frozen=True)
class MeshArrays:
    """A triangle mesh in STL order with per-triangle colours.

    ``vertices`` (V, 3) float64, ``triangles`` (T, 3) int64, ``palette`` (K, 4) RGBA floats,
    ``face_palette`` (T,) index into the palette.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    palette: np.ndarray
    face_palette: np.ndarray

    @property
    def face_colors(self) -> np.ndarray:
        """(T, 4) uint8 RGBA per triangle."""
        return rgba_to_uint8(self.palette)[self.face_palette].reshape(-1, 4)


def mesh_arrays(
    solid: mf.Manifold, colors: ColorTable, default: csg.RGBA = DEFAULT_RGBA
) -> MeshArrays:
    """Vertices, triangles and per-triangle colours of ``solid`` (manifold's triangle order)."""
    mesh = solid.to_mesh64()
    verts = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    tris = np.asarray(mesh.tri_verts, dtype=np.int64).reshape(-1, 3)
    palette: list[csg.RGBA] = []
    face = np.zeros(len(tris), dtype=np.int64)
    run_index = list(mesh.run_index)
    for k, oid in enumerate(mesh.run_original_id):
        rgba = tuple(colors.lookup(oid, default))
        if rgba not in palette:
            palette.append(rgba)
        face[run_index[k] // 3 : run_index[k + 1] // 3] = palette.index(rgba)
    pal = np.array(palette or [default], dtype=np.float64).reshape(-1, 4)
    return MeshArrays(verts, tris, pal, face)


def rgba_to_uint8(rgba: Sequence[float] | np.ndarray) -> np.ndarray:
    """RGBA floats 0..1 -> uint8 0..255 (any leading shape)."""
    return np.clip(np.round(np.asarray(rgba, dtype=np.float64) * 255.0), 0, 255).astype(np.uint8)


def build(
    nodes: Sequence[csg.Node] | csg.Node, color: csg.RGBA | None = None
) -> tuple[Shape, ColorTable]:
    """Build a node or the union of several; returns the shape and its colour table."""
    builder = MeshBuilder()
    if isinstance(nodes, csg.Node):
        nodes = [nodes]
    return builder.build_solid(list(nodes), color), builder.colors
