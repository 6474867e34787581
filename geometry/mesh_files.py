"""Mesh files (STL, OBJ, PLY, OFF, 3MF, DAE) loaded the way OMPL.app loads them.

OMPL.app reads meshes with assimp (flags GenNormals | Triangulate | JoinIdenticalVertices
| SortByPType | OptimizeGraph) and uses two things from the scene:

* the triangles, every node's meshes placed by the node transforms accumulated from the
  root (for COLLADA the root also holds assimp's unit scale and its conversion of the
  file's up axis to +Y: ``Z_UP`` maps (x, y, z) to (x, z, -y), ``X_UP`` to (-y, x, z));
* the robot centre (``RigidBodyGeometry::getRobotCenter``), the mean of every vertex of
  every mesh of any primitive type: COLLADA ``<lines>`` count too, and a vertex is one
  that survives assimp's JoinIdenticalVertices (same position, normals and texture
  coordinates within 1e-5; normals are the file's, or face normals when it has none).

``load_mesh_file`` returns both: a trimesh of all triangles (positions merged exactly,
every triangle kept) and the vertex mean with its count. trimesh's own COLLADA loader
ignores the up axis, the unit and ``<lines>``, so COLLADA is read here with pycollada.
Meshes are open triangle soups in general: no watertightness is assumed or enforced.

Limits (explicit, so no file can exhaust memory or carry a coordinate the collision
libraries cannot take): a file of at most ``MAX_MESH_BYTES`` (checked before parsing),
at most ``MAX_MESH_TRIANGLES`` triangles, and every vertex finite and within
``MAX_COORDINATE_MM`` of the origin on each axis (``geometry.schema``'s bound on every
coordinate, here in the file's units after COLLADA's unit and up axis); each refused
with an ``InputError`` naming the file.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from geometry.errors import InputError
from geometry.schema import MAX_COORDINATE_MM

Array = NDArray[np.float64]

#: the largest mesh file read (bytes): 256 MiB, a binary STL of 5 million triangles; the
#: parsers hold several times a file's size while they read it
MAX_MESH_BYTES = 256 << 20
#: the most triangles one mesh file may hold (the SM-465's heaviest body has 6,000; a
#: collision model takes about 1 KiB per triangle)
MAX_MESH_TRIANGLES = 2_000_000

MESH_SUFFIXES = (".stl", ".obj", ".ply", ".off", ".3mf", ".dae")
#: assimp's JoinIdenticalVertices tolerance on normals and texture coordinates
JOIN_EPSILON = 1e-5
#: assimp's COLLADA up-axis conversions to +Y up (applied to column vectors)
UP_AXIS_TO_Y = {
    "Y_UP": np.eye(3),
    "Z_UP": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
    "X_UP": np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
}


@dataclass(frozen=True)
class MeshFile:
    """A loaded mesh file: triangles and OMPL.app's vertex statistics (file units).

    ``mesh``: every triangle in the file's world frame (assimp's, so +Y up for COLLADA),
    vertices merged by exact position. ``vertex_mean``: mean of the vertices assimp keeps
    (OMPL.app's robot centre); ``vertex_count`` of them; ``mesh_count``: assimp meshes
    (one per primitive element and placement).
    """

    path: Path
    mesh: trimesh.Trimesh
    vertex_mean: Array
    vertex_count: int
    mesh_count: int

    @property
    def is_watertight(self) -> bool:
        """True when the triangles close a volume (OMPL.app's meshes usually do not)."""
        return bool(self.mesh.is_watertight)


@dataclass(frozen=True)
class _Part:
    """One assimp mesh: corner positions (placed), corner attributes, triangle count."""

    corners: Array  # (K, 3) placed positions of every face corner
    attributes: Array  # (K, A) normals / texture coordinates per corner (A may be 0)
    triangles: Array  # (T, 3, 3) placed triangles


def load_mesh_file(path: str | os.PathLike[str]) -> MeshFile:
    """Load a mesh file by its suffix (see MESH_SUFFIXES) with OMPL.app's conventions.

    Raises InputError naming the file for a missing file, an unknown suffix, a file the
    loader cannot parse, or a file without any triangle.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise InputError(
            f"{p}: unknown mesh format {p.suffix or '(none)'!r}; expected one of "
            f"{', '.join(MESH_SUFFIXES)}"
        )
    if not p.is_file():
        raise InputError(f"{p}: mesh file not found")
    size = p.stat().st_size
    if size > MAX_MESH_BYTES:
        raise InputError(
            f"{p}: {size:,} bytes, more than a mesh file may have ({MAX_MESH_BYTES:,}, "
            f"geometry.mesh_files.MAX_MESH_BYTES)"
        )
    try:
        # a vertex of inf or 1e300 makes the normals overflow: refused below, silently
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            parts = _dae_parts(p) if suffix == ".dae" else _trimesh_parts(p)
    except InputError:
        raise
    except Exception as exc:  # parsers raise many types; one located message for all
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{p}: cannot read mesh ({first})") from exc
    return _assemble(p, parts)


def _assemble(path: Path, parts: list[_Part]) -> MeshFile:
    """Join the parts into one MeshFile (triangles merged, assimp's vertex statistics)."""
    count = sum(len(part.triangles) for part in parts)
    if count == 0:
        raise InputError(f"{path}: the file has no triangle")
    if count > MAX_MESH_TRIANGLES:
        raise InputError(
            f"{path}: {count:,} triangles, more than a mesh file may have "
            f"({MAX_MESH_TRIANGLES:,}, geometry.mesh_files.MAX_MESH_TRIANGLES)"
        )
    for part in parts:
        _check_vertices(path, part.corners)
    tris = [t for part in parts for t in part.triangles]
    kept = [_joined_positions(part.corners, part.attributes) for part in parts]
    kept = [k for k in kept if len(k)]
    allkept = np.vstack(kept)
    corners = np.asarray(tris, dtype=np.float64).reshape(-1, 3)
    unique, inverse = np.unique(corners, axis=0, return_inverse=True)
    mesh = trimesh.Trimesh(unique, inverse.reshape(-1, 3), process=False)
    return MeshFile(
        path=path,
        mesh=mesh,
        vertex_mean=allkept.mean(axis=0),
        vertex_count=int(len(allkept)),
        mesh_count=len(parts),
    )


def _check_vertices(path: Path, corners: Array) -> None:
    """InputError naming ``path`` and the first vertex that is not finite or lies beyond
    ``MAX_COORDINATE_MM`` on an axis."""
    c = np.asarray(corners, dtype=np.float64).reshape(-1, 3)
    bad = ~np.isfinite(c).all(axis=1)
    if bad.any():
        v = c[int(np.flatnonzero(bad)[0])]
        raise InputError(f"{path}: a vertex is not finite: {_vec(v)}")
    far = np.abs(c).max(axis=1) > MAX_COORDINATE_MM
    if far.any():
        v = c[int(np.flatnonzero(far)[0])]
        raise InputError(
            f"{path}: vertex {_vec(v)} lies beyond ±{MAX_COORDINATE_MM:g} on an axis "
            f"(file units; the bound on every coordinate, geometry.schema.MAX_COORDINATE_MM)"
        )


def _vec(v: Array) -> str:
    return "[" + ", ".join(f"{float(x):g}" for x in v) + "]"


def _joined_positions(corners: Array, attributes: Array) -> Array:
    """Positions of the corners that JoinIdenticalVertices keeps, in first-seen order.

    A corner joins an earlier kept one with the identical (float32) position whose
    attributes differ by at most JOIN_EPSILON (squared distance, float32 as assimp).

    Array-wise for the usual case: a corner whose attributes repeat an earlier one of its
    position exactly is never kept (it joins that one, or what that one joined); one with
    a non-finite attribute is always kept and joins nothing (its distances are NaN or
    inf); the others are kept unless some other corner of the position lies within the
    tolerance (a KD-tree pre-filter, a little wider than the tolerance), and only such
    positions go through assimp's one-by-one rule (``_join_in_order``). A flat-shaded
    STL of 327,680 triangles took 35 s one corner at a time.
    """
    pos32 = np.ascontiguousarray(corners, dtype=np.float32)
    attr32 = np.ascontiguousarray(attributes, dtype=np.float32).reshape(len(pos32), -1)
    keep = np.zeros(len(pos32), dtype=bool)
    if len(pos32) == 0:
        return np.asarray(corners, dtype=np.float64)[keep]
    group, _ = _row_runs(pos32)
    finite = np.isfinite(attr32).all(axis=1)
    keep[~finite] = True
    rows = np.flatnonzero(finite)
    # first corner of each exactly repeated (position, attribute bits) among finite rows
    _, first = _row_runs(np.column_stack([group[rows], attr32[rows].view(np.int32)]))
    candidates = rows[first]
    keep[candidates] = True
    # positions where two distinct candidates may lie within the tolerance
    eps = float(np.float32(JOIN_EPSILON))
    attr = attr32[candidates].astype(np.float64)
    span = float(np.ptp(attr)) if attr.size else 0.0  # at least every column's range
    spread = 4.0 * eps + 2.0 * span + 1.0  # group coordinate: other positions never pair
    points = np.column_stack([attr, group[candidates] * spread])
    pairs = cKDTree(points).query_pairs(eps * (1.0 + 1e-3), output_type="ndarray")
    if len(pairs):
        order = np.argsort(group, kind="stable")  # each position's corners in file order
        bounds = np.searchsorted(group[order], np.arange(int(group.max()) + 2))
        for g in np.unique(group[candidates[pairs[:, 0]]]):
            members = order[bounds[g] : bounds[g + 1]]
            keep[members] = _join_in_order(attr32[members])
    return np.asarray(corners, dtype=np.float64)[keep]


def _row_runs(rows: NDArray[Any]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """A label per row of ``rows`` (equal rows, compared as numbers, share one; -0.0 is
    0.0) and the index of each label's first row: ``np.unique(axis=0)``'s grouping by a
    stable lexicographic sort, without its slow sort of whole rows (1.4 s for a million
    float32 triples)."""
    if len(rows) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    order = np.lexsort(rows.T[::-1])
    ordered = rows[order]
    starts = np.concatenate([[True], (ordered[1:] != ordered[:-1]).any(axis=1)])
    labels = np.empty(len(rows), dtype=np.int64)
    labels[order] = np.cumsum(starts) - 1
    return labels, order[starts]


def _join_in_order(attr32: NDArray[np.float32]) -> NDArray[np.bool_]:
    """assimp's rule for the corners of one position, one at a time: a corner is kept
    unless its attributes lie within JOIN_EPSILON of a kept earlier one (float32)."""
    eps2 = np.float32(JOIN_EPSILON) * np.float32(JOIN_EPSILON)
    kept: list[NDArray[np.float32]] = []
    keep = np.zeros(len(attr32), dtype=bool)
    for i, a in enumerate(attr32):
        if any(float(np.sum((a - b) * (a - b), dtype=np.float32)) <= eps2 for b in kept):
            continue
        kept.append(a)
        keep[i] = True
    return keep


def face_normals(triangles: Array) -> Array:
    """Unit normals (v1 - v0) x (v2 - v0) of (T, 3, 3) triangles; 0 for degenerate ones."""
    t = np.asarray(triangles, dtype=np.float64)
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


# ---------------------------------------------------------------------------------------
# COLLADA through pycollada, placed and oriented as assimp does


def _dae_parts(path: Path) -> list[_Part]:
    import collada

    doc = collada.Collada(str(path))
    if doc.scene is None:
        raise InputError(f"{path}: the COLLADA file has no scene")
    up = (doc.assetInfo.upaxis or "Y_UP").upper()
    if up not in UP_AXIS_TO_Y:
        raise InputError(f"{path}: unknown COLLADA up_axis {up!r}")
    unit = float(doc.assetInfo.unitmeter or 1.0)
    root = np.eye(4)
    root[:3, :3] = unit * UP_AXIS_TO_Y[up]
    parts: list[_Part] = []
    for node in doc.scene.nodes:
        _walk_dae(node, root, parts, path)
    return parts


def _walk_dae(node: object, matrix: Array, parts: list[_Part], path: Path) -> None:
    """Collect the primitives under ``node`` placed by the accumulated ``matrix``."""
    from collada import scene

    if isinstance(node, scene.GeometryNode):
        for prim in node.geometry.primitives:
            parts.append(_dae_primitive(prim, matrix, path))
    elif isinstance(node, scene.NodeNode):
        _walk_dae(node.node, matrix, parts, path)
    elif isinstance(node, scene.Node):
        placed = matrix @ np.asarray(node.matrix, dtype=np.float64)
        for child in node.children:
            _walk_dae(child, placed, parts, path)


def _dae_primitive(prim: object, matrix: Array, path: Path) -> _Part:
    """One COLLADA primitive element as an assimp mesh (triangulated, placed)."""
    from collada import lineset, polylist, triangleset

    if isinstance(prim, polylist.Polylist):  # also <polygons>: fan-triangulated
        prim = prim.triangleset()
    if isinstance(prim, triangleset.TriangleSet):
        width = 3
    elif isinstance(prim, lineset.LineSet):
        width = 2
    else:
        raise InputError(f"{path}: unsupported COLLADA primitive {type(prim).__name__}")
    index = np.asarray(prim.vertex_index, dtype=np.int64).reshape(-1, width)
    local = np.asarray(prim.vertex, dtype=np.float64)[index]  # (F, width, 3)
    placed = local @ matrix[:3, :3].T + matrix[:3, 3]
    attrs = []
    if prim.normal is not None and prim.normal_index is not None:
        nidx = np.asarray(prim.normal_index, dtype=np.int64).reshape(-1, width)
        attrs.append(np.asarray(prim.normal, dtype=np.float64)[nidx])
    elif width == 3:  # GenNormals: face normals of the mesh as stored (before placing)
        attrs.append(np.repeat(face_normals(local)[:, None, :], 3, axis=1))
    for coords, cidx in zip(prim.texcoordset, prim.texcoord_indexset, strict=False):
        uv = np.asarray(coords, dtype=np.float64)[np.asarray(cidx, dtype=np.int64)]
        attrs.append(uv.reshape(len(index), width, -1))
    attributes = (
        np.concatenate(attrs, axis=2).reshape(len(index) * width, -1)
        if attrs
        else np.zeros((len(index) * width, 0))
    )
    triangles = placed if width == 3 else np.zeros((0, 3, 3))
    return _Part(placed.reshape(-1, 3), attributes, triangles)


# ---------------------------------------------------------------------------------------
# the other formats through trimesh (no scene graph, one assimp mesh per geometry)


def _trimesh_parts(path: Path) -> list[_Part]:
    loaded = trimesh.load(str(path), process=False, force=None)
    if isinstance(loaded, trimesh.Scene):
        meshes = [
            g.copy().apply_transform(loaded.graph.get(name)[0])
            for name in loaded.graph.nodes_geometry
            for g in [loaded.geometry[loaded.graph.get(name)[1]]]
            if isinstance(g, trimesh.Trimesh)
        ]
    elif isinstance(loaded, trimesh.Trimesh):
        meshes = [loaded]
    else:
        raise InputError(f"{path}: the file has no triangle mesh")
    return [_trimesh_part(m, path) for m in meshes if len(m.faces)]


def _trimesh_part(mesh: trimesh.Trimesh, path: Path) -> _Part:
    """A trimesh as assimp's mesh of the same file.

    assimp's STL and OBJ importers give every face corner its own vertex (OBJ with the
    file's normals when it has them); its PLY, OFF and 3MF importers keep the file's
    indexed vertices (the used ones), whose generated normal is that of the last face
    using them (GenNormals overwrites per face), or the PLY file's own normals.
    """
    faces = np.asarray(mesh.faces, dtype=np.int64)
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    triangles = vertices[faces]
    suffix = path.suffix.lower()
    file_normals = "vertex_normals" in mesh._cache and suffix in (".obj", ".ply")
    if suffix in (".stl", ".obj"):
        if file_normals:
            normals = np.asarray(mesh.vertex_normals, dtype=np.float64)[faces]
        else:
            normals = np.repeat(face_normals(triangles)[:, None, :], 3, axis=1)
        return _Part(triangles.reshape(-1, 3), normals.reshape(-1, 3), triangles)
    if file_normals:
        normals = np.asarray(mesh.vertex_normals, dtype=np.float64)
    else:
        normals = np.zeros_like(vertices)
        normals[faces.reshape(-1)] = np.repeat(face_normals(triangles), 3, axis=0)
    used = np.unique(faces.reshape(-1))
    return _Part(vertices[used], normals[used], triangles)


__all__ = [
    "MeshFile",
    "MESH_SUFFIXES",
    "MAX_MESH_BYTES",
    "MAX_MESH_TRIANGLES",
    "load_mesh_file",
    "face_normals",
    "UP_AXIS_TO_Y",
]
