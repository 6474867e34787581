"""The meshes of OpenSCAD 2021.01's extrusions: ``linear_extrude`` (twist, scale, its
slices and quad diagonals) and ``rotate_extrude`` (its rings, full and partial turns),
as vertex and triangle arrays for the mesh builder."""

from __future__ import annotations

import math

import manifold3d as mf
import numpy as np

from geometry.errors import ScadError
from geometry.openscad import csg
from geometry.openscad.fragments import extrude_slices, fragments_from_r
from geometry.openscad.tessellation import cos_sin_degrees, signed_area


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
        c, s = cos_sin_degrees(np.array([-rot]))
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
        positive = signed_area(outline) > 0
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
            "rotate_extrude: all points must have the same X coordinate sign", *csg.where(node)
        )
    full = abs(node.angle) >= 360.0  # OpenSCAD treats angles beyond a turn as 360
    frags = rotate_extrude_fragments(node, profile)
    if full:
        thetas = 180.0 - 360.0 * np.arange(frags) / frags
        rings = frags
    else:
        thetas = node.angle * np.arange(frags + 1) / frags
        rings = frags + 1
    c, s = cos_sin_degrees(thetas)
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
