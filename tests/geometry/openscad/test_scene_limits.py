"""scene.json on hostile input: strict JSON only, non-finite and far-away placements are
located errors, one budget for evaluation and every body, 'no bodies' located."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from geometry.errors import ScadError
from geometry.openscad import csg
from geometry.openscad.limits import Budget, Limits
from geometry.openscad.scene import build_bodies, build_scene


def write(tmp_path: Path, source: str) -> Path:
    path = tmp_path / "a.scad"
    path.write_text(source)
    return path


def build_fails(tmp_path: Path, source: str) -> ScadError:
    out = tmp_path / "out"
    with pytest.raises(ScadError) as info:
        build_scene(write(tmp_path, source), out)
    assert not out.exists() or not any(out.rglob("*")), "nothing is written on an error"
    return info.value


def test_non_finite_translation_is_located_not_written(tmp_path: Path) -> None:
    """It exited 0 with NaN and Infinity in scene.json."""
    err = build_fails(tmp_path, "cube(2);\ntranslate([0, 1/0, 0]) cube(1);\n")
    assert (err.line, err.column) == (2, 1)
    assert "translate(): a non-finite number (inf) in its transform" in err.message


def test_placement_beyond_the_range_is_located(tmp_path: Path) -> None:
    err = build_fails(tmp_path, "translate([6e8, 0, 0]) translate([6e8, 0, 0]) cube(1);\n")
    assert (err.line, err.column) == (1, 24)
    assert "a coordinate of 1.2e9 mm, beyond the ±1e9 mm" in err.message


def test_no_bodies_located_at_the_first_line(tmp_path: Path) -> None:
    err = build_fails(tmp_path, "x = 1;\necho(x);\n")
    assert (err.line, err.column) == (1, 1)
    assert err.message == "the assembly has no bodies (no top-level geometry)"
    with pytest.raises(ScadError, match="no bodies"):
        build_bodies([csg.Empty()], "x.scad")


def test_bodies_share_one_triangle_budget() -> None:
    bodies = [csg.Group((csg.Cube((1.0, 1.0, 1.0)),), module=f"b{i}") for i in range(3)]
    assert len(build_bodies(bodies, "x.scad", Budget(Limits(triangles=36)))) == 3
    with pytest.raises(ScadError, match="36 triangles or more .limit 35; set SCAD_MAX_TRIANGLES"):
        build_bodies(bodies, "x.scad", Budget(Limits(triangles=35)))


def test_limits_come_from_the_environment(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("SCAD_MAX_FRAGMENTS", "16")
    err = build_fails(tmp_path, "sphere(1, $fn = 32);\n")
    assert "(limit 16; set SCAD_MAX_FRAGMENTS to raise it)" in err.message
    monkeypatch.setenv("SCAD_MAX_FRAGMENTS", "64")
    scene = build_scene(write(tmp_path, "sphere(1, $fn = 32);\n"), tmp_path / "out")
    json.loads(scene.read_text())
