"""CSG tree -> manifold3d solids, reproducing OpenSCAD 2021.01's tessellation exactly.

Every primitive is built here as an explicit indexed mesh with OpenSCAD's vertex
placement (``tessellation``: vertex 0 at angle 0, its sphere rings), every extrusion by
``extrude`` (its slice count from ``fragments``, its quad diagonals, its rotate_extrude
rings); only the booleans, hulls and 2D polygon clipping are left to manifold3d /
Clipper2. Nothing here knows the OpenSCAD language.

Colour: every leaf solid gets its own manifold "original ID" (reserved and passed in the
MeshGL run table), recorded with the RGBA in force at its statement in the builder's
``mesh_arrays.ColorTable``, from which ``mesh_arrays.mesh_arrays`` colours any result.

Limits (``geometry.openscad.limits``): no vertex that is not finite or lies beyond
``MAX_COORDINATE`` reaches manifold3d or Clipper2 (they crash or silently lose geometry
there), checked on every leaf mesh, 2D outline and transform result; fragment and slice
counts stay within ``fragments``; the triangles of a body's leaves (counted before they
are made) and of each boolean or hull result stay within ``body_triangles``, all leaves
of a build within ``triangles``; the build checks the time limit as it goes.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence

import manifold3d as mf
import numpy as np

from geometry.errors import ScadError
from geometry.openscad import csg
from geometry.openscad.extrude import (
    linear_extrude_mesh,
    rotate_extrude_fragments,
    rotate_extrude_mesh,
)
from geometry.openscad.fragments import extrude_slices
from geometry.openscad.limits import Budget, count_text, run_deep
from geometry.openscad.mesh_arrays import ColorTable
from geometry.openscad.tessellation import (
    check_coordinates,
    circle_points,
    cos_sin_degrees,
    snap_2d,
)

Shape = mf.Manifold | mf.CrossSection | None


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
            raise ScadError("CSG tree nested too deeply to build", *csg.where(node)) from None

    def _build(self, node: csg.Node, color: csg.RGBA | None) -> Shape:
        method = getattr(self, f"_build_{type(node).__name__}", None)
        if method is None:
            raise ScadError(f"unsupported CSG node {type(node).__name__}", *csg.where(node))
        if self.budget.due():
            self.budget.check_time("building meshes", csg.where(node))
        return method(node, color)

    # -- limits --

    def reserve(self, count: int, node: csg.Node | None) -> None:
        """Count ``count`` triangles of a leaf about to be made, against the limits."""
        self.triangles += count
        if self.triangles > self.limits.body_triangles:
            what = f"the body's primitives have {self.triangles:,} triangles or more"
            raise self.budget.error(what, "body_triangles", csg.where(node))
        self.budget.add_triangles(count, csg.where(node))

    def _result(self, shape: Shape, node: csg.Node | None) -> Shape:
        """``shape`` (a boolean or hull result), checked against the body's triangle limit."""
        if isinstance(shape, mf.Manifold) and shape.num_tri() > self.limits.body_triangles:
            what = f"a boolean result has {shape.num_tri():,} triangles"
            raise self.budget.error(what, "body_triangles", csg.where(node))
        return shape

    def _fragment_count(self, count: int, what: str, node: csg.Node) -> int:
        if count > self.limits.fragments:
            name = re.sub(r"(?<!^)([A-Z])", r"_\1", type(node).__name__).lower()
            what = f"{name}(): {count_text(count)} {what}"
            raise self.budget.error(what, "fragments", csg.where(node))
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
                f"could not build a manifold solid ({solid.status().name})", *csg.where(node)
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
        c, s = cos_sin_degrees(phi)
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
                raise ScadError("polyhedron face index out of range", *csg.where(node))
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
                raise ScadError("polygon path index out of range", *csg.where(node))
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
        raise ScadError(f"unknown boolean operation {node.op!r}", *csg.where(node))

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
            raise ScadError("projection() needs 3D children", *csg.where(node))
        return _nonempty(solid.slice(0.0) if node.cut else solid.project())

    # -- extrusions --

    def _flat(
        self, node: csg.Node, children: Sequence[csg.Node], what: str
    ) -> mf.CrossSection | None:
        shape = self._union(self._children(children, None), node)
        if shape is not None and not isinstance(shape, mf.CrossSection):
            raise ScadError(f"{what}() needs 2D children", *csg.where(node))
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


# ---- helpers -------------------------------------------------------------------------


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


def _snapped(section: mf.CrossSection, truncate: bool = True) -> mf.CrossSection:
    polys = [snap_2d(p, truncate) for p in section.to_polygons()]
    if not polys:
        return section
    return mf.CrossSection([np.ascontiguousarray(p) for p in polys], mf.FillRule.Positive)


def _check_dims(shapes: Sequence[Shape], node: csg.Node | None) -> None:
    kinds = {type(s) for s in shapes if s is not None}
    if len(kinds) > 1:
        raise ScadError("mixing 2D and 3D objects is not supported", *csg.where(node))


def build(
    nodes: Sequence[csg.Node] | csg.Node, color: csg.RGBA | None = None
) -> tuple[Shape, ColorTable]:
    """Build a node or the union of several; returns the shape and its colour table."""
    builder = MeshBuilder()
    if isinstance(nodes, csg.Node):
        nodes = [nodes]
    return builder.build_solid(list(nodes), color), builder.colors
