"""scene.json: the one reader (collision, planner, benchmarks, render) and its writer."""

from __future__ import annotations

import hashlib
import json
import tempfile
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry.errors import InputError
from geometry.formats.scene_json import (
    BodyRecord,
    SceneBody,
    is_up_to_date,
    read_scene,
    scene_json_text,
    write_scene_json,
)
from tests.geometry.formats.strategies import pose_arrays


def test_read_scene_keeps_the_stored_meshes(sm465_scene: Path):
    data = json.loads(sm465_scene.read_text())
    scene = read_scene(sm465_scene)
    assert scene.path == sm465_scene and scene.data == data
    assert scene.names == [b["name"] for b in data["bodies"]]
    for body, record in zip(scene.bodies, data["bodies"], strict=True):
        assert isinstance(body, SceneBody)
        stored = trimesh.load(sm465_scene.parent / record["mesh"], process=False)
        np.testing.assert_array_equal(body.mesh.vertices, stored.vertices)  # nothing merged
        np.testing.assert_array_equal(body.mesh.faces, stored.faces)
        assert len(body.mesh.faces) == record["triangles"]
        np.testing.assert_array_equal(body.placement, record["placement"])
        assert body.color == tuple(record["color"])
        assert body.face_colors_path == sm465_scene.parent / record["face_colors"]
        assert body.face_colors is None  # only read when asked for
    for body in read_scene(sm465_scene, with_face_colors=True).bodies:
        assert body.face_colors is not None and body.face_colors.dtype == np.uint8
        assert body.face_colors.shape == (len(body.mesh.faces), 4)


def _tiny_scene(folder: Path, **changes) -> Path:
    """A one-body scene (a 2 mm cube with face colours) with ``changes`` to that body."""
    (folder / "meshes").mkdir(parents=True, exist_ok=True)
    cube_mesh = trimesh.creation.box((2.0, 2.0, 2.0))
    cube_mesh.export(folder / "meshes" / "cube.stl")
    np.save(folder / "meshes" / "cube.colors.npy", np.full((12, 4), 200, dtype=np.uint8))
    body = {
        "name": "cube",
        "mesh": "meshes/cube.stl",
        "face_colors": "meshes/cube.colors.npy",
        "placement": [[0, -1, 0, 5], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
        "color": [0.2, 0.4, 0.6, 1.0],
    }
    body.update(changes)
    body = {k: v for k, v in body.items() if v is not ...}  # ``key=...`` drops a key
    path = folder / "scene.json"
    path.write_text(json.dumps({"format": "scene/1", "bodies": [body]}))
    return path


def _error(path: Path, **kwargs) -> str:
    with pytest.raises(InputError) as info:
        read_scene(path, **kwargs)
    return str(info.value)


def test_tiny_scene_reads_and_colour_defaults(tmp_path: Path):
    (body,) = read_scene(_tiny_scene(tmp_path), with_face_colors=True).bodies
    assert body.name == "cube" and len(body.mesh.faces) == 12
    assert body.placement[0, 3] == 5 and body.color == (0.2, 0.4, 0.6, 1.0)
    assert body.face_colors is not None and body.face_colors.shape == (12, 4)
    (body,) = read_scene(_tiny_scene(tmp_path, color=[1, 0, 0], face_colors=...)).bodies
    assert body.color == (1.0, 0.0, 0.0, 1.0)  # RGB: opaque
    assert body.face_colors_path is None and body.face_colors is None
    (body,) = read_scene(_tiny_scene(tmp_path, color=...)).bodies
    assert body.color == (0.7, 0.7, 0.7, 1.0)


def test_missing_and_unreadable_scene_file(tmp_path: Path):
    missing = tmp_path / "nope" / "scene.json"
    assert _error(missing) == f"{missing}: scene file not found"
    bad = tmp_path / "scene.json"
    bad.write_text("{not json")
    assert _error(bad).startswith(f"{bad}: not readable JSON (")
    bad.write_text("[1, 2]")
    assert _error(bad) == f"{bad}: top level is not a JSON object"


@pytest.mark.parametrize(
    ("document", "message"),
    [
        ({"format": "scene/2", "bodies": []}, "format 'scene/2', expected 'scene/1'"),
        ({"format": "scene/1"}, "key 'bodies' missing or not a list"),
        ({"format": "scene/1", "bodies": {"a": 1}}, "key 'bodies' missing or not a list"),
        ({"format": "scene/1", "bodies": []}, "'bodies' is empty"),
        ({"format": "scene/1", "bodies": [7]}, "bodies[0] is not an object"),
    ],
)
def test_malformed_scene_document(tmp_path: Path, document: dict, message: str):
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(document))
    assert _error(path) == f"{path}: {message}"


NOT_RIGID = "'placement' is not a rigid transform"


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"mesh": ...}, "bodies[0]: key 'mesh' missing"),
        ({"name": ...}, "bodies[0]: key 'name' missing"),
        ({"placement": ...}, "bodies[0]: key 'placement' missing"),
        ({"name": ""}, "bodies[0]: 'name' '' is not a non-empty string"),
        ({"name": 3}, "bodies[0]: 'name' 3 is not a non-empty string"),
        ({"mesh": 5}, "bodies[0] ('cube'): 'mesh' 5 is not a file path"),
        ({"face_colors": ["x"]}, "bodies[0] ('cube'): 'face_colors' ['x'] is not a file path"),
        ({"placement": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}, "'placement' is not a 4x4 number"),
        ({"placement": "identity"}, "'placement' is not a 4x4 number matrix"),
        ({"placement": [[1, 0, 0, "5"], *np.eye(4)[1:].tolist()]}, "is not a 4x4 number"),
        ({"placement": [[1, 0, 0, float("nan")], *np.eye(4)[1:].tolist()]}, "not a finite 4x4"),
        ({"placement": (2 * np.eye(4)).tolist()}, NOT_RIGID),  # a scale
        ({"placement": np.diag([1.0, 1, -1, 1]).tolist()}, NOT_RIGID),  # a mirror
        ({"placement": [*np.eye(4)[:3].tolist(), [0, 0, 1, 1]]}, NOT_RIGID),  # projective
        ({"color": [0.5, 0.5]}, "bodies[0] ('cube'): 'color' [0.5, 0.5] is not RGBA floats 0..1"),
        ({"color": [0.5, 0.5, 2.0, 1.0]}, "'color' [0.5, 0.5, 2.0, 1.0] is not RGBA floats 0..1"),
        ({"color": "red"}, "'color' 'red' is not RGBA floats 0..1"),
        ({"color": [0.5, 0.5, 0.5, True]}, "is not RGBA floats 0..1"),
    ],
)
def test_malformed_body_entry_names_the_scene(tmp_path: Path, changes: dict, message: str):
    path = _tiny_scene(tmp_path, **changes)
    text = _error(path)
    assert text.startswith(f"{path}: bodies[0]") and message in text, text


def test_non_rigid_placement_is_refused_before_any_mesh_is_read(tmp_path: Path):
    path = _tiny_scene(tmp_path, placement=(2 * np.eye(4)).tolist())
    (tmp_path / "meshes" / "cube.stl").unlink()
    assert _error(path) == f"{path}: bodies[0] ('cube'): {NOT_RIGID} (rotation + translation)"


def test_duplicate_body_name(tmp_path: Path):
    path = _tiny_scene(tmp_path)
    data = json.loads(path.read_text())
    data["bodies"].append(dict(data["bodies"][0]))
    path.write_text(json.dumps(data))
    assert _error(path) == f"{path}: bodies[1] ('cube'): name 'cube' is already used by bodies[0]"


def test_missing_and_bad_stl_names_the_stl(tmp_path: Path):
    path = _tiny_scene(tmp_path)
    stl = tmp_path / "meshes" / "cube.stl"
    stl.unlink()
    assert _error(path) == f"{stl}: mesh file not found (body 'cube' of {path})"
    stl.write_bytes(b"")
    assert _error(path).startswith(f"{stl}: ")
    stl.write_bytes(b"solid x\nthis is not an stl\n")
    assert _error(path).startswith(f"{stl}: ")


def test_face_colours_are_checked_only_when_read(tmp_path: Path):
    path = _tiny_scene(tmp_path)
    npy = tmp_path / "meshes" / "cube.colors.npy"
    np.save(npy, np.zeros((3, 4), dtype=np.uint8))
    assert _error(path, with_face_colors=True) == f"{npy}: shape (3, 4), expected (12, 4)"
    assert read_scene(path).bodies[0].face_colors is None  # collision never reads them
    np.save(npy, np.zeros((12, 4), dtype=np.float64))
    assert _error(path, with_face_colors=True) == f"{npy}: dtype float64, expected uint8"
    npy.write_bytes(b"not an array")
    assert _error(path, with_face_colors=True).startswith(f"{npy}: not a readable .npy array (")
    npy.unlink()
    assert (
        _error(path, with_face_colors=True)
        == f"{npy}: face colours file not found (body 'cube' of {path})"
    )


# ---- writing -------------------------------------------------------------------------


def _written_scene(folder: Path) -> tuple[Path, list[BodyRecord]]:
    """Two cubes written with the format's writer (the test fixtures' way to make scenes)."""
    (folder / "meshes").mkdir(parents=True, exist_ok=True)
    records = []
    for k, name in enumerate(("a", "b")):
        mesh = trimesh.creation.box((1.0 + k, 2.0, 3.0))
        mesh.export(folder / "meshes" / f"{name}.stl")
        np.save(folder / "meshes" / f"{name}.colors.npy", np.full((12, 4), 9, dtype=np.uint8))
        placement = np.eye(4)
        placement[:3, 3] = (10.0 * k, -2.5, 1e-3)
        records.append(
            BodyRecord(
                name=name,
                mesh=f"meshes/{name}.stl",
                face_colors=f"meshes/{name}.colors.npy",
                placement=placement,
                color=(0.1, 0.2, 0.3 + 0.1 * k, 1.0),
                triangles=12,
                volume=float(mesh.volume),
                pieces=1,
                sha256=hashlib.sha256((folder / "meshes" / f"{name}.stl").read_bytes()).hexdigest(),
            )
        )
    path = write_scene_json(folder / "scene.json", records, "tests", "digest")
    return path, records


def test_written_scene_reads_back(tmp_path: Path):
    path, records = _written_scene(tmp_path)
    scene = read_scene(path, with_face_colors=True)
    assert scene.names == ["a", "b"]
    assert scene.data["format"] == "scene/1" and scene.data["source"] == "tests"
    for body, record in zip(scene.bodies, records, strict=True):
        assert np.array_equal(body.placement, record.placement)
        assert body.color == record.color
        assert body.face_colors is not None and len(body.face_colors) == record.triangles
        assert scene.data["bodies"][scene.names.index(body.name)] == record.to_json()
    # lists of numbers stay on one line, and the text is the writer's exactly
    text = path.read_text()
    assert '"color": [0.1, 0.2, 0.3, 1.0]' in text
    assert text == scene_json_text(json.loads(text))


def test_up_to_date_needs_the_digest_and_every_mesh_hash(tmp_path: Path):
    path, _ = _written_scene(tmp_path)
    assert is_up_to_date(path, "digest")
    assert not is_up_to_date(path, "other")
    (tmp_path / "meshes" / "b.stl").write_bytes(b"changed")
    assert not is_up_to_date(path, "digest")
    assert not is_up_to_date(tmp_path / "none.json", "digest")


def test_the_writer_refuses_nan(tmp_path: Path):
    with pytest.raises(ValueError):
        scene_json_text({"bodies": [{"volume": float("nan")}]})


_rgba = st.tuples(*[st.floats(0.0, 1.0, allow_nan=False)] * 4)


@settings(max_examples=30)
@given(
    st.lists(st.tuples(pose_arrays(min_rows=1, max_rows=1), _rgba), min_size=1, max_size=4),
    st.text(min_size=1, max_size=20),
)
def test_any_placements_and_colours_round_trip_exactly(
    bodies: list[tuple[np.ndarray, tuple[float, ...]]], source: str
) -> None:
    """Every rigid placement (from any pose) and RGBA colour reads back bit for bit."""
    from geometry.pose import pose_to_matrix

    mesh = trimesh.creation.box(extents=(1.0, 2.0, 3.0))
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        mesh.export(folder / "m.stl")
        digest = hashlib.sha256((folder / "m.stl").read_bytes()).hexdigest()  # it is checked
        records = [
            BodyRecord(
                name=f"b{i}",
                mesh="m.stl",
                face_colors=None,
                placement=pose_to_matrix(pose[0]),
                color=color,
                triangles=len(mesh.faces),
                volume=float(mesh.volume),
                pieces=1,
                sha256=digest,
            )
            for i, (pose, color) in enumerate(bodies)
        ]
        scene = read_scene(write_scene_json(folder / "scene.json", records, source, "1" * 64))
        assert scene.data["source"] == source and scene.names == [r.name for r in records]
        for body, record in zip(scene.bodies, records, strict=True):
            np.testing.assert_array_equal(body.placement, record.placement)
            assert tuple(body.color) == record.color
