"""The bodies of an assembly and the ``scene.json`` they are written to (``make meshes``).

An assembly's bodies are its top-level children (when the top level is a single module
instance: that instance's children). Each is named after the first user module
instantiated in it; its placement is the product of the transforms above that module
instance, and its mesh is the module's geometry in the module's own (local) frame.
A body may be several disjoint solids (its *pieces*, see ``geometry.pieces``): one mesh,
one rigid body. Only an empty or 2D body is refused, located at its top-level child.
See docs/architecture.md for the ``scene.json`` format.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import manifold3d as mf
import numpy as np
from numpy.typing import NDArray

from geometry import csg
from geometry.atomic import write_bytes_atomic, write_text_atomic
from geometry.errors import InputError, ScadError
from geometry.jsonio import read_json_object
from geometry.mesh_build import DEFAULT_RGBA, MeshArrays, MeshBuilder, mesh_arrays
from geometry.pieces import solid_pieces

if TYPE_CHECKING:  # trimesh is imported when a scene is read (make meshes never needs it)
    import trimesh

SCENE_FORMAT = "scene/1"
GENERATOR_VERSION = f"geometry.mesh_build/1 manifold3d/{getattr(mf, '__version__', '3')}"
GENERATOR_SOURCES = tuple(
    Path(__file__).with_name(name)
    for name in (
        "scad_parse.py",
        "scad_eval.py",
        "colors.py",
        "csg.py",
        "mesh_build.py",
        "pieces.py",
        "scene.py",
    )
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
    """Name of the first user module instantiated in ``node`` (pre-order)."""
    if isinstance(node, csg.Group) and node.module:
        return node.module
    for child in getattr(node, "children", ()):
        name = _first_module(child)
        if name:
            return name
    return None


def is_rigid(matrix: csg.Matrix4 | np.ndarray, atol: float = 1e-12) -> bool:
    """True for a rotation + translation (no scale, shear or mirror).

    ``atol`` is the tolerance on ``R^T R = I`` (the rotation block's orthonormality).
    """
    m = np.asarray(matrix, dtype=np.float64)
    r = m[:3, :3]
    return bool(
        np.allclose(r.T @ r, np.eye(3), atol=atol)
        and np.linalg.det(r) > 0
        and np.allclose(m[3], (0, 0, 0, 1))
    )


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


def build_body(body: Body, scad: str) -> BuiltBody:
    """Mesh one body, whose CSG result may be several disjoint solids (its pieces, moved
    as one); InputError naming the body and where it stands if it is empty or 2D."""
    builder = MeshBuilder()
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


def _up_to_date(scene_path: Path, digest: str) -> bool:
    """True when ``scene_path`` records ``digest`` and every mesh file has its hash."""
    try:
        data = json.loads(scene_path.read_text(encoding="utf-8"))
        if data.get("format") != SCENE_FORMAT or data.get("inputs_sha256") != digest:
            return False
        for body in data["bodies"]:
            stl = scene_path.parent / body["mesh"]
            if hashlib.sha256(stl.read_bytes()).hexdigest() != body["sha256"]:
                return False
            if not (scene_path.parent / body["face_colors"]).is_file():
                return False
        return bool(data["bodies"])
    except (OSError, ValueError, KeyError, TypeError):
        return False


def scene_record(built: Sequence[BuiltBody], source: str, digest: str) -> dict:
    """The ``scene.json`` content for built bodies."""
    bodies = []
    for b in built:
        bodies.append(
            {
                "name": b.body.name,
                "mesh": f"meshes/{b.body.name}.stl",
                "face_colors": f"meshes/{b.body.name}.colors.npy",
                "placement": [[float(x) for x in row] for row in b.body.placement],
                "color": [float(c) for c in b.color],
                "triangles": int(len(b.mesh.triangles)),
                "volume": b.volume,
                "pieces": b.pieces,
                "sha256": hashlib.sha256(b.stl).hexdigest(),
            }
        )
    return {"format": SCENE_FORMAT, "source": source, "inputs_sha256": digest, "bodies": bodies}


def build_bodies(nodes: Sequence[csg.Node], scad: str) -> list[BuiltBody]:
    """Extract and mesh every body of ``nodes`` (all in memory; nothing written)."""
    bodies = extract_bodies(nodes)
    if not bodies:
        raise InputError(f"{scad}: the assembly has no bodies (no top-level geometry)")
    return [build_body(b, scad) for b in bodies]


def scene_json_text(record: dict) -> str:
    """``record`` as indented JSON with each list of numbers on one line."""
    text = json.dumps(record, indent=2)
    number_list = re.compile(r"\[\s*([-0-9.eE+]+(?:,\s*[-0-9.eE+]+)*)\s*\]")
    return (
        number_list.sub(
            lambda m: "[" + ", ".join(m.group(1).split()).replace(",,", ",") + "]", text
        )
        + "\n"
    )


def write_scene(built: Sequence[BuiltBody], out_dir: Path, source: str, digest: str) -> Path:
    """Write every mesh, colour array and finally scene.json atomically; returns its path."""
    meshes = out_dir / "meshes"
    for b in built:
        write_bytes_atomic(meshes / f"{b.body.name}.stl", b.stl)
        write_bytes_atomic(meshes / f"{b.body.name}.colors.npy", b.colors_npy)
    scene_path = out_dir / "scene.json"
    write_text_atomic(scene_path, scene_json_text(scene_record(built, source, digest)))
    return scene_path


def evaluate(scad_path: str | os.PathLike[str]):  # -> geometry.scad_eval.EvalResult
    """Evaluate an OpenSCAD file (InputError if it does not exist)."""
    from geometry.scad_eval import evaluate_file

    path = Path(scad_path)
    if not path.is_file():
        raise InputError(f"{path}: SCAD file not found")
    try:
        return evaluate_file(path)
    except RecursionError as exc:
        raise ScadError("recursion too deep while evaluating", str(path)) from exc


def build_scene(scad_path: str | os.PathLike[str], out_dir: str | os.PathLike[str]) -> Path:
    """Evaluate ``scad_path``, mesh its bodies and write ``out_dir``/scene.json + meshes.

    Skips the work (printing "up to date") when the inputs hash matches the existing
    scene.json and every mesh file has its recorded hash. Any error raises before a file
    is written.
    """
    scad = Path(scad_path)
    out = Path(out_dir)
    result = evaluate(scad)
    files = list(getattr(result, "files", ()) or [scad])
    digest = inputs_sha256(files)
    scene_path = out / "scene.json"
    if _up_to_date(scene_path, digest):
        print(f"{scene_path}: up to date")
        return scene_path
    built = build_bodies(result.nodes, str(scad))
    return write_scene(built, out, _source_label(scad), digest)


# ---- reading scene.json ------------------------------------------------------------------
# The one reader of scene.json: the collision world, the planner's bounds, the benchmarks
# and the renderer all load scenes through ``read_scene``, so they share one set of checks.

PLACEMENT_ATOL = 1e-9  # orthonormality tolerance of a placement read back from JSON
DEFAULT_BODY_RGBA: csg.RGBA = (0.7, 0.7, 0.7, 1.0)  # a body entry without "color"


@dataclass(frozen=True)
class SceneBody:
    """One body of a scene.json as read by ``read_scene``.

    ``mesh`` is the STL exactly as stored (loaded with ``process=False``: vertices and
    triangles in file order, nothing merged) in the body's local frame; world =
    ``placement`` · local, ``placement`` a rigid 4x4 float64 matrix. ``color`` is the main
    colour (RGBA floats 0..1). ``face_colors_path`` is the per-triangle colour file the
    scene names (None if it names none); ``face_colors`` its ``(triangles, 4)`` uint8 RGBA
    array in STL triangle order, loaded only when asked for (else None).
    """

    name: str
    mesh: trimesh.Trimesh
    placement: NDArray[np.float64]
    color: csg.RGBA
    face_colors_path: Path | None = None
    face_colors: NDArray[np.uint8] | None = None


@dataclass(frozen=True)
class SceneFile:
    """A scene.json as read by ``read_scene``: its path, the JSON document and the bodies."""

    path: Path
    data: dict[str, Any]
    bodies: tuple[SceneBody, ...]

    @property
    def names(self) -> list[str]:
        """The body names, in scene order."""
        return [b.name for b in self.bodies]


@dataclass(frozen=True)
class _Entry:
    """A body entry of the JSON document, checked, before its files are read."""

    where: str
    name: str
    mesh: Path
    placement: NDArray[np.float64]
    color: csg.RGBA
    face_colors: Path | None


def read_scene(scene_path: str | os.PathLike[str], *, with_face_colors: bool = False) -> SceneFile:
    """Read ``scene_path`` (a scene.json) and every mesh it names.

    Returns a ``SceneFile`` whose bodies hold the exact STL meshes (see ``SceneBody``);
    with ``with_face_colors`` each body's face-colour file is read and checked too.
    Raises InputError naming the bad file (and body) when the scene is missing, not
    JSON, of another format than scene/1 (a missing "format" key is accepted, as in
    hand-written test scenes), has no bodies, repeats a name, lacks a body's
    name/mesh/placement, has a non-rigid or non-finite placement or a colour that is
    not RGBA floats 0..1, or when a mesh (or face-colour file) is missing, unreadable,
    empty, non-finite or of the wrong shape. All of the JSON is checked before any mesh
    is read.
    """
    path = Path(scene_path)
    data = read_json_object(path, "scene file")
    # a hand-written scene may leave "format" out; any other format is refused
    if "format" in data and data["format"] != SCENE_FORMAT:
        raise InputError(f"{path}: format {data['format']!r}, expected {SCENE_FORMAT!r}")
    raw = data.get("bodies")
    if not isinstance(raw, list):
        raise InputError(f"{path}: key 'bodies' missing or not a list")
    if not raw:
        raise InputError(f"{path}: 'bodies' is empty")
    entries: list[_Entry] = []
    first: dict[str, int] = {}
    for index, body in enumerate(raw):
        entry = _scene_entry(path, index, body)
        if entry.name in first:
            raise InputError(
                f"{entry.where}: name {entry.name!r} is already used by bodies[{first[entry.name]}]"
            )
        first[entry.name] = index
        entries.append(entry)
    bodies = tuple(_read_body(path, e, with_face_colors) for e in entries)
    return SceneFile(path, data, bodies)


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _scene_entry(path: Path, index: int, body: Any) -> _Entry:
    """Check one element of ``bodies`` (no files read)."""
    where = f"{path}: bodies[{index}]"
    if not isinstance(body, dict):
        raise InputError(f"{where} is not an object")
    for key in ("name", "mesh", "placement"):
        if key not in body:
            raise InputError(f"{where}: key {key!r} missing")
    name = body["name"]
    if not isinstance(name, str) or not name:
        raise InputError(f"{where}: 'name' {name!r} is not a non-empty string")
    where = f"{path}: bodies[{index}] ({name!r})"
    return _Entry(
        where,
        name,
        _relative_file(path, where, "mesh", body["mesh"]),
        _placement(where, body["placement"]),
        _color(where, body.get("color", DEFAULT_BODY_RGBA)),
        None
        if body.get("face_colors") in (None, "")
        else _relative_file(path, where, "face_colors", body["face_colors"]),
    )


def _relative_file(path: Path, where: str, key: str, value: Any) -> Path:
    if not isinstance(value, str) or not value:
        raise InputError(f"{where}: {key!r} {value!r} is not a file path")
    return path.parent / value


def _placement(where: str, value: Any) -> NDArray[np.float64]:
    rows = value if isinstance(value, list) else []
    if len(rows) != 4 or not all(
        isinstance(r, list) and len(r) == 4 and all(_is_number(x) for x in r) for r in rows
    ):
        raise InputError(f"{where}: 'placement' is not a 4x4 number matrix")
    placement = np.array(rows, dtype=np.float64)
    if not np.all(np.isfinite(placement)):
        raise InputError(f"{where}: 'placement' is not a finite 4x4 matrix")
    if not is_rigid(placement, atol=PLACEMENT_ATOL):
        raise InputError(f"{where}: 'placement' is not a rigid transform (rotation + translation)")
    return placement


def _color(where: str, value: Any) -> csg.RGBA:
    """An RGB or RGBA list of floats 0..1 as RGBA (alpha 1 when left out)."""
    ok = isinstance(value, list | tuple) and len(value) in (3, 4)
    ok = ok and all(_is_number(c) and 0.0 <= c <= 1.0 for c in value)
    if not ok:
        raise InputError(f"{where}: 'color' {value!r} is not RGBA floats 0..1")
    r, g, b, *alpha = (float(c) for c in value)
    return (r, g, b, alpha[0] if alpha else 1.0)


def _read_body(path: Path, entry: _Entry, with_face_colors: bool) -> SceneBody:
    mesh = _read_stl(entry.mesh, f"body {entry.name!r} of {path}")
    face_colors = None
    if with_face_colors and entry.face_colors is not None:
        face_colors = _read_face_colors(
            entry.face_colors, len(mesh.faces), f"body {entry.name!r} of {path}"
        )
    return SceneBody(entry.name, mesh, entry.placement, entry.color, entry.face_colors, face_colors)


def _read_stl(stl: Path, owner: str) -> trimesh.Trimesh:
    """The STL as stored (``process=False``); InputError naming it if bad."""
    import trimesh

    if not stl.is_file():
        raise InputError(f"{stl}: mesh file not found ({owner})")
    try:
        mesh = trimesh.load(stl, process=False, force="mesh")
    except Exception as exc:  # noqa: BLE001 - trimesh raises many types on bad files
        raise InputError(f"{stl}: not a readable mesh ({exc})") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(f"{stl}: no triangles")
    if not np.all(np.isfinite(mesh.vertices)):
        raise InputError(f"{stl}: non-finite vertex coordinates")
    return mesh


def _read_face_colors(npy: Path, triangles: int, owner: str) -> NDArray[np.uint8]:
    """The ``(triangles, 4)`` uint8 array in ``npy``; InputError naming it if bad."""
    if not npy.is_file():
        raise InputError(f"{npy}: face colours file not found ({owner})")
    try:
        colors = np.load(npy, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise InputError(f"{npy}: not a readable .npy array ({exc})") from exc
    if not isinstance(colors, np.ndarray):  # an .npz archive
        colors.close()
        raise InputError(f"{npy}: not a single .npy array")
    if colors.shape != (triangles, 4):
        raise InputError(f"{npy}: shape {colors.shape}, expected ({triangles}, 4)")
    if colors.dtype != np.uint8:
        raise InputError(f"{npy}: dtype {colors.dtype}, expected uint8")
    return colors


if __name__ == "__main__":  # pragma: no cover - convenience
    print(build_scene(sys.argv[1], sys.argv[2]))
