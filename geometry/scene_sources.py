"""Where a scene's bodies come from: a ``scene.json``, an OMPL.app ``.cfg`` or a list of
mesh files in a TOML file, read into one shape (``geometry.formats.scene_json.SceneFile``).

``read_scene_source(path)`` dispatches on the suffix:

* ``.json``: a scene.json written by ``make meshes`` (``read_scene``);
* ``.scad``: an OpenSCAD model, built by our interpreter into ``<its folder>/build/<its
  stem>/`` (``built_scene``; skipped when up to date) and read as that scene.json;
* ``.cfg``: an OMPL.app problem (``geometry.omplapp_world.load_scene``): the body
  ``robot`` (recentred at OMPL.app's robot centre, placed at the cfg's start state) and
  the static body ``env`` (the environment mesh, in place);
* ``.toml``: a table array ``[[bodies]]`` (in a problem file, or a file of its own), one
  entry per body::

      [[bodies]]
      name = "peg"                       # unique, non-empty
      mesh = "meshes/peg.stl"            # STL, OBJ, PLY, OFF, 3MF or DAE; relative to
                                         # this file's folder
      position = [0.0, 0.0, 0.0]         # placement (mm): position + rotation_deg
      rotation_deg = [0.0, 0.0, 0.0]     # (OpenSCAD's rotate([rx, ry, rz])), or
      # pose = [x, y, z, qw, qx, qy, qz] # ... a pose; default: the identity
      scale = 1.0                        # file units -> mm (default 1)
      color = [0.7, 0.7, 0.7]            # RGB or RGBA, 0..1 (default grey)

  A body's mesh is its local frame, as the file stores it (read as OMPL.app reads
  meshes, ``geometry.mesh_files``: COLLADA turned to +Y up); the placement puts it in
  the world. The moving body's placement is its start pose.

Every error is an ``InputError`` naming the file and the key (``bodies[2].scale``).
Meshes from .cfg and .toml sources may be open surfaces; nothing here requires closed
ones (see ``geometry.collision.world`` for what is checked on open surfaces).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry.boxes import placed_vertices
from geometry.errors import InputError
from geometry.formats.scene_json import (
    DEFAULT_BODY_RGBA,
    SceneBody,
    SceneFile,
    read_scene,
)
from geometry.pose import pose_to_matrix
from geometry.schema import MAX_COORDINATE_MM
from geometry.text_input import parse_toml, read_text_file

#: triangles of all the bodies of a ``[[bodies]]`` scene together (each file may have up
#: to ``geometry.mesh_files.MAX_MESH_TRIANGLES``). Measured: planning holds about 3.6 KB
#: per triangle (four bounding-volume trees, the solids, the hull), rendering twice that:
#: 2,000,000 triangles are ~7 GB to plan; a scene naming one 1.9-million-triangle file
#: in many bodies loaded each copy until the memory ran out.
MAX_SCENE_TRIANGLES = 2_000_000

__all__ = [
    "BODY_KEYS",
    "MAX_SCENE_TRIANGLES",
    "ROBOT",
    "ENVIRONMENT",
    "SOURCE_KINDS",
    "mesh_bodies",
    "read_scene_source",
    "source_kind",
]

#: OMPL.app's two bodies, as named here
ROBOT = "robot"
ENVIRONMENT = "env"
BODY_KEYS = ("name", "mesh", "position", "rotation_deg", "pose", "scale", "color")
SOURCE_KINDS = {
    ".json": "scene.json",
    ".cfg": "OMPL.app cfg",
    ".toml": "mesh files (TOML)",
    ".scad": "OpenSCAD model",
}


def source_kind(path: str | os.PathLike[str]) -> str:
    """What a scene source is, by its suffix (a key of SOURCE_KINDS' values); InputError
    for any other suffix."""
    suffix = Path(path).suffix.lower()
    if suffix not in SOURCE_KINDS:
        raise InputError(
            f"{path}: unknown scene source (expected a scene.json, an OpenSCAD .scad, an "
            f"OMPL.app .cfg or a .toml listing mesh files)"
        )
    return SOURCE_KINDS[suffix]


def read_scene_source(path: str | os.PathLike[str], *, with_face_colors: bool = False) -> SceneFile:
    """The bodies of the scene source ``path`` (see the module docstring); face colours
    only exist for scene.json (``with_face_colors`` reads them)."""
    path = Path(path)
    kind = source_kind(path)
    if kind == "scene.json":
        return read_scene(path, with_face_colors=with_face_colors)
    if kind == "OMPL.app cfg":
        return _omplapp_bodies(path)
    if kind == "OpenSCAD model":
        return read_scene(built_scene(path), with_face_colors=with_face_colors)
    data = parse_toml(read_text_file(path, "scene file"), str(path))
    if "bodies" not in data:
        raise InputError(f"{path}: no [[bodies]] (the mesh files of the scene)")
    return SceneFile(path, {"source": kind}, mesh_bodies(path, data["bodies"]))


def built_scene(scad: Path) -> Path:
    """The scene.json of the OpenSCAD model ``scad``, built by our interpreter into
    ``<its folder>/build/<its stem>/`` as ``make meshes`` builds (nothing rebuilt when its
    files have not changed); ScadError located in the model, InputError when the folder
    cannot be written."""
    from geometry.openscad import update_scene

    out = scad.parent / "build" / scad.stem
    try:
        return update_scene(scad, out).path
    except OSError as exc:
        raise InputError(
            f"{scad}: cannot write its meshes to {out} ({exc.strerror or exc}); build them "
            f"with make meshes SCAD={scad} OUT=... and name that scene.json"
        ) from None


def _omplapp_bodies(cfg: Path) -> SceneFile:
    """An OMPL.app problem's robot (recentred, at the start state) and environment."""
    from geometry.omplapp_world import load_scene

    scene = load_scene(cfg)
    if scene.environment is None:
        raise InputError(f"{cfg}: the problem has no world mesh (nothing to plan around)")
    robot = SceneBody(
        ROBOT, scene.robot_mesh, pose_to_matrix(scene.problem.start_state), DEFAULT_BODY_RGBA
    )
    env = SceneBody(ENVIRONMENT, scene.environment.mesh, np.eye(4), (0.55, 0.6, 0.7, 1.0))
    data = {
        "source": "OMPL.app cfg",
        "robot_centre": [float(c) for c in scene.centre],
        "robot_file": str(scene.problem.robot),
        "world_file": str(scene.problem.world),
    }
    return SceneFile(cfg, data, (robot, env))


def mesh_bodies(path: Path, entries: Any) -> tuple[SceneBody, ...]:
    """The ``[[bodies]]`` entries of ``path`` as scene bodies (meshes loaded, scaled)."""
    if not isinstance(entries, list) or not entries:
        raise InputError(f"{path}: bodies must be a non-empty array of tables ([[bodies]])")
    out: list[SceneBody] = []
    seen: dict[str, int] = {}
    total = 0
    for i, entry in enumerate(entries):
        where = f"{path}: bodies[{i}]"
        if not isinstance(entry, dict):
            raise InputError(f"{where} must be a table, got {entry!r}")
        for k in entry:
            if k not in BODY_KEYS:
                raise InputError(f"{where}: unknown key {k!r} (allowed: {', '.join(BODY_KEYS)})")
        name = entry.get("name")
        if not isinstance(name, str) or not name:
            raise InputError(f"{where}.name must be a non-empty string, got {name!r}")
        if name in seen:
            raise InputError(f"{where}.name {name!r} is already used by bodies[{seen[name]}]")
        seen[name] = i
        out.append(_mesh_body(path, where, name, entry))
        total += len(out[-1].mesh.faces)
        if total > MAX_SCENE_TRIANGLES:
            raise InputError(
                f"{where}: with this body the scene has {total:,} triangles, more than a "
                f"scene may have ({MAX_SCENE_TRIANGLES:,}, "
                f"geometry.scene_sources.MAX_SCENE_TRIANGLES)"
            )
    return tuple(out)


def _mesh_body(path: Path, where: str, name: str, entry: dict[str, Any]) -> SceneBody:
    from geometry.mesh_files import load_mesh_file

    mesh_name = entry.get("mesh")
    if not isinstance(mesh_name, str) or not mesh_name:
        raise InputError(f"{where}.mesh must be a file name, got {mesh_name!r}")
    scale = entry.get("scale", 1.0)
    if not _finite(scale) or scale <= 0:
        raise InputError(f"{where}.scale must be a number > 0, got {scale!r}")
    placement = _placement(where, entry)
    color = entry.get("color", list(DEFAULT_BODY_RGBA))
    if not (
        isinstance(color, list)
        and len(color) in (3, 4)
        and all(_finite(c) and 0.0 <= c <= 1.0 for c in color)
    ):
        raise InputError(f"{where}.color must be 3 or 4 numbers in 0..1, got {color!r}")
    rgba = (*(float(c) for c in color), 1.0)[:4]
    mesh = load_mesh_file(path.parent / mesh_name).mesh.copy()
    local = np.asarray(mesh.vertices, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):  # a scale of 1e300: inf, refused
        world = placed_vertices(float(scale) * local, placement)
        reach = float(np.abs(world).max()) if len(world) else 0.0
    if not reach <= MAX_COORDINATE_MM:  # inf and nan too
        raise InputError(
            f"{where}: mesh {mesh_name!r} scaled by {float(scale):g} and placed reaches "
            f"{reach:.6g} mm on an axis, beyond ±{MAX_COORDINATE_MM:g} mm (check "
            f"{where.split(': ')[-1]}.scale and its placement)"
        )
    if scale != 1.0:
        mesh.apply_scale(float(scale))
    return SceneBody(name, mesh, placement, rgba)  # type: ignore[arg-type]


def _finite(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _numbers(where: str, key: str, value: Any, n: int) -> NDArray[np.float64]:
    if not (isinstance(value, list) and len(value) == n and all(_finite(v) for v in value)):
        raise InputError(f"{where}.{key} must be a list of {n} finite numbers, got {value!r}")
    return np.array(value, dtype=np.float64)


def _placement(where: str, entry: dict[str, Any]) -> NDArray[np.float64]:
    """The 4x4 placement of a body entry: ``pose``, or ``position`` + ``rotation_deg``."""
    from scipy.spatial.transform import Rotation

    if "pose" in entry:
        if "position" in entry or "rotation_deg" in entry:
            raise InputError(f"{where}.pose excludes position and rotation_deg")
        p = _numbers(where, "pose", entry["pose"], 7)
        norm = float(np.linalg.norm(p[3:]))
        if abs(norm - 1.0) > 1e-6:
            raise InputError(f"{where}.pose quaternion must be unit, its norm is {norm!r}")
        return pose_to_matrix(np.concatenate([p[:3], p[3:] / norm]))
    m = np.eye(4)
    if "position" in entry:
        m[:3, 3] = _numbers(where, "position", entry["position"], 3)
    if "rotation_deg" in entry:
        angles = _numbers(where, "rotation_deg", entry["rotation_deg"], 3)
        # OpenSCAD's rotate([rx, ry, rz]) = Rz . Ry . Rx: extrinsic x, then y, then z
        m[:3, :3] = Rotation.from_euler("xyz", angles, degrees=True).as_matrix()
    return m
