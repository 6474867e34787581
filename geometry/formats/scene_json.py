"""``scene.json``: the bodies of an assembly, their meshes, placements and colours
(written by ``make meshes``; read by the collision world, the planner, the benchmarks and
the renderer, so they share one set of checks).

Format ``scene/1``: ``source``, ``inputs_sha256`` and a list ``bodies``, each with
``name``, ``mesh`` (an STL path relative to the scene file, the body in its local frame),
``face_colors`` (a ``.npy`` of per-triangle RGBA uint8), ``placement`` (rigid 4x4,
world = placement . local), ``color`` (RGBA floats 0..1), ``triangles``, ``volume``
(mm^3), ``pieces`` and ``sha256`` (of the STL). See docs/architecture.md.

What the reader trusts: every STL must have the ``sha256`` its entry records (a mesh
changed after ``make meshes`` is refused, naming the file; a hand-written entry without
the key is not checked), and a scene whose ``source`` is a ``.scad`` file must have
closed meshes, as our OpenSCAD builder writes them (manifold solids): a hole there means
the file was changed. Open meshes belong to scenes of mesh files (an OMPL.app ``.cfg``,
a ``[[bodies]]`` TOML, ``geometry.scene_sources``), checked by their surfaces only.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic
from geometry.formats.jsonio import read_json_object
from geometry.formats.mesh_checks import SHA256_HEX, file_sha256, open_edge_count
from geometry.pose import is_rigid
from geometry.schema import MAX_COORDINATE_MM

if TYPE_CHECKING:  # trimesh is imported when a scene is read (make meshes never needs it)
    import trimesh

SCENE_FORMAT = "scene/1"

RGBA = tuple[float, float, float, float]

__all__ = [
    "SCENE_FORMAT",
    "BodyRecord",
    "SceneBody",
    "SceneFile",
    "is_up_to_date",
    "read_scene",
    "scene_json_text",
    "write_scene_json",
]


# ---- writing ---------------------------------------------------------------------------


@dataclass(frozen=True)
class BodyRecord:
    """One body entry of a scene.json as written: paths relative to the scene file
    (``face_colors`` None: the body has no per-face colour file)."""

    name: str
    mesh: str
    face_colors: str | None
    placement: NDArray[np.float64]
    color: RGBA
    triangles: int
    volume: float
    pieces: int
    sha256: str

    def to_json(self) -> dict[str, Any]:
        """The entry's JSON object."""
        return {
            "name": self.name,
            "mesh": self.mesh,
            "face_colors": self.face_colors,
            "placement": [[float(x) for x in row] for row in self.placement],
            "color": [float(c) for c in self.color],
            "triangles": int(self.triangles),
            "volume": float(self.volume),
            "pieces": int(self.pieces),
            "sha256": self.sha256,
        }


def scene_document(bodies: Sequence[BodyRecord], source: str, digest: str) -> dict[str, Any]:
    """The scene.json document of ``bodies`` built from ``source`` with inputs hash ``digest``."""
    return {
        "format": SCENE_FORMAT,
        "source": source,
        "inputs_sha256": digest,
        "bodies": [b.to_json() for b in bodies],
    }


def scene_json_text(document: dict[str, Any]) -> str:
    """``document`` as indented JSON with each list of numbers on one line (no NaN)."""
    text = json.dumps(document, indent=2, allow_nan=False)
    number_list = re.compile(r"\[\s*([-0-9.eE+]+(?:,\s*[-0-9.eE+]+)*)\s*\]")
    return (
        number_list.sub(
            lambda m: "[" + ", ".join(m.group(1).split()).replace(",,", ",") + "]", text
        )
        + "\n"
    )


def write_scene_json(
    path: str | os.PathLike[str], bodies: Sequence[BodyRecord], source: str, digest: str
) -> Path:
    """Write the scene.json of ``bodies`` to ``path`` atomically (their mesh and colour
    files are the caller's, written first); returns the path."""
    path = Path(path)
    write_text_atomic(path, scene_json_text(scene_document(bodies, source, digest)))
    return path


def is_up_to_date(scene_path: str | os.PathLike[str], digest: str) -> bool:
    """True when ``scene_path`` is a scene/1 file recording inputs hash ``digest`` whose
    every mesh file still has its recorded hash and every colour file exists."""
    scene_path = Path(scene_path)
    try:
        data = json.loads(scene_path.read_text(encoding="utf-8"))
        if data.get("format") != SCENE_FORMAT or data.get("inputs_sha256") != digest:
            return False
        for body in data["bodies"]:
            stl = scene_path.parent / body["mesh"]
            if file_sha256(stl) != body["sha256"]:
                return False
            if not (scene_path.parent / body["face_colors"]).is_file():
                return False
        return bool(data["bodies"])
    except (OSError, ValueError, KeyError, TypeError, AttributeError, RecursionError):
        return False


# ---- reading ---------------------------------------------------------------------------


PLACEMENT_ATOL = 1e-9  # orthonormality tolerance of a placement read back from JSON
DEFAULT_BODY_RGBA: RGBA = (0.7, 0.7, 0.7, 1.0)  # a body entry without "color"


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
    color: RGBA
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
    color: RGBA
    face_colors: Path | None
    sha256: str | None


def read_scene(scene_path: str | os.PathLike[str], *, with_face_colors: bool = False) -> SceneFile:
    """Read ``scene_path`` (a scene.json) and every mesh it names.

    Returns a ``SceneFile`` whose bodies hold the exact STL meshes (see ``SceneBody``);
    with ``with_face_colors`` each body's face-colour file is read and checked too.
    Raises InputError naming the bad file (and body) when the scene is missing, not
    JSON, of another format than scene/1 (a missing "format" key is accepted, as in
    hand-written test scenes), has no bodies, repeats a name, lacks a body's
    name/mesh/placement, has a non-rigid or non-finite placement or a colour that is
    not RGBA floats 0..1, a placement or vertex beyond ``MAX_COORDINATE_MM``, or when a
    mesh (or face-colour file) is missing, unreadable,
    empty, non-finite or of the wrong shape. Also refused, naming the STL: a mesh whose
    bytes do not have the entry's ``sha256``, and an open mesh in a scene built from a
    ``.scad`` source (see the module docstring). All of the JSON is checked before any
    mesh is read.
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
    source = data.get("source")
    closed_source = source if isinstance(source, str) and source.endswith(".scad") else None
    bodies = tuple(_read_body(path, e, with_face_colors, closed_source) for e in entries)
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
    digest = body.get("sha256")
    if digest is not None and not (isinstance(digest, str) and SHA256_HEX.match(digest)):
        raise InputError(f"{where}: 'sha256' {digest!r} is not 64 lowercase hex digits")
    return _Entry(
        where,
        name,
        _relative_file(path, where, "mesh", body["mesh"]),
        _placement(where, body["placement"]),
        _color(where, body.get("color", DEFAULT_BODY_RGBA)),
        None
        if body.get("face_colors") in (None, "")
        else _relative_file(path, where, "face_colors", body["face_colors"]),
        digest,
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
    if not np.all(np.abs(placement) <= MAX_COORDINATE_MM):
        raise InputError(
            f"{where}: 'placement' has a value beyond the limit ±{MAX_COORDINATE_MM:g} mm"
        )
    if not is_rigid(placement, atol=PLACEMENT_ATOL):
        raise InputError(f"{where}: 'placement' is not a rigid transform (rotation + translation)")
    return placement


def _color(where: str, value: Any) -> RGBA:
    """An RGB or RGBA list of floats 0..1 as RGBA (alpha 1 when left out)."""
    ok = isinstance(value, list | tuple) and len(value) in (3, 4)
    ok = ok and all(_is_number(c) and 0.0 <= c <= 1.0 for c in value)
    if not ok:
        raise InputError(f"{where}: 'color' {value!r} is not RGBA floats 0..1")
    r, g, b, *alpha = (float(c) for c in value)
    return (r, g, b, alpha[0] if alpha else 1.0)


def _read_body(
    path: Path, entry: _Entry, with_face_colors: bool, closed_source: str | None
) -> SceneBody:
    owner = f"body {entry.name!r} of {path}"
    data = _mesh_bytes(entry.mesh, owner)  # read once: the bytes hashed are the bytes loaded
    if entry.sha256 is not None and (actual := hashlib.sha256(data).hexdigest()) != entry.sha256:
        raise InputError(
            f"{entry.mesh}: sha256 {actual[:12]}... is not the {entry.sha256[:12]}... "
            f"recorded for {owner}: the mesh changed after it was written (run make meshes)"
        )
    mesh = _read_stl(entry.mesh, data)
    if closed_source is not None and (bad := open_edge_count(mesh.vertices, mesh.faces)):
        raise InputError(
            f"{entry.mesh}: not a closed mesh ({bad} edges without their opposite edge, "
            f"repeated or degenerate), yet {owner} was built from {closed_source}, whose "
            f"meshes are closed: the file was changed (run make meshes)"
        )
    face_colors = None
    if with_face_colors and entry.face_colors is not None:
        face_colors = _read_face_colors(
            entry.face_colors, len(mesh.faces), f"body {entry.name!r} of {path}"
        )
    return SceneBody(entry.name, mesh, entry.placement, entry.color, entry.face_colors, face_colors)


def _mesh_bytes(stl: Path, owner: str) -> bytes:
    """The bytes of the mesh file ``stl``; InputError naming it when it is missing or
    cannot be read."""
    if not stl.is_file():
        raise InputError(f"{stl}: mesh file not found ({owner})")
    try:
        return stl.read_bytes()
    except OSError as exc:
        raise InputError(f"{stl}: cannot read mesh file ({exc})") from exc


def _read_stl(stl: Path, data: bytes) -> trimesh.Trimesh:
    """The mesh in ``data``, the bytes of ``stl`` (of the type its suffix names), as stored
    (``process=False``); InputError naming ``stl`` if bad."""
    import trimesh

    file_type = stl.suffix.lstrip(".").lower() or None
    try:
        mesh = trimesh.load(io.BytesIO(data), file_type=file_type, process=False, force="mesh")
    except Exception as exc:  # noqa: BLE001 - trimesh raises many types on bad files
        raise InputError(f"{stl}: not a readable mesh ({exc})") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(f"{stl}: no triangles")
    if not np.all(np.isfinite(mesh.vertices)):
        raise InputError(f"{stl}: non-finite vertex coordinates")
    if not np.all(np.abs(mesh.vertices) <= MAX_COORDINATE_MM):
        raise InputError(f"{stl}: vertex coordinates beyond the limit ±{MAX_COORDINATE_MM:g} mm")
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
