"""A body's pieces: the disjoint solids it is made of, and which of them overlap an obstacle.

A body may be several disjoint solids that move together (a ``for`` loop placing three
lugs, a bracket of two plates): OpenSCAD exports them as one mesh, and the planner moves
them as one rigid body. manifold3d's ``decompose`` splits a solid into its connected
surfaces, so a hollow solid comes back as its outer shell plus each cavity (a surface of
negative volume). A *piece* here is a solid: a shell with the cavities directly inside
it. Pieces are numbered 1..n in the order of their bounding-box centres (x, then y,
then z), so a piece's number does not depend on how its mesh was stored.

Surface-mesh collision checks see nothing when a piece lies wholly inside an obstacle
(or an obstacle's piece wholly inside the body): no surfaces cross. ``piece_overlaps``
measures the exact intersection volume of every (body piece, obstacle piece) pair, so
such a case is found and named piece by piece; a sum over the whole body could not say
which piece it is.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import manifold3d as mf
import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: a piece counts as wholly inside when the overlap is this close to its whole volume
WHOLLY_REL = 1e-6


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


def _centre(solid: mf.Manifold) -> Array:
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
    return sorted(pieces, key=lambda p: (*np.round(_centre(p), 9), -p.volume()))


def _triangles(solid: mf.Manifold) -> Array:
    verts, tris = _arrays(solid)
    return verts[tris]


@dataclass(frozen=True)
class PieceOverlap:
    """A body piece and an obstacle piece sharing volume at a pose.

    ``kind``: ``"inside"`` (the body piece lies wholly inside the obstacle), ``"around"``
    (the obstacle piece lies wholly inside the body), else ``"penetrates"``. Pieces are
    numbered from 1 out of ``*_pieces``; ``body_centre`` is the body piece's bounding-box
    centre in the body's local frame (mm), ``volume_mm3`` the exact shared volume.
    """

    obstacle: str
    kind: str
    volume_mm3: float
    body_piece: int
    body_pieces: int
    body_centre: Array
    obstacle_piece: int
    obstacle_pieces: int

    def describe(self) -> str:
        """One clause for an error message, e.g. "piece 2 of 3 of the body (centre
        [5, 0, 3] mm, local) lies wholly inside case"."""
        body = "the body"
        if self.body_pieces > 1:
            c = ", ".join(f"{x:.6g}" for x in self.body_centre)
            body = f"piece {self.body_piece} of {self.body_pieces} of the body"
            body += f" (centre [{c}] mm, local)"
        obstacle = self.obstacle
        if self.obstacle_pieces > 1:
            obstacle = f"piece {self.obstacle_piece} of {self.obstacle_pieces} of {self.obstacle}"
        if self.kind == "inside":
            return f"{body} lies wholly inside {obstacle}"
        if self.kind == "around":
            return f"{obstacle} lies wholly inside {body}"
        return f"{body} penetrates {obstacle} (intersection volume {self.volume_mm3:.6g} mm^3)"


def piece_overlaps(
    body: Sequence[mf.Manifold],
    transform: Array,
    obstacles: dict[str, Sequence[mf.Manifold]],
    tol_mm3: float,
) -> list[PieceOverlap]:
    """Every (body piece, obstacle piece) pair whose exact intersection volume exceeds
    ``tol_mm3``, the body's local pieces placed by ``transform`` (3x4 [R | t]) and the
    obstacles' pieces given in the world frame. Pairs whose boxes are apart are skipped."""
    placed = [p.transform(transform) for p in body]
    boxes = [np.asarray(p.bounding_box(), dtype=np.float64) for p in placed]
    found: list[PieceOverlap] = []
    for name, pieces in obstacles.items():
        for j, obs in enumerate(pieces):
            ob = np.asarray(obs.bounding_box(), dtype=np.float64)
            for i, piece in enumerate(placed):
                if np.any(boxes[i][:3] > ob[3:]) or np.any(ob[:3] > boxes[i][3:]):
                    continue
                vol = float((piece ^ obs).volume())
                if vol <= tol_mm3:
                    continue
                kind = "penetrates"
                if vol >= piece.volume() * (1.0 - WHOLLY_REL) - tol_mm3:
                    kind = "inside"
                elif vol >= obs.volume() * (1.0 - WHOLLY_REL) - tol_mm3:
                    kind = "around"
                found.append(
                    PieceOverlap(
                        name, kind, vol, i + 1, len(body), _centre(body[i]), j + 1, len(pieces)
                    )
                )
    return found
