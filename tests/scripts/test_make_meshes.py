"""``python -m scripts.make_meshes``: the build, the up-to-date skip and every bad-input case
(one clear line on stderr, exit code 2, no output files), each run as a subprocess."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ASSEMBLED_SCAD, REPO


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "scripts.make_meshes", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )


def files_in(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if p.is_file()] if folder.exists() else []


def test_builds_the_assembly_then_is_up_to_date(tmp_path: Path):
    out = tmp_path / "build"
    first = run("--scad", str(ASSEMBLED_SCAD), "--out", str(out))
    assert first.returncode == 0, first.stderr
    for name in ("primary_shaft_assembly", "secondary_shaft_assembly", "case"):
        line = next(x for x in first.stdout.splitlines() if x.strip().startswith(name))
        assert "triangles" in line and "mm^3" in line
    assert "done in" in first.stdout and "up to date" not in first.stdout
    assert (out / "scene.json").is_file()
    assert len(files_in(out / "meshes")) == 6
    second = run("--scad", str(ASSEMBLED_SCAD), "--out", str(out))
    assert second.returncode == 0 and "up to date" in second.stdout


BAD_CASES = {
    "syntax": ("cube(1;\n", r"syntax.scad:1:7: syntax error"),
    "unknown_module": ("nosuch();\n", "unknown_module.scad:1:1: unknown module 'nosuch'"),
    "unknown_function": (
        "cube(nosuchf(1));\n",
        "unknown_function.scad:1:6: unknown function 'nosuchf'",
    ),
    "unknown_variable": (
        "cube(nosuchvar);\n",
        "unknown_variable.scad:1:6: unknown variable 'nosuchvar'",
    ),
    "missing_include": (
        "include <missing_lib.scad>\ncube(1);\n",
        "missing_include.scad:1:1: include file 'missing_lib.scad' not found",
    ),
    "missing_use": (
        "use <missing_lib.scad>\ncube(1);\n",
        "missing_use.scad:1:1: use file 'missing_lib.scad' not found",
    ),
    "import": ('import("part.stl");\n', "import.scad:1:1: unsupported construct 'import()'"),
    "surface": (
        'surface(file = "h.dat");\n',
        "surface.scad:1:1: unsupported construct 'surface()'",
    ),
    "text": ('linear_extrude(1) text("hi");\n', "unsupported construct 'text()'"),
    "recursive_module": (
        "module r(n) { r(n + 1); }\nr(0);\n",
        "recursive_module.scad:1:15: recursion too deep",
    ),
    "recursive_function": (
        "function f(x) = f(x + 1);\ncube(f(1));\n",
        "recursive_function.scad:1:17: recursion too deep",
    ),
    "empty_body": (
        "module hollow() difference() { cube(1); cube(3, center = true); }\nhollow();\n",
        "empty_body.scad:1:17: body 'hollow' is empty",
    ),
    "flat_body": (
        "module lug() cube(1);\nlug();\nmodule sheet() square(5);\n  sheet();\n",
        "flat_body.scad:4:3: body 'sheet' is 2D, not a solid",
    ),
    "flat_pieces": (
        "module lug() cube(1);\nlug();\nfor (i = [0:2]) translate([3 * i, 9, 0]) circle(1);\n",
        "flat_pieces.scad:3:1: body 'body' is 2D, not a solid",
    ),
    "open_polyhedron": (
        "polyhedron(points = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],\n"
        "           faces = [[0, 1, 2], [0, 3, 1], [0, 2, 3]]);\n",
        "open_polyhedron.scad:1:1: could not build a manifold solid",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_bad_input_exit_2_one_line_no_output(tmp_path: Path, case: str):
    source, message = BAD_CASES[case]
    scad = tmp_path / f"{case}.scad"
    scad.write_text(source)
    out = tmp_path / "out"
    result = run("--scad", str(scad), "--out", str(out))
    assert result.returncode == 2, result.stdout + result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert message in lines[0]
    assert "Traceback" not in result.stderr
    assert files_in(out) == []


def test_bodies_of_several_pieces_build(tmp_path: Path):
    """Disjoint solids in one body (a for loop of lugs, cubes touching along an edge) are
    one body: exit 0, one STL holding every piece, the count in scene.json and the report."""
    scad = tmp_path / "pieces.scad"
    scad.write_text(
        "module lugs() for (i = [0:2]) translate([10 * i, 0, 0]) cube(2);\nlugs();\n"
        "module pair() { cube(1); translate([1, 1, 0]) cube(1); }\n"
        "translate([0, 20, 0]) pair();\n"
    )
    out = tmp_path / "build"
    result = run("--scad", str(scad), "--out", str(out))
    assert result.returncode == 0, result.stderr
    bodies = {b["name"]: b for b in json.loads((out / "scene.json").read_text())["bodies"]}
    assert {n: (b["pieces"], b["volume"]) for n, b in bodies.items()} == {
        "lugs": (3, pytest.approx(24.0)),
        "pair": (2, pytest.approx(2.0)),
    }
    assert sorted(p.name for p in files_in(out / "meshes")) == [
        "lugs.colors.npy",
        "lugs.stl",
        "pair.colors.npy",
        "pair.stl",
    ]
    line = next(x for x in result.stdout.splitlines() if x.strip().startswith("lugs"))
    assert line.endswith("(3 pieces)")


def test_missing_scad_path(tmp_path: Path):
    out = tmp_path / "out"
    result = run("--scad", str(tmp_path / "nope.scad"), "--out", str(out))
    assert result.returncode == 2
    assert result.stderr.strip() == (
        f"make_meshes: error: {tmp_path / 'nope.scad'}: SCAD file not found"
    )
    assert files_in(out) == []


def test_error_keeps_an_existing_build(tmp_path: Path):
    out = tmp_path / "build"
    assert run("--scad", str(ASSEMBLED_SCAD), "--out", str(out)).returncode == 0
    before = {p: p.read_bytes() for p in files_in(out)}
    bad = tmp_path / "bad.scad"
    bad.write_text("cube(1;\n")
    assert run("--scad", str(bad), "--out", str(out)).returncode == 2
    assert {p: p.read_bytes() for p in files_in(out)} == before


def test_a_changed_model_file_rebuilds(tmp_path: Path):
    src = tmp_path / "one.scad"
    src.write_text("module part() cube(10);\npart();\n")
    out = tmp_path / "build"
    assert run("--scad", str(src), "--out", str(out)).returncode == 0
    src.write_text("module part() cube(20);\npart();\n")
    again = run("--scad", str(src), "--out", str(out))
    assert again.returncode == 0 and "up to date" not in again.stdout
    scene = json.loads((out / "scene.json").read_text())
    assert scene["bodies"][0]["volume"] == pytest.approx(8000.0)


def test_out_in_the_way_is_refused_before_building(tmp_path: Path):
    """--out naming a file, or a folder whose meshes/ is a file: one line naming --out,
    exit 2, before any work (the interpreter would fail after building)."""
    scad = tmp_path / "ok.scad"
    scad.write_text("cube(1);\n")
    a_file = tmp_path / "a_file"
    a_file.write_text("keep\n")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "meshes").write_text("keep\n")
    for out, in_the_way in ((a_file, a_file), (tmp_path / "out", tmp_path / "out" / "meshes")):
        result = run("--scad", str(scad), "--out", str(out))
        assert result.returncode == 2, result.stderr
        assert result.stderr.strip() == (
            f"make_meshes: error: --out: {in_the_way} is a file, not a folder"
        )
        assert in_the_way.read_text() == "keep\n"
    assert not (tmp_path / "out" / "scene.json").exists()


def test_usage_errors_are_one_line(tmp_path: Path):
    result = run("--scad")
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert result.stderr.startswith("make_meshes: error: argument --scad: expected one argument")
