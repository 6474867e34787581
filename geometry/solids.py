"""A manifold3d solid's pieces: the disjoint solids it is made of.

A body may be several disjoint solids that move together (a ``for`` loop placing three
lugs, a bracket of two plates): OpenSCAD exports them as one mesh, and the planner moves
them as one rigid body. manifold3d's ``decompose`` splits a solid into its connected
surfaces, so a hollow solid comes back as its outer shell plus each cavity (a surface of
negative volume). A *piece* here is a solid: a shell with the cavities directly inside
it. Pieces are numbered 1..n in the order of their bounding-box centres (x, then y,
then z), so a piece's number does not depend on how its mesh was stored.

Shared by the scene builder (``geometry.openscad.scene`` counts and checks a body's
pieces) and the collision world (``geometry.collision.pieces`` measures their overlaps);
manifold3d and numpy only.
"""

from __future__ import annotations

from collections.abc import Sequence

import manifold3d as mf
import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def _arrays(solid: mf.Manifold) -> tuple[Array, NDArray[np.int64]]:
    mesh = solid.to_mesh64()
    verts = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    return verts, np.asarray(mesh.tri_verts, dtype=np.int64).reshape(-1, 3)


def winding_number(point: Array, triangles: Array) -> float:
    """Generalised winding number of a closed triangle surface ``triangles`` (n, 3, 3)
    around ``point`` (3,): +1 inside an outward-wound closed surface, 0 outside, -1
    inside an inward-wound one (a cavity). The point must not lie on the surface."""
    a, b, c = (triangles[:, k] - point for k in range(3))
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = (
        la * lb * lc
        + np.einsum("ij,ij->i", a, b) * lc
        + np.einsum("ij,ij->i", b, c) * la
        + np.einsum("ij,ij->i", c, a) * lb
    )
    return float(np.arctan2(det, den).sum() / (2.0 * np.pi))


def _compose(parts: Sequence[mf.Manifold]) -> mf.Manifold:
    """One manifold holding ``parts`` (disjoint surfaces) as they are: no boolean."""
    if len(parts) == 1:
        return parts[0]
    verts, tris, offset = [], [], 0
    for p in parts:
        v, t = _arrays(p)
        verts.append(v)
        tris.append(t + offset)
        offset += len(v)
    mesh = mf.Mesh64(
        vert_properties=np.ascontiguousarray(np.vstack(verts)),
        tri_verts=np.ascontiguousarray(np.vstack(tris), dtype=np.uint64),
    )
    return mf.Manifold(mesh)


def box_centre(solid: mf.Manifold) -> Array:
    """The centre of ``solid``'s bounding box (3,)."""
    box = np.asarray(solid.bounding_box(), dtype=np.float64)
    return (box[:3] + box[3:]) / 2.0


def solid_pieces(solid: mf.Manifold) -> list[mf.Manifold]:
    """The disjoint solids of ``solid``, each an outer shell with its cavities, in the
    order of their bounding-box centres (x, y, z). A shell inside another's cavity is a
    piece of its own. ``[]`` for an empty solid."""
    comps = [c for c in solid.decompose() if not c.is_empty()]
    volumes = [float(c.volume()) for c in comps]
    shells = [i for i, v in enumerate(volumes) if v >= 0.0]
    members: dict[int, list[int]] = {i: [i] for i in shells}
    for i, v in enumerate(volumes):
        if v >= 0.0:
            continue
        point = _arrays(comps[i])[0][0]
        # the shells enclosing this cavity; the smallest one owns it
        around = [s for s in shells if winding_number(point, _triangles(comps[s])) > 0.5]
        if around:
            members[min(around, key=lambda s: volumes[s])].append(i)
        else:  # a cavity outside every shell (an inside-out mesh): keep it visible
            members[i] = [i]
    pieces = [_compose([comps[k] for k in group]) for group in members.values()]
    return sorted(pieces, key=lambda p: (*np.round(box_centre(p), 9), -p.volume()))


def _triangles(solid: mf.Manifold) -> Array:
    verts, tris = _arrays(solid)
    return verts[tris]
