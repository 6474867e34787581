"""Scene sources: a TOML of mesh files (every format, poses, scale, colour, errors) and an
OMPL.app cfg read as bodies."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from geometry.errors import InputError
from geometry.pose import pose_to_matrix
from geometry.scene_sources import read_scene_source, source_kind
from tests.omplapp_data import suite_file

FORMATS = ("stl", "obj", "ply", "off", "3mf", "dae")


def _tetra(scale: float = 10.0) -> trimesh.Trimesh:
    """A closed tetrahedron whose vertices are easy to check after a placement."""
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float) * scale
    return trimesh.Trimesh(v, [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], process=False)


def _write(folder: Path, text: str) -> Path:
    p = folder / "scene.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("fmt", FORMATS)
def test_every_mesh_format_is_a_body(tmp_path: Path, fmt: str) -> None:
    """A body from each format: its triangles come back in place (positions to 1e-6),
    placed by position + rotation_deg (OpenSCAD's rotate: Rz . Ry . Rx)."""
    _tetra().export(tmp_path / f"t.{fmt}")
    p = _write(
        tmp_path,
        f'[[bodies]]\nname = "t"\nmesh = "t.{fmt}"\nposition = [1, 2, 3]\n'
        "rotation_deg = [0, 0, 90]\n",
    )
    (body,) = read_scene_source(p).bodies
    got = np.unique(np.round(body.mesh.vertices, 6), axis=0)
    want = np.unique(np.round(_tetra().vertices, 6), axis=0)
    np.testing.assert_allclose(got, want, atol=1e-6)
    assert len(body.mesh.faces) == 4
    np.testing.assert_allclose(body.placement[:3, 3], [1, 2, 3])
    np.testing.assert_allclose(body.placement[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-12)


def test_pose_scale_and_colour(tmp_path: Path) -> None:
    """``pose`` (x y z qw qx qy qz), ``scale`` (file units to mm) and an RGB colour."""
    _tetra(1.0).export(tmp_path / "t.stl")
    q = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0]  # 90 degrees about x
    p = _write(
        tmp_path,
        f'[[bodies]]\nname = "t"\nmesh = "t.stl"\npose = [5, 0, 0, {q[0]}, {q[1]}, 0, 0]\n'
        'scale = 25.4\ncolor = [0.1, 0.2, 0.3]\n[[bodies]]\nname = "u"\nmesh = "t.stl"\n',
    )
    t, u = read_scene_source(p).bodies
    assert t.mesh.vertices.max() == pytest.approx(25.4)
    np.testing.assert_allclose(t.placement, pose_to_matrix([5, 0, 0, *q]), atol=1e-12)
    assert t.color == (0.1, 0.2, 0.3, 1.0)
    np.testing.assert_array_equal(u.placement, np.eye(4))
    assert u.mesh.vertices.max() == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ('name = "t"\nmesh = "t.stl"\nsize = 3', "unknown key 'size'"),
        ('mesh = "t.stl"', "bodies[0].name must be a non-empty string"),
        ('name = "t"', "bodies[0].mesh must be a file name"),
        ('name = "t"\nmesh = "nope.stl"', "nope.stl"),
        ('name = "t"\nmesh = "t.stl"\nscale = 0', "bodies[0].scale must be a number > 0"),
        ('name = "t"\nmesh = "t.stl"\ncolor = [2, 0, 0]', "bodies[0].color"),
        ('name = "t"\nmesh = "t.stl"\nposition = [1, 2]', "bodies[0].position must be a list"),
        (
            'name = "t"\nmesh = "t.stl"\npose = [0, 0, 0, 1, 0, 0, 0]\nposition = [1, 2, 3]',
            "bodies[0].pose excludes position",
        ),
        ('name = "t"\nmesh = "t.stl"\npose = [0, 0, 0, 2, 0, 0, 0]', "must be unit"),
    ],
)
def test_bad_body_entries_name_the_key(tmp_path: Path, body: str, message: str) -> None:
    _tetra().export(tmp_path / "t.stl")
    with pytest.raises(InputError, match=message.replace("[", r"\[").replace("]", r"\]")):
        read_scene_source(_write(tmp_path, f"[[bodies]]\n{body}\n"))


def test_deeply_nested_scene_toml_is_a_located_error(tmp_path: Path) -> None:
    """A RecursionError in tomllib was a traceback; now one line naming the file."""
    path = _write(tmp_path, "[[bodies]]\nname = " + "[" * 2000 + "]" * 2000 + "\n")
    with pytest.raises(InputError, match="TOML nested too deeply") as e:
        read_scene_source(path)
    assert str(e.value).startswith(f"{path}: ")


@pytest.mark.parametrize(
    ("extra", "reach"),
    [
        ("scale = 1e300", "reaches 1e+301 mm"),
        ("scale = 1e6", "mm on an axis"),
        ("position = [1e6, 0, 0]", ""),
    ],
)
def test_placed_meshes_stay_within_the_coordinate_bound(
    tmp_path: Path, extra: str, reach: str
) -> None:
    _tetra().export(tmp_path / "t.stl")
    path = _write(tmp_path, f'[[bodies]]\nname = "t"\nmesh = "t.stl"\n{extra}\n')
    with pytest.raises(InputError) as e:
        read_scene_source(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}: bodies[0]: mesh 't.stl' scaled by ") and reach in msg
    assert "beyond ±1e+06 mm (check bodies[0].scale and its placement)" in msg
    assert "\n" not in msg


def test_duplicate_names_and_missing_bodies(tmp_path: Path) -> None:
    _tetra().export(tmp_path / "t.stl")
    twice = '[[bodies]]\nname = "t"\nmesh = "t.stl"\n' * 2
    with pytest.raises(InputError, match=r"bodies\[1\].name 't' is already used by bodies\[0\]"):
        read_scene_source(_write(tmp_path, twice))
    with pytest.raises(InputError, match=r"no \[\[bodies\]\]"):
        read_scene_source(_write(tmp_path, 'moving = "t"\n'))
    with pytest.raises(InputError, match="unknown scene source"):
        source_kind(tmp_path / "scene.yaml")


def test_the_scene_has_a_total_triangle_limit(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """One mesh file named by many bodies was loaded once per body until the memory ran
    out: the bodies' triangles together are limited, and the body past it is named."""
    from geometry import scene_sources

    _tetra().export(tmp_path / "t.stl")
    monkeypatch.setattr(scene_sources, "MAX_SCENE_TRIANGLES", 10)
    many = "".join(f'[[bodies]]\nname = "t{i}"\nmesh = "t.stl"\n' for i in range(5))
    with pytest.raises(InputError, match=r"bodies\[2\]: with this body the scene has 12 "):
        read_scene_source(_write(tmp_path, many))
    two = "".join(f'[[bodies]]\nname = "t{i}"\nmesh = "t.stl"\n' for i in range(2))
    assert len(read_scene_source(_write(tmp_path, two)).bodies) == 2


def test_omplapp_cfg_is_a_robot_at_its_start_and_an_environment() -> None:
    """The cfg's robot is the file's robot moved by minus OMPL.app's centre (the mean of
    its loaded vertices), placed at the start state; the environment is in place."""
    from geometry.mesh_files import load_mesh_file
    from geometry.omplapp import read_cfg

    cfg = suite_file("cubicles.cfg")
    scene = read_scene_source(cfg)
    assert [b.name for b in scene.bodies] == ["robot", "env"]
    robot, env = scene.bodies
    problem = read_cfg(cfg)
    np.testing.assert_allclose(robot.placement, pose_to_matrix(problem.start_state))
    np.testing.assert_array_equal(env.placement, np.eye(4))
    file_robot = load_mesh_file(problem.robot)
    np.testing.assert_allclose(scene.data["robot_centre"], file_robot.vertex_mean)
    np.testing.assert_allclose(
        robot.mesh.vertices + file_robot.vertex_mean, file_robot.mesh.vertices, atol=1e-9
    )
    assert source_kind(cfg) == "OMPL.app cfg"


def test_an_openscad_model_is_built_beside_it_and_read(tmp_path: Path) -> None:
    """``scene = "asm.scad"``: our interpreter builds it into build/asm/ next to it (as
    make meshes would) and the bodies are that scene.json's; read again, nothing is
    rebuilt. It was refused ("unknown scene source"): a user had to run make meshes
    first and name the scene.json."""
    scad = tmp_path / "asm.scad"
    scad.write_text(
        "module block() { difference() { cube([60, 60, 20], center = true); "
        "cylinder(h = 30, r = 10.2, center = true, $fn = 32); } }\n"
        "module peg() { translate([0, 0, 15]) cylinder(h = 50, r = 10, center = true); }\n"
        "block();\npeg();\n"
    )
    assert source_kind(scad) == "OpenSCAD model"
    scene = read_scene_source(scad)
    built = tmp_path / "build" / "asm" / "scene.json"
    assert scene.path == built and [b.name for b in scene.bodies] == ["block", "peg"]
    stamp = built.stat().st_mtime_ns
    assert [b.name for b in read_scene_source(scad).bodies] == ["block", "peg"]
    assert built.stat().st_mtime_ns == stamp  # up to date: not written again


def test_an_openscad_model_that_cannot_be_built_says_where(tmp_path: Path) -> None:
    scad = tmp_path / "asm.scad"
    scad.write_text("cube(10);\ncube([1, 2);\n")
    with pytest.raises(InputError, match=r"asm\.scad:2:\d+: syntax error"):
        read_scene_source(scad)
    scad.write_text("cube(10);\n")
    (tmp_path / "build").write_text("a file where the folder would go")
    with pytest.raises(InputError, match=r"asm\.scad: cannot write its meshes to .*build"):
        read_scene_source(scad)
