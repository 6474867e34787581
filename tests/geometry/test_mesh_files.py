"""Mesh files loaded with OMPL.app's (assimp's) conventions: formats, COLLADA up axis,
unit and lines, the vertex mean, errors; and the shared problems against assimp itself."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import collada
import numpy as np
import pytest
import trimesh

from geometry import mesh_files
from geometry.errors import InputError
from geometry.mesh_files import MESH_SUFFIXES, UP_AXIS_TO_Y, load_mesh_file
from tests.omplapp_data import PROBLEMS, suite_file


def _box() -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=(2.0, 3.0, 4.0))
    box.apply_translation((1.0, 2.0, 3.0))
    return box


def _soup() -> trimesh.Trimesh:
    """An icosphere as an open triangle soup (every corner its own vertex), one face off."""
    ico = trimesh.creation.icosphere(subdivisions=1, radius=2.0)
    corners = ico.vertices[ico.faces[1:]].reshape(-1, 3)
    return trimesh.Trimesh(corners, np.arange(len(corners)).reshape(-1, 3), process=False)


def _dae(
    path: Path, up: str = "Z_UP", unit: float | None = None, lines: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Write a COLLADA file: one triangle and (optionally) one line, in a node translated
    by (10, 0, 0); return (positions, line corner indices)."""
    doc = collada.Collada()
    doc.assetInfo.upaxis = up
    if unit is not None:
        doc.assetInfo.unitmeter = unit
        doc.assetInfo.unitname = "unit"  # pycollada writes <unit> only with a name
    doc.assetInfo.save()
    pos = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [5.0, 5.0, 5.0]])
    src = collada.source.FloatSource("pos", pos.reshape(-1), ("X", "Y", "Z"))
    geom = collada.geometry.Geometry(doc, "g", "g", [src])
    inputs = collada.source.InputList()
    inputs.addInput(0, "VERTEX", "#pos")
    geom.primitives.append(geom.createTriangleSet(np.array([0, 1, 2]), inputs, "m"))
    line = np.array([2, 3])
    if lines:
        geom.primitives.append(geom.createLineSet(line.copy(), inputs, "m"))
    doc.geometries.append(geom)
    node = collada.scene.Node(
        "n",
        children=[collada.scene.GeometryNode(geom, [])],
        transforms=[collada.scene.TranslateTransform(10.0, 0.0, 0.0)],
    )
    doc.scenes.append(collada.scene.Scene("s", [node]))
    doc.scene = doc.scenes[0]
    doc.write(str(path))
    return pos, line


@pytest.mark.parametrize("suffix", MESH_SUFFIXES)
def test_every_format_loads_closed_meshes_and_open_soups(tmp_path: Path, suffix: str) -> None:
    box, soup = _box(), _soup()
    box.export(tmp_path / f"box{suffix}")
    soup.export(tmp_path / f"soup{suffix}")
    closed, opened = (
        load_mesh_file(tmp_path / f"box{suffix}"),
        load_mesh_file(tmp_path / f"soup{suffix}"),
    )
    assert len(closed.mesh.faces) == 12 and closed.is_watertight
    np.testing.assert_allclose(closed.mesh.bounds, box.bounds, atol=1e-6)
    np.testing.assert_allclose(closed.vertex_mean, box.vertices.mean(axis=0), atol=1e-6)
    assert len(opened.mesh.faces) == len(soup.faces) == 79
    assert not opened.is_watertight  # one face missing: open, accepted as it is
    # corners at one position on differently oriented faces stay apart (assimp's join)
    assert opened.vertex_count == 3 * 79


def test_collada_z_up_is_turned_to_y_up_like_assimp(tmp_path: Path) -> None:
    pos, _ = _dae(tmp_path / "z.dae", up="Z_UP", lines=False)
    loaded = load_mesh_file(tmp_path / "z.dae")
    placed = pos[:3] + [10.0, 0.0, 0.0]
    expected = placed @ UP_AXIS_TO_Y["Z_UP"].T  # (x, y, z) -> (x, z, -y)
    np.testing.assert_allclose(expected[:, 1], placed[:, 2])
    np.testing.assert_allclose(expected[:, 2], -placed[:, 1])
    np.testing.assert_allclose(loaded.mesh.bounds, [expected.min(0), expected.max(0)])


def test_collada_x_up_and_unit_scale(tmp_path: Path) -> None:
    pos, _ = _dae(tmp_path / "x.dae", up="X_UP", unit=0.001, lines=False)
    loaded = load_mesh_file(tmp_path / "x.dae")
    placed = (pos[:3] + [10.0, 0.0, 0.0]) @ UP_AXIS_TO_Y["X_UP"].T * 0.001
    np.testing.assert_allclose(loaded.mesh.bounds, [placed.min(0), placed.max(0)], atol=1e-12)


def test_collada_lines_count_in_the_vertex_mean_but_are_no_triangles(tmp_path: Path) -> None:
    pos, line = _dae(tmp_path / "l.dae", up="Y_UP", lines=True)
    loaded = load_mesh_file(tmp_path / "l.dae")
    assert len(loaded.mesh.faces) == 1
    assert loaded.mesh_count == 2
    corners = np.vstack([pos[:3], pos[line]]) + [10.0, 0.0, 0.0]
    assert loaded.vertex_count == 5
    np.testing.assert_allclose(loaded.vertex_mean, corners.mean(axis=0))


def test_trimesh_alone_ignores_the_up_axis(tmp_path: Path) -> None:
    """Why COLLADA is read with pycollada here: trimesh keeps the file's Z-up frame."""
    _dae(tmp_path / "z.dae", up="Z_UP", lines=False)
    ours = load_mesh_file(tmp_path / "z.dae").mesh.bounds
    theirs = trimesh.load(tmp_path / "z.dae", force="mesh").bounds
    assert not np.allclose(ours, theirs)


@pytest.mark.parametrize(
    ("name", "content", "needle"),
    [
        ("a.xyz", b"", "unknown mesh format '.xyz'"),
        ("missing.stl", None, "mesh file not found"),
        ("bad.dae", b"<COLLADA><not closed", "cannot read mesh"),
        ("bad.off", b"OFF\n3 1 0\n0 0 0\n1 zz 0\n", "cannot read mesh"),
    ],
)
def test_bad_mesh_files_give_one_located_line(
    tmp_path: Path, name: str, content: bytes | None, needle: str
) -> None:
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(InputError) as err:
        load_mesh_file(path)
    message = str(err.value)
    assert needle in message and str(path) in message and "\n" not in message


def _tri_file(path: Path, corner: str) -> Path:
    """A one-triangle file of ``path``'s format with ``corner`` (text) as its first vertex."""
    if path.suffix == ".obj":
        path.write_text(f"v {corner}\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    else:
        path.write_text(f"OFF\n3 1 0\n{corner}\n1 0 0\n0 1 0\n3 0 1 2\n")
    return path


@pytest.mark.parametrize("suffix", [".off", ".obj"])
@pytest.mark.parametrize(
    ("corner", "needle"),
    [
        ("nan 0 0", "a vertex is not finite: [nan, 0, 0]"),
        ("0 inf 0", "a vertex is not finite"),
        ("0 0 1e300", "vertex [0, 0, 1e+300] lies beyond ±1e+06"),
        ("-1000001 0 0", "beyond ±1e+06 on an axis"),
    ],
)
def test_vertices_must_be_finite_and_within_the_coordinate_bound(
    tmp_path: Path, suffix: str, corner: str, needle: str
) -> None:
    path = _tri_file(tmp_path / f"t{suffix}", corner)
    with pytest.raises(InputError) as err:
        load_mesh_file(path)
    message = str(err.value)
    assert message.startswith(f"{path}: ") and needle in message and "\n" not in message
    assert load_mesh_file(_tri_file(tmp_path / f"ok{suffix}", "-1000000 0 0")).mesh.faces.shape == (
        1,
        3,
    )


def test_stl_with_a_nan_vertex_is_refused(tmp_path: Path) -> None:
    mesh = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], process=False)
    data = bytearray(trimesh.exchange.stl.export_stl(mesh))
    data[84 + 12 : 84 + 16] = np.float32(np.nan).tobytes()  # the first vertex's x
    path = tmp_path / "nan.stl"
    path.write_bytes(bytes(data))
    with pytest.raises(InputError, match="a vertex is not finite"):
        load_mesh_file(path)


def test_size_and_triangle_limits(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import geometry.mesh_files as mf

    path = tmp_path / "box.stl"
    _box().export(path)
    monkeypatch.setattr(mf, "MAX_MESH_TRIANGLES", 11)
    with pytest.raises(InputError, match=r"12 triangles, more than a mesh file may have \(11"):
        load_mesh_file(path)
    monkeypatch.setattr(mf, "MAX_MESH_TRIANGLES", 12)
    assert len(load_mesh_file(path).mesh.faces) == 12
    monkeypatch.setattr(mf, "MAX_MESH_BYTES", path.stat().st_size - 1)
    with pytest.raises(InputError, match="bytes, more than a mesh file may have"):
        load_mesh_file(path)


def _assimp(runner: Path, paths: list[Path]) -> list[dict]:
    out = subprocess.run(
        [str(runner), "--describe", *map(str, paths)],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    return [json.loads(line) for line in out.stdout.splitlines()]


def test_small_files_match_assimp_with_omplapps_flags(tmp_path: Path) -> None:
    """Vertex count, vertex mean and triangle box of every format as assimp loads them."""
    from tests.omplapp_data import runner_binary

    runner = runner_binary()
    paths = []
    for suffix in MESH_SUFFIXES:
        for name, mesh in (("box", _box()), ("soup", _soup())):
            paths.append(tmp_path / f"{name}{suffix}")
            mesh.export(paths[-1])
    _dae(tmp_path / "lines.dae", up="Z_UP", unit=0.5)
    paths.append(tmp_path / "lines.dae")
    for facts in _assimp(runner, paths):
        ours = load_mesh_file(facts["path"])
        assert ours.vertex_count == facts["vertices"], facts["path"]
        assert len(ours.mesh.faces) == facts["triangles"], facts["path"]
        np.testing.assert_allclose(ours.vertex_mean, facts["vertex_mean"], atol=1e-6)
        np.testing.assert_allclose(ours.mesh.bounds[0], facts["triangle_min"], atol=1e-6)
        np.testing.assert_allclose(ours.mesh.bounds[1], facts["triangle_max"], atol=1e-6)


def test_shared_meshes_match_assimp_with_omplapps_flags() -> None:
    """All twelve OMPL.app meshes: same vertex count (JoinIdenticalVertices within 1e-5),
    mesh count and triangles; mean and box within assimp's float32 rounding."""
    from tests.omplapp_data import runner_binary

    paths = [suite_file(f"{p}_{part}.dae") for p in PROBLEMS for part in ("robot", "env")]
    for facts in _assimp(runner_binary(), paths):
        ours = load_mesh_file(facts["path"])
        assert (ours.vertex_count, ours.mesh_count, len(ours.mesh.faces)) == (
            facts["vertices"],
            facts["meshes"],
            facts["triangles"],
        ), facts["path"]
        np.testing.assert_allclose(ours.vertex_mean, facts["vertex_mean"], atol=1e-4)
        np.testing.assert_allclose(ours.mesh.bounds[0], facts["triangle_min"], atol=1e-4)
        np.testing.assert_allclose(ours.mesh.bounds[1], facts["triangle_max"], atol=1e-4)


def _joined_reference(corners: np.ndarray, attributes: np.ndarray) -> np.ndarray:
    """assimp's JoinIdenticalVertices one corner at a time (the rule of
    ``mesh_files._joined_positions``, written plainly)."""
    pos32 = corners.astype(np.float32)
    attr32 = attributes.astype(np.float32).reshape(len(pos32), -1)
    eps2 = np.float32(mesh_files.JOIN_EPSILON) * np.float32(mesh_files.JOIN_EPSILON)
    kept: dict[tuple[float, ...], list[np.ndarray]] = {}
    keep = np.zeros(len(pos32), dtype=bool)
    for i in range(len(pos32)):
        seen = kept.setdefault(tuple(float(x) + 0.0 for x in pos32[i]), [])  # -0.0 is 0.0
        a = attr32[i]
        if any(float(np.sum((a - b) * (a - b), dtype=np.float32)) <= eps2 for b in seen):
            continue
        seen.append(a)
        keep[i] = True
    return corners[keep]


@pytest.mark.parametrize("seed", range(40))
def test_joined_vertices_match_the_one_by_one_rule(seed: int) -> None:
    """The array-wise join keeps the corners the one-by-one rule keeps: exact repeats,
    -0.0 beside 0.0, attributes just inside and just outside the tolerance (chains of
    them), NaN and inf attributes, several attribute widths and none."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 300))
    width = int(rng.choice([0, 2, 3, 5, 8, 9]))
    corners = rng.integers(0, max(1, n // 4), (n, 3)).astype(np.float64) * 0.1
    corners[rng.random(n) < 0.1] *= -0.0  # -0.0 positions are the same position
    attributes = rng.choice([0.0, -0.0, 1.0, 0.5], (n, width))
    nudged = rng.random((n, width)) < 0.3
    attributes += nudged * rng.choice([0.0, 3e-6, -7e-6, 9.9e-6, 1.1e-5, 2e-5], (n, width))
    if width and seed % 4 == 0:
        attributes[rng.integers(0, n, 3)] = rng.choice([np.nan, np.inf, -np.inf], (3, width))
    ours = mesh_files._joined_positions(corners, attributes)
    assert np.array_equal(ours, _joined_reference(corners, attributes))
