"""The bodies of an assembly, built into meshes and written to ``scene.json`` (``make meshes``).

An assembly's bodies are its top-level children (when the top level is a single module
instance: that instance's children). Each is named after the first user module
instantiated in it; its placement is the product of the transforms above that module
instance, and its mesh is the module's geometry in the module's own (local) frame.
A body may be several disjoint solids (its *pieces*, see ``geometry.solids``): one mesh,
one rigid body. Only an empty or 2D body is refused, located at its top-level child.
The ``scene.json`` format (reader and writer) is ``geometry.formats.scene_json``.
"""

from __future__ import annotations

import hashlib
import io
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import manifold3d as mf
import numpy as np

from geometry.errors import InputError, ScadError
from geometry.formats.atomic import write_bytes_atomic
from geometry.formats.scene_json import BodyRecord, is_up_to_date, write_scene_json
from geometry.openscad import csg
from geometry.openscad.evaluator import EvalResult, evaluate_file
from geometry.openscad.limits import Budget
from geometry.openscad.mesh_arrays import DEFAULT_RGBA, MeshArrays, mesh_arrays
from geometry.openscad.mesh_build import MeshBuilder
from geometry.openscad.tessellation import check_coordinates
from geometry.pose import is_rigid
from geometry.solids import solid_pieces

GENERATOR_VERSION = f"geometry.mesh_build/1 manifold3d/{getattr(mf, '__version__', '3')}"
_PACKAGE = Path(__file__).parent
GENERATOR_SOURCES = (  # a change to the interpreter, the builder or the writer rebuilds
    *sorted(_PACKAGE.glob("*.py")),
    _PACKAGE.parent / "solids.py",
    _PACKAGE.parent / "formats" / "scene_json.py",
)
IDENTITY = np.eye(4)


@dataclass(frozen=True)
class Body:
    """One body of an assembly: its CSG subtree in its local frame, placement and colour;
    ``src`` is where its top-level child stands in the source (None for hand-built nodes)."""

    name: str
    node: csg.Node
    placement: np.ndarray
    color: csg.RGBA | None
    src: csg.SourceRef | None = None


@dataclass(frozen=True)
class BuiltBody:
    """A body's mesh, ready to write."""

    body: Body
    mesh: MeshArrays
    volume: float
    color: csg.RGBA
    stl: bytes
    colors_npy: bytes
    pieces: int = 1


# ---- bodies --------------------------------------------------------------------------


def _present(nodes: Sequence[csg.Node]) -> list[csg.Node]:
    return [n for n in nodes if not isinstance(n, csg.Empty)]


def _first_module(node: csg.Node) -> str | None:
    """Name of the first user module instantiated in ``node`` (pre-order; iterative, for
    trees as deep as the nesting limit allows)."""
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, csg.Group) and n.module:
            return n.module
        stack.extend(reversed(getattr(n, "children", ())))
    return None


def _descend(node: csg.Node) -> tuple[csg.Node, np.ndarray, csg.RGBA | None]:
    """Follow single-child transforms/colours/groups down to the body's module instance.

    Returns the body's root node, the product of the transforms passed and the innermost
    colour passed (OpenSCAD: the innermost ``color()`` wins). A non-rigid transform
    (scale, mirror) stops the descent, so it is part of the mesh and every placement is
    rigid.
    """
    placement = IDENTITY.copy()
    color: csg.RGBA | None = None
    while True:
        if isinstance(node, csg.Group) and node.module:
            return node, placement, color
        if not isinstance(node, csg.Transform | csg.Color | csg.Group):
            return node, placement, color
        if isinstance(node, csg.Transform) and not is_rigid(node.matrix):
            return node, placement, color
        children = _present(node.children)
        if len(children) != 1:
            return node, placement, color
        if isinstance(node, csg.Transform):
            placement = placement @ np.asarray(node.matrix, dtype=np.float64)
            check_coordinates(placement, node)  # the world frame has the kernels' range too
        elif isinstance(node, csg.Color):
            color = tuple(float(c) for c in node.rgba)
        node = children[0]


def extract_bodies(nodes: Sequence[csg.Node]) -> list[Body]:
    """The bodies of an assembly from its top-level CSG nodes (see the module docstring)."""
    top = _present(nodes)
    fallback = "body"  # the name of a body without any module instance in it
    if len(top) == 1 and isinstance(top[0], csg.Group) and top[0].module:
        fallback = top[0].module
        top = _present(top[0].children)
    bodies: list[Body] = []
    seen: dict[str, int] = {}
    for child in top:
        root, placement, color = _descend(child)
        base = _first_module(root) or fallback
        seen[base] = seen.get(base, 0) + 1
        name = base if seen[base] == 1 else f"{base}_{seen[base]}"
        bodies.append(Body(name, root, placement, color, child.src or root.src))
    return bodies


# ---- building ------------------------------------------------------------------------


def _body_error(body: Body, scad: str, what: str) -> InputError:
    """The error for an unusable body, located at its top-level child when known."""
    message = f"body {body.name!r} {what}"
    if body.src is None:
        return InputError(f"{scad}: {message}")
    return ScadError(message, body.src.file, body.src.line, body.src.column)


def build_body(body: Body, scad: str, budget: Budget | None = None) -> BuiltBody:
    """Mesh one body, whose CSG result may be several disjoint solids (its pieces, moved
    as one); InputError naming the body and where it stands if it is empty or 2D.

    ``budget``: the build's limits and what it has spent (default: a new one).
    """
    builder = MeshBuilder(budget)
    try:
        solid = builder.build(body.node, body.color)
    except RecursionError as exc:
        raise _body_error(body, scad, "has a CSG tree too deep to build") from exc
    except ScadError as exc:
        raise ScadError(
            f"{exc.message} (in body {body.name!r})", exc.file or scad, exc.line, exc.column
        ) from exc
    if solid is None or solid.is_empty():
        raise _body_error(body, scad, "is empty (its CSG result has no volume)")
    if isinstance(solid, mf.CrossSection):
        raise _body_error(body, scad, "is 2D, not a solid")
    if solid.status() != mf.Error.NoError:
        raise _body_error(body, scad, f"is not a manifold ({solid.status().name})")
    pieces = solid_pieces(solid)
    for k, piece in enumerate(pieces):
        if not piece.volume() > 0:
            which = f"piece {k + 1} of {len(pieces)}" if len(pieces) > 1 else "it"
            raise _body_error(body, scad, f"has no volume ({which} is inside out)")
    volume = float(solid.volume())
    if not volume > 0:
        raise _body_error(body, scad, "has no volume")
    mesh = weld_float32(mesh_arrays(solid, builder.colors))
    color = body.color or main_color(mesh)
    return BuiltBody(
        body,
        mesh,
        volume,
        tuple(float(c) for c in color),
        stl_bytes(mesh.vertices, mesh.triangles),
        npy_bytes(mesh.face_colors),
        len(pieces),
    )


def _is_closed_manifold(triangles: np.ndarray) -> bool:
    """Every directed edge once, and its reverse once: closed, consistently wound."""
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    forward = np.unique(edges, axis=0)
    if len(forward) != len(edges):
        return False
    backward = np.unique(edges[:, ::-1], axis=0)
    return bool(np.array_equal(forward, backward))


def weld_float32(mesh: MeshArrays) -> MeshArrays:
    """The mesh as the float32 STL will hold it, kept closed.

    Booleans can leave distinct vertices closer than float32 resolution (a snapped gear
    vertex 7e-7 mm from a collar vertex); in float32 they coincide, so merge them and drop
    the triangles that degenerate (an edge collapse). Kept unchanged if that would not
    give a closed manifold.
    """
    v32 = mesh.vertices.astype(np.float32)
    unique, inverse = np.unique(v32, axis=0, return_inverse=True)
    if len(unique) == len(v32):
        return mesh
    tris = inverse.reshape(-1)[mesh.triangles]
    keep = (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 2] != tris[:, 0])
    if not _is_closed_manifold(tris[keep]):
        return mesh
    return MeshArrays(unique.astype(np.float64), tris[keep], mesh.palette, mesh.face_palette[keep])


def main_color(mesh: MeshArrays) -> csg.RGBA:
    """The colour covering the largest surface area of ``mesh`` (RGBA floats)."""
    if len(mesh.triangles) == 0:
        return DEFAULT_RGBA
    v = mesh.vertices[mesh.triangles]
    area = 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
    totals = np.bincount(mesh.face_palette, weights=area, minlength=len(mesh.palette))
    return tuple(float(c) for c in mesh.palette[int(np.argmax(totals))])


def stl_bytes(vertices: np.ndarray, triangles: np.ndarray) -> bytes:
    """Binary STL of a triangle mesh (float32, normals from the vertex order)."""
    tri = vertices[triangles].astype(np.float32)
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]).astype(np.float64)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
    record = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    data = np.zeros(len(tri), dtype=record)
    data["n"] = normals
    data["v"] = tri
    header = b"sm465 geometry.mesh_build binary STL".ljust(80, b" ")
    return header + np.uint32(len(tri)).tobytes() + data.tobytes()


def npy_bytes(array: np.ndarray) -> bytes:
    """The ``.npy`` file bytes of ``array``."""
    buf = io.BytesIO()
    np.save(buf, array, allow_pickle=False)
    return buf.getvalue()


def inputs_sha256(files: Sequence[str | os.PathLike[str]]) -> str:
    """Hash over the generator version and every input file's bytes (sorted by path)."""
    h = hashlib.sha256(GENERATOR_VERSION.encode())
    for code in GENERATOR_SOURCES:  # a change to the interpreter or builder rebuilds too
        h.update(code.read_bytes())
    for f in sorted({str(Path(p).resolve()) for p in files}):
        data = Path(f).read_bytes()
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


# ---- scene.json ------------------------------------------------------------------------


def _source_label(scad: Path) -> str:
    try:
        return scad.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return scad.resolve().as_posix()


def body_records(built: Sequence[BuiltBody]) -> list[BodyRecord]:
    """The ``scene.json`` entries of built bodies (mesh and colour paths under meshes/)."""
    return [
        BodyRecord(
            name=b.body.name,
            mesh=f"meshes/{b.body.name}.stl",
            face_colors=f"meshes/{b.body.name}.colors.npy",
            placement=b.body.placement,
            color=b.color,
            triangles=len(b.mesh.triangles),
            volume=b.volume,
            pieces=b.pieces,
            sha256=hashlib.sha256(b.stl).hexdigest(),
        )
        for b in built
    ]


def build_bodies(
    nodes: Sequence[csg.Node], scad: str, budget: Budget | None = None
) -> list[BuiltBody]:
    """Extract and mesh every body of ``nodes`` (all in memory; nothing written)."""
    bodies = extract_bodies(nodes)
    if not bodies:
        raise ScadError("the assembly has no bodies (no top-level geometry)", scad, 1, 1)
    budget = Budget() if budget is None else budget
    return [build_body(b, scad, budget) for b in bodies]


def write_scene(built: Sequence[BuiltBody], out_dir: Path, source: str, digest: str) -> Path:
    """Write every mesh, colour array and finally scene.json atomically; returns its path."""
    meshes = out_dir / "meshes"
    for b in built:
        write_bytes_atomic(meshes / f"{b.body.name}.stl", b.stl)
        write_bytes_atomic(meshes / f"{b.body.name}.colors.npy", b.colors_npy)
    return write_scene_json(out_dir / "scene.json", body_records(built), source, digest)


def evaluate(scad_path: str | os.PathLike[str], budget: Budget | None = None) -> EvalResult:
    """Evaluate an OpenSCAD file (InputError if it does not exist) within ``budget``."""
    path = Path(scad_path)
    if not path.is_file():
        raise InputError(f"{path}: SCAD file not found")
    try:
        return evaluate_file(path, budget)
    except RecursionError as exc:
        raise ScadError("recursion too deep while evaluating", str(path)) from exc


@dataclass(frozen=True)
class SceneUpdate:
    """What ``update_scene`` did: the scene.json ``path``, and ``up_to_date`` when the
    inputs had not changed (nothing rebuilt, nothing written)."""

    path: Path
    up_to_date: bool


def update_scene(scad_path: str | os.PathLike[str], out_dir: str | os.PathLike[str]) -> SceneUpdate:
    """Evaluate ``scad_path``, mesh its bodies and write ``out_dir``/scene.json + meshes,
    unless the inputs hash matches the existing scene.json and every mesh file has its
    recorded hash (then ``up_to_date``, nothing written). Prints nothing; any error raises
    before a file is written."""
    scad = Path(scad_path)
    out = Path(out_dir)
    budget = Budget()  # one time limit and triangle count for evaluation and meshing
    result = evaluate(scad, budget)
    files = list(result.files) or [scad]
    digest = inputs_sha256(files)
    scene_path = out / "scene.json"
    if is_up_to_date(scene_path, digest):
        return SceneUpdate(scene_path, up_to_date=True)
    built = build_bodies(result.nodes, str(scad), budget)
    return SceneUpdate(write_scene(built, out, _source_label(scad), digest), up_to_date=False)


def build_scene(scad_path: str | os.PathLike[str], out_dir: str | os.PathLike[str]) -> Path:
    """Evaluate ``scad_path``, mesh its bodies and write ``out_dir``/scene.json + meshes;
    returns the scene.json path. Skips the work when it is up to date (``update_scene``,
    which also says whether it was); prints nothing."""
    return update_scene(scad_path, out_dir).path


if __name__ == "__main__":  # pragma: no cover - convenience
    print(build_scene(sys.argv[1], sys.argv[2]))
