"""Damaged copies of the SM-465 build, shared by the reader's and the verifier's tests."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import trimesh

from geometry.formats.mesh_checks import file_sha256


def holed_build(sm465_scene: Path, folder: Path) -> tuple[Path, Path]:
    """A copy of the build in ``folder`` with 10 triangles of the case removed and its hash
    updated in scene.json: (the copy's scene.json, the holed case STL)."""
    shutil.copytree(sm465_scene.parent, folder)
    scene = folder / sm465_scene.name
    data = json.loads(scene.read_text())
    body = next(b for b in data["bodies"] if b["name"] == "case")
    stl = folder / body["mesh"]
    m = trimesh.load(stl, process=False, force="mesh")
    trimesh.Trimesh(m.vertices, m.faces[10:], process=False).export(stl)
    body["sha256"] = file_sha256(stl)
    scene.write_text(json.dumps(data))
    return scene, stl
