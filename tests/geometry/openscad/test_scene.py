"""Bodies of an assembly, scene.json writing, the up-to-date skip and atomic output."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh

from geometry.errors import InputError
from geometry.formats.scene_json import read_scene
from geometry.openscad import csg
from geometry.openscad.scene import (
    SceneUpdate,
    build_bodies,
    build_scene,
    extract_bodies,
    update_scene,
)
from tests.conftest import SCAD_DIR
from tests.geometry.openscad.data import sm465_csg as S

RED = (1.0, 0.0, 0.0, 1.0)
BODY_KEYS = {
    "name",
    "mesh",
    "face_colors",
    "placement",
    "color",
    "triangles",
    "volume",
    "pieces",
    "sha256",
}


def module(name: str, *children: csg.Node) -> csg.Group:
    return csg.Group(children, module=name)


def cube(size: float = 1.0) -> csg.Cube:
    return csg.Cube((size, size, size))


# ---- extraction ----------------------------------------------------------------------


def test_sm465_bodies_names_placements():
    bodies = extract_bodies(S.assembled())
    assert [b.name for b in bodies] == [
        "primary_shaft_assembly",
        "secondary_shaft_assembly",
        "case",
    ]
    main, counter, case = bodies
    want = S.translate((-85, 0, 227.5)).matrix
    assert np.allclose(main.placement, np.asarray(want) @ S.rotation((0, 90, 0)))
    assert np.allclose(counter.placement[:3, 3], (165, 0, 112.5))
    assert np.allclose(counter.placement[:3, :3] @ (0, 0, 1), (-1, 0, 0))
    assert np.allclose(case.placement, np.eye(4))
    assert main.node.module == "primary_shaft_assembly"  # local frame: the module itself


def test_single_top_level_instance_is_unwrapped():
    top = module("assembly", S.translate((1, 2, 3), module("a", cube())), module("b", cube()))
    bodies = extract_bodies([csg.Empty(), top])
    assert [b.name for b in bodies] == ["a", "b"]
    assert np.allclose(bodies[0].placement[:3, 3], (1, 2, 3))


def test_duplicate_names_and_unnamed_bodies():
    nodes = [
        module("gear", cube()),
        S.translate((5, 0, 0), module("gear", cube())),
        module("gear", cube()),
        S.translate((9, 0, 0), cube()),
    ]
    assert [b.name for b in extract_bodies(nodes)] == ["gear", "gear_2", "gear_3", "body"]


def test_first_module_names_a_compound_body():
    nodes = [csg.Boolean("difference", (module("plate", cube(3)), module("bore", cube())))]
    (body,) = extract_bodies(nodes)
    assert body.name == "plate" and np.allclose(body.placement, np.eye(4))


def test_colour_and_transforms_above_the_module():
    rot = S.rotate((0, 0, 90), module("part", cube()))
    nodes = [S.translate((0, 0, 5), csg.Color(RED, (rot,))), module("other", cube())]
    body = extract_bodies(nodes)[0]
    assert body.color == RED
    assert np.allclose(
        body.placement, np.asarray(S.translate((0, 0, 5)).matrix) @ S.rotation((0, 0, 90))
    )
    built = build_bodies(nodes, "x.scad")[0]
    assert built.color == RED
    assert {tuple(c) for c in built.mesh.face_colors} == {(255, 0, 0, 255)}


def test_empty_and_2d_bodies_are_errors():
    empty = module("hole", csg.Boolean("difference", (cube(1), csg.Cube((3, 3, 3), center=True))))
    with pytest.raises(InputError, match=r"x\.scad: body 'hole' is empty"):
        build_bodies([module("ok", cube()), empty], "x.scad")
    flat = module("sheet", csg.Square((2.0, 2.0)))
    with pytest.raises(InputError, match=r"x\.scad: body 'sheet' is 2D, not a solid"):
        build_bodies([module("ok", cube()), flat], "x.scad")
    with pytest.raises(InputError, match="no bodies"):
        build_bodies([csg.Empty()], "x.scad")


def test_body_errors_name_the_top_level_child(tmp_path: Path):
    """From a file, the error points at the body's top-level statement (file:line:col)."""
    scad = tmp_path / "flat.scad"
    scad.write_text(
        "module ok() cube(1);\nok();\nmodule sheet() square(5);\n  translate([9, 0, 0]) sheet();\n"
    )
    with pytest.raises(InputError) as err:
        build_scene(scad, tmp_path / "out")
    assert str(err.value) == f"{scad}:4:3: body 'sheet' is 2D, not a solid"
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("children", "pieces", "volume"),
    [
        ((cube(), S.translate((5, 0, 0), cube())), 2, 2.0),  # apart
        ((cube(), S.translate((1, 1, 0), cube())), 2, 2.0),  # touching along an edge
        ((cube(), S.translate((1, 1, 1), cube())), 2, 2.0),  # touching at a corner
        ((cube(), S.translate((1, 0, 0), cube())), 1, 2.0),  # sharing a face: one solid
        ((csg.Boolean("difference", (cube(4), S.translate((1, 1, 1), cube(2)))),), 1, 56.0),
        (
            (  # a hollow cube with a loose cube in its cavity, and a third cube apart
                csg.Boolean("difference", (cube(4), S.translate((1, 1, 1), cube(2)))),
                S.translate((1.5, 1.5, 1.5), cube(1)),
                S.translate((10, 0, 0), cube(1)),
            ),
            3,
            58.0,
        ),
    ],
)
def test_disjoint_pieces_make_one_body(children: tuple, pieces: int, volume: float):
    """A body of several disjoint solids is one body: one closed mesh holding every piece."""
    built, _ = build_bodies([module("part", *children), module("ok", cube())], "x.scad")
    assert built.pieces == pieces
    assert built.volume == pytest.approx(volume, rel=1e-12)
    mesh = trimesh.Trimesh(built.mesh.vertices, built.mesh.triangles, process=False)
    assert mesh.volume == pytest.approx(volume, rel=1e-12)
    assert len(mesh.split(only_watertight=False)) >= pieces
    assert len(built.mesh.face_colors) == len(built.mesh.triangles)


def test_a_scene_of_several_piece_bodies(tmp_path: Path):
    """make meshes writes one STL per body holding all its pieces, and their count."""
    scad = tmp_path / "lugs.scad"
    scad.write_text(
        "module lugs() for (i = [0:2]) rotate([0, 0, 120 * i]) translate([20, 0, 0])"
        " cylinder(r = 4, h = 6, $fn = 16);\n"
        "module bracket() { cube([30, 4, 20]); translate([0, 16, 0]) cube([30, 4, 20]); }\n"
        "lugs();\ntranslate([0, 60, 0]) rotate([0, 0, 30]) bracket();\n"
    )
    scene = read_scene(build_scene(scad, tmp_path / "out"))
    records = {b["name"]: b for b in scene.data["bodies"]}
    assert {n: r["pieces"] for n, r in records.items()} == {"lugs": 3, "bracket": 2}
    assert records["bracket"]["volume"] == pytest.approx(2 * 30 * 4 * 20, rel=1e-12)
    for body in scene.bodies:
        mesh = body.mesh.copy()
        mesh.merge_vertices()
        assert mesh.is_watertight and mesh.is_winding_consistent
        assert len(mesh.split()) == records[body.name]["pieces"]
        assert mesh.volume == pytest.approx(records[body.name]["volume"], rel=1e-6)


# ---- the written scene -------------------------------------------------------------


def test_scene_json_format(sm465_scene: Path):
    data = json.loads(sm465_scene.read_text())
    assert set(data) == {"format", "source", "inputs_sha256", "bodies"}
    assert data["format"] == "scene/1"
    assert data["source"].endswith("sm465_assembled.scad")
    assert len(data["inputs_sha256"]) == 64
    assert [b["name"] for b in data["bodies"]] == [
        "primary_shaft_assembly",
        "secondary_shaft_assembly",
        "case",
    ]
    for b in data["bodies"]:
        assert set(b) == BODY_KEYS
        assert b["mesh"] == f"meshes/{b['name']}.stl"
        assert b["face_colors"] == f"meshes/{b['name']}.colors.npy"
        assert np.asarray(b["placement"]).shape == (4, 4)
        assert len(b["color"]) == 4
    assert read_scene(sm465_scene).data == data


@pytest.mark.parametrize("index", [0, 1, 2])
def test_scene_meshes_match_their_records(sm465_scene: Path, index: int):
    body = json.loads(sm465_scene.read_text())["bodies"][index]
    stl = sm465_scene.parent / body["mesh"]
    assert hashlib.sha256(stl.read_bytes()).hexdigest() == body["sha256"]
    mesh = trimesh.load(stl, process=False)
    assert len(mesh.faces) == body["triangles"]
    colors = np.load(sm465_scene.parent / body["face_colors"])
    assert colors.dtype == np.uint8 and colors.shape == (body["triangles"], 4)
    assert mesh.volume == pytest.approx(body["volume"], rel=1e-6)  # STL is float32
    merged = trimesh.load(stl)
    assert merged.is_watertight and merged.is_winding_consistent
    assert len(merged.split(only_watertight=False)) == 1


def test_scene_colours(sm465_scene: Path):
    data = {b["name"]: b for b in json.loads(sm465_scene.read_text())["bodies"]}
    assert data["case"]["color"] == pytest.approx([0.5, 0.5, 1.0, 0.45])
    main = {
        tuple(int(x) for x in c)
        for c in np.load(sm465_scene.parent / data["primary_shaft_assembly"]["face_colors"])
    }
    gray, gear, collar, ring = (
        (128, 128, 128, 255),
        (255, 255, 255, 242),
        (153, 153, 204, 217),
        (196, 186, 33, 255),
    )
    assert main == {gray, gear, collar, ring}
    counter = np.load(sm465_scene.parent / data["secondary_shaft_assembly"]["face_colors"])
    assert {tuple(int(x) for x in c) for c in counter} == {gray, gear}
    case = np.load(sm465_scene.parent / data["case"]["face_colors"])
    assert {tuple(int(x) for x in c) for c in case} == {(128, 128, 255, 115)}


# ---- up to date, rebuilds, atomicity ----------------------------------------------------


@pytest.fixture()
def scad_copy(tmp_path: Path) -> Path:
    """A private copy of scad/ to edit."""
    dst = tmp_path / "scad"
    shutil.copytree(SCAD_DIR, dst)
    return dst


def _mtimes(out: Path) -> dict[str, int]:
    return {str(p.relative_to(out)): p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}


def test_up_to_date_skips_and_changes_rebuild(scad_copy: Path, tmp_path: Path, capsys):
    out = tmp_path / "out"
    scene = build_scene(scad_copy / "sm465_assembled.scad", out)
    before = _mtimes(out)
    assert sorted(before) == sorted(
        ["scene.json"]
        + [
            f"meshes/{n}{ext}"
            for n in ("case", "primary_shaft_assembly", "secondary_shaft_assembly")
            for ext in (".stl", ".colors.npy")
        ]
    )
    capsys.readouterr()
    assert update_scene(scad_copy / "sm465_assembled.scad", out) == SceneUpdate(scene, True)
    assert build_scene(scad_copy / "sm465_assembled.scad", out) == scene
    assert capsys.readouterr().out == ""  # a library reports, it does not print
    assert _mtimes(out) == before
    # a tampered mesh is rebuilt
    (out / "meshes" / "case.stl").write_bytes(b"junk")
    assert not update_scene(scad_copy / "sm465_assembled.scad", out).up_to_date
    assert trimesh.load(out / "meshes" / "case.stl").is_watertight
    # an edited library (an included file) is rebuilt
    lib = scad_copy / "sm465_lib.scad"
    lib.write_text(lib.read_text().replace("bore_radius = 40;", "bore_radius = 39;"))
    old = json.loads(scene.read_text())
    assert not update_scene(scad_copy / "sm465_assembled.scad", out).up_to_date
    new = json.loads(scene.read_text())
    assert new["inputs_sha256"] != old["inputs_sha256"]
    assert new["bodies"][2]["volume"] > old["bodies"][2]["volume"]


def test_error_writes_nothing(tmp_path: Path):
    scad = tmp_path / "two.scad"
    scad.write_text(
        "module a() cube(1);\n"
        "module b() difference() { cube(1); cube(3, center=true); }\n"
        "a();\nb();\n"
    )
    out = tmp_path / "out"
    with pytest.raises(InputError, match="body 'b' is empty"):
        build_scene(scad, out)
    assert not out.exists() or not any(out.rglob("*"))


def test_missing_scad_file(tmp_path: Path):
    with pytest.raises(InputError, match="not found"):
        build_scene(tmp_path / "nope.scad", tmp_path / "out")
    assert not (tmp_path / "out").exists()
