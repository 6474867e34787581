"""What the scene reader trusts: recorded mesh hashes, and closed meshes in a scene built
from .scad (the shared loading path of plan, verify and render)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from geometry.errors import InputError
from geometry.formats.mesh_checks import file_sha256, open_edge_count
from geometry.formats.scene_json import read_scene
from geometry.scene_sources import read_scene_source
from tests.broken_builds import holed_build


def _cube_scene(folder: Path, mesh: trimesh.Trimesh, source: str, digest: str | None) -> Path:
    """A one-body scene.json of ``mesh`` with the given source and sha256 (None: no key)."""
    (folder / "meshes").mkdir(parents=True, exist_ok=True)
    stl = folder / "meshes" / "cube.stl"
    mesh.export(stl)
    body = {"name": "cube", "mesh": "meshes/cube.stl", "placement": np.eye(4).tolist()}
    if digest is not None:
        body["sha256"] = file_sha256(stl) if digest == "real" else digest
    path = folder / "scene.json"
    path.write_text(json.dumps({"format": "scene/1", "source": source, "bodies": [body]}))
    return path


def _holed(n: int = 1) -> trimesh.Trimesh:
    m = trimesh.creation.box((2.0, 2.0, 2.0))
    return trimesh.Trimesh(m.vertices, m.faces[n:], process=False)


def test_open_edge_count() -> None:
    box = trimesh.creation.box((1.0, 2.0, 3.0))
    assert open_edge_count(box.vertices, box.faces) == 0
    # the STL way: every corner its own vertex, merged by exact position
    soup = box.vertices[box.faces].reshape(-1, 3)
    assert open_edge_count(soup, np.arange(len(soup)).reshape(-1, 3)) == 0
    assert open_edge_count(box.vertices, box.faces[1:]) == 3  # one triangle gone
    flipped = box.faces.copy()
    flipped[0] = flipped[0][::-1]  # inconsistent orientation: not closed either
    assert open_edge_count(box.vertices, flipped) > 0
    doubled = np.vstack([box.faces, box.faces[:1]])
    assert open_edge_count(box.vertices, doubled) > 0
    assert open_edge_count(np.zeros((0, 3)), np.zeros((0, 3), dtype=int)) == 0


def test_changed_mesh_is_refused_naming_it(tmp_path: Path) -> None:
    path = _cube_scene(tmp_path, trimesh.creation.box((2.0, 2.0, 2.0)), "x.scad", "real")
    assert read_scene(path).names == ["cube"]
    stl = tmp_path / "meshes" / "cube.stl"
    trimesh.creation.box((2.0, 2.0, 2.5)).export(stl)  # changed after the scene was written
    with pytest.raises(InputError) as info:
        read_scene_source(path)
    msg = str(info.value)
    assert msg.startswith(f"{stl}: sha256 {file_sha256(stl)[:12]}") and "\n" not in msg
    assert "recorded for body 'cube'" in msg


def test_malformed_sha256_is_refused(tmp_path: Path) -> None:
    path = _cube_scene(tmp_path, trimesh.creation.box((2.0, 2.0, 2.0)), "tests", "ABC")
    with pytest.raises(InputError, match=r"bodies\[0\] \('cube'\): 'sha256' 'ABC' is not 64"):
        read_scene(path)


def test_scad_scene_with_a_hole_is_refused_even_with_its_hash_updated(tmp_path: Path) -> None:
    path = _cube_scene(tmp_path, _holed(), "scad/box.scad", "real")
    with pytest.raises(InputError) as info:
        read_scene_source(path)
    stl = tmp_path / "meshes" / "cube.stl"
    assert str(info.value).startswith(f"{stl}: not a closed mesh (3 edges")
    assert "built from scad/box.scad" in str(info.value)


def test_open_meshes_stay_accepted_where_the_scene_is_not_from_scad(tmp_path: Path) -> None:
    """A hand-written scene.json (another source, no hash) and a [[bodies]] TOML of mesh
    files may hold open surfaces: checked by their surfaces only downstream."""
    path = _cube_scene(tmp_path / "json", _holed(), "hand-written", None)
    assert len(read_scene(path).bodies[0].mesh.faces) == 11
    folder = tmp_path / "toml"
    folder.mkdir()
    _holed().export(folder / "open.stl")
    toml = folder / "scene.toml"
    toml.write_text('[[bodies]]\nname = "open"\nmesh = "open.stl"\n')
    assert len(read_scene_source(toml).bodies[0].mesh.faces) == 11


def test_sm465_build_with_ten_triangles_removed(sm465_scene: Path, tmp_path: Path) -> None:
    """The issue's case: the case STL minus 10 triangles, its hash updated in scene.json."""
    scene, stl = holed_build(sm465_scene, tmp_path / "build")
    with pytest.raises(InputError, match=rf"^{stl}: not a closed mesh"):
        read_scene_source(scene)


def test_placement_and_vertices_beyond_the_coordinate_limit(tmp_path: Path) -> None:
    """A body 1e15 mm away made verify hang, 1e300 overflowed the rigidity check."""
    path = _cube_scene(tmp_path, trimesh.creation.box((2.0, 2.0, 2.0)), "tests", None)
    data = json.loads(path.read_text())
    data["bodies"][0]["placement"][1][3] = 1e15
    path.write_text(json.dumps(data))
    with pytest.raises(InputError, match=r"'placement' has a value beyond the limit ±1e\+06 mm"):
        read_scene(path)
    far = trimesh.creation.box((2.0, 2.0, 2.0))
    far.vertices[0] = [1e7, 0.0, 0.0]
    path = _cube_scene(tmp_path / "far", far, "tests", None)
    with pytest.raises(InputError, match=r"cube.stl: vertex coordinates beyond the limit"):
        read_scene(path)


def test_deeply_nested_json_is_an_input_error(tmp_path: Path) -> None:
    path = tmp_path / "scene.json"
    path.write_text('{"bodies": ' + "[" * 100_000 + "]" * 100_000 + "}")
    with pytest.raises(InputError, match=r"not readable JSON \(nested too deeply\)"):
        read_scene(path)
