"""``python -m scripts.make_meshes`` on the hostile inputs of issue 12: each ends in one line
on stderr naming file, line and column, exit code 2, nothing written, within seconds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.scripts.test_make_meshes import files_in, run

HOSTILE = {
    # SIGSEGV in manifold3d before
    "segfault": (
        b"union(){cube(10); translate([0,1/0,0]) cube(1);}\n",
        ":1:19: translate(): a non-finite number (inf) in its transform",
    ),
    # exit 0 with NaN in scene.json before
    "nan_scene": (b"translate([0,1/0,0]) cube(1);\n", ":1:1: translate(): a non-finite"),
    "fn_inf": (b"$fn = 1/0;\nsphere(1);\n", ":2:1: sphere(): $fn = inf is not a finite number"),
    "fa_nan": (b"$fa = 0/0;\nsphere(1);\n", ":2:1: sphere(): $fa = nan"),
    "twist_inf": (
        b"linear_extrude(height=1, twist=1/0) square(1);\n",
        ":1:1: linear_extrude(): a non-finite number (inf) in its twist",
    ),
    "point_1e300": (
        b"linear_extrude(height=1) polygon([[0,0],[1e300,0],[0,1]]);\n",
        ":1:26: polygon(): 1e300 in its points is beyond the",
    ),
    # OSError before
    "long_use": (b"use <" + b"a" * 5000 + b">\ncube(1);\n", ":1:1: use file 'aaaa"),
    # 7.45 GiB before
    "fn_1e9": (b"$fn = 1e9;\nsphere(1);\n", ":2:1: sphere(): 1,000,000,000 fragments per circle"),
    "sphere_fn_1e6": (b"sphere(1, $fn = 1e6);\n", ":1:1: sphere(): 1,000,000 fragments"),
    "sphere_fn_5000": (b"sphere(1, $fn = 5000);\n", ":1:1: the body's primitives have 25,000,000"),
    # past 10 s, then SIGSEGV in the parser, before
    "translates_3000": (
        b"translate([0, 0, 1]) " * 3000 + b"cube(1);\n",
        ":1:20990: nesting too deep: 1,001 levels",
    ),
    # RecursionError before
    "unions_1000": (
        b"union() {" * 1000 + b"cube(1);" + b"}" * 1000 + b"\n",
        ":1:9005: nesting too deep: 1,001 levels",
    ),
    # file name only before
    "not_utf8": (
        b"cube(1);\n// \xe9t\xe9\n",
        ":2:4: not UTF-8 text (byte 0xe9: invalid continuation byte)",
    ),
    "no_bodies": (b"x = 1;\n", ":1:1: the assembly has no bodies"),
}


@pytest.mark.parametrize("case", sorted(HOSTILE))
def test_hostile_input_one_located_line_exit_2(tmp_path: Path, case: str) -> None:
    source, message = HOSTILE[case]
    scad = tmp_path / f"{case}.scad"
    scad.write_bytes(source)
    out = tmp_path / "out"
    result = run("--scad", str(scad), "--out", str(out))
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1, result.stderr[-2000:]
    assert lines[0].startswith(f"make_meshes: error: {scad}:"), lines[0]
    assert message in lines[0], lines[0]
    assert files_in(out) == []


def test_bad_limit_variable_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    scad = tmp_path / "ok.scad"
    scad.write_text("cube(1);\n")
    monkeypatch.setenv("SCAD_MAX_DEPTH", "deep")  # the subprocess inherits it
    result = run("--scad", str(scad), "--out", str(tmp_path / "out"))
    assert result.returncode == 2
    assert result.stderr.strip() == (
        "make_meshes: error: environment variable SCAD_MAX_DEPTH='deep': "
        "expected a positive integer"
    )


def test_raised_limit_builds_and_scene_is_strict_json(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scad = tmp_path / "fine.scad"
    scad.write_text("sphere(1, $fn = 12000);\n")
    out = tmp_path / "out"
    refused = run("--scad", str(scad), "--out", str(out))
    assert refused.returncode == 2 and "set SCAD_MAX_FRAGMENTS to raise it" in refused.stderr
    scad.write_text("cylinder(h = 1, r = 1, $fn = 12000);\n")
    monkeypatch.setenv("SCAD_MAX_FRAGMENTS", "12000")
    built = run("--scad", str(scad), "--out", str(out))
    assert built.returncode == 0, built.stderr

    def refuse(name: str) -> None:
        raise AssertionError(f"scene.json holds {name}")

    scene = json.loads((out / "scene.json").read_text(), parse_constant=refuse)
    assert scene["bodies"][0]["triangles"] == 4 * 12000 - 4
