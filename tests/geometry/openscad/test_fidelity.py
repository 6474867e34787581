"""Mesh fidelity: the built SM-465 scene against closed forms, the spec's world-space bounds
and OpenSCAD 2021.01's own export of the same files (and of a file of several-piece
bodies)."""

from __future__ import annotations

import json
import math
import re
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
import trimesh

from geometry.openscad import csg
from geometry.openscad.mesh_build import build
from geometry.openscad.scene import build_scene
from geometry.openscad.tessellation import snap_2d
from tests.conftest import SCAD_DIR
from tests.geometry.openscad.data import sm465_csg as S
from tests.geometry.openscad.reference import NO_OPENSCAD, OPENSCAD, needs_openscad

DATA = Path(__file__).parent / "data"
#: in the interpreter's OpenSCAD corpus too (its CSG tree and echo are diffed there)
PIECES_SCAD = Path(__file__).parent / "scad" / "diff" / "pieces.scad"
FIXTURES = [
    "sphere",
    "rotate_extrude",
    "rotate_extrude_angle",
    "twisted",
    "clockwise",
    "mirror",
    "hull_ops",
    "booleans_2d",
]
BODIES = ["primary_shaft_assembly", "secondary_shaft_assembly", "case"]
#: a file of several bodies, each of several disjoint pieces: body -> pieces
PIECES = {"lugs": 3, "bracket": 2, "split_plate": 2, "rattle": 2, "body": 2}
HAUSDORFF_MM = 1e-3
VOLUME_REL = 1e-6


# ---- helpers -------------------------------------------------------------------------


def scene_bodies(scene: Path) -> dict[str, dict]:
    return {b["name"]: b for b in json.loads(scene.read_text())["bodies"]}


def local_mesh(scene: Path, name: str) -> trimesh.Trimesh:
    return trimesh.load(scene.parent / scene_bodies(scene)[name]["mesh"])


def world_mesh(scene: Path, name: str) -> trimesh.Trimesh:
    mesh = local_mesh(scene, name)
    return mesh.apply_transform(np.asarray(scene_bodies(scene)[name]["placement"]))


def one_way(a: trimesh.Trimesh, b: trimesh.Trimesh, samples: int = 20000) -> float:
    """Largest distance from a's vertices and surface samples to b's surface."""
    pts = np.vstack([a.vertices, trimesh.sample.sample_surface(a, samples, seed=7)[0]])
    _, dist, _ = trimesh.proximity.closest_point(b, pts)
    return float(dist.max())


def hausdorff(a: trimesh.Trimesh, b: trimesh.Trimesh) -> float:
    """Symmetric (sampled) Hausdorff distance."""
    return max(one_way(a, b), one_way(b, a))


def load_3mf(path: Path) -> trimesh.Trimesh:
    """A mesh from OpenSCAD's 3MF export.

    3MF, not STL: OpenSCAD 2021.01's ASCII STL prints 6 significant digits (1e-3 mm at
    x = 250), its 3MF 6 decimals.
    """
    text = zipfile.ZipFile(path).read("3D/3dmodel.model").decode("utf-8")
    num = r'"([-+0-9.eE]+)"'
    v = np.array(re.findall(rf"<vertex x={num} y={num} z={num}", text), dtype=np.float64)
    t = np.array(re.findall(r'<triangle v1="(\d+)" v2="(\d+)" v3="(\d+)"', text), dtype=np.int64)
    return trimesh.Trimesh(v, t)


def ngon_area(r: float, n: int) -> float:
    return 0.5 * n * r * r * math.sin(2 * math.pi / n)


def frustum(r1: float, r2: float, h: float, n: int) -> float:
    a1, a2 = ngon_area(r1, n), ngon_area(r2, n)
    return h / 3 * (a1 + a2 + math.sqrt(a1 * a2))


def shoelace(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def tooth_area(n: int, radii: list[float]) -> float:
    """Area of the tooth profile polygon as OpenSCAD 2021.01 keeps it (on its 2^-16 grid)."""
    from geometry.openscad.transforms import cos_degrees, sin_degrees

    pts = np.array(
        [
            [
                radii[i % len(radii)] * cos_degrees(360 * i / n),
                radii[i % len(radii)] * sin_degrees(360 * i / n),
            ]
            for i in range(n)
        ]
    )
    return shoelace(snap_2d(pts))


def ring(r: float) -> float:
    return tooth_area(200, [r, 0.95 * r, 0.95 * r, r]) * 8


def straight(r: float) -> float:
    return tooth_area(100, [0.9 * r, r, r, 0.9 * r]) * 25


def helical(r: float) -> float:
    """A twisted gear has no simple closed form: its volume built on its own."""
    shape, _ = build(S.gear(r, 15))
    return shape.volume()


def collar(r: float) -> float:
    return 2 * frustum(0.9 * r, r, 10.5, 30) + ngon_area(0.8 * r, 30) * 9


SHAFT_AREA, HOLE_AREA = ngon_area(18, 30), ngon_area(9, 29)


# ---- the built scene: closed forms -------------------------------------------------------


def test_case_volume_closed_form(sm465_scene: Path):
    bore = ngon_area(40, 30) * 25
    plates = 280 * 210 * 25 + 2 * (25 * 210 * 325 - 2 * bore) + 2 * (280 * 25 * 300 - 98 * 25 * 135)
    # the 0.01 overlaps: base/end 0.01x210x25, base/side 280x25x0.01, end/side 0.01x25x300,
    # base/end/side 0.01x25x0.01 (inclusion-exclusion)
    overlaps = 2 * 52.5 + 2 * 70 + 4 * 75 - 4 * 0.0025
    want = plates - overlaps
    assert scene_bodies(sm465_scene)["case"]["volume"] == pytest.approx(want, rel=1e-9)


def test_mainshaft_volume_closed_form(sm465_scene: Path):
    parts = (
        ring(45)
        + collar(60)
        + ring(45)
        + helical(45)
        + helical(53)
        + ring(48)
        + straight(60)
        + collar(60)
        + ring(48)
        + helical(65)
    )
    # parts cover z 20..212 of the shaft (and its holes there); holes are 0.1 L - 0.01 deep
    want = parts + SHAFT_AREA * (330 - 192) - HOLE_AREA * (20 + (330 - 297.01))
    got = scene_bodies(sm465_scene)["primary_shaft_assembly"]["volume"]
    assert got == pytest.approx(want, rel=1e-9)


def test_countershaft_volume_closed_form(sm465_scene: Path):
    parts = helical(50) + straight(40) + helical(62) + helical(70) + helical(70)
    want = parts + SHAFT_AREA * (330 - 125) - HOLE_AREA * (32.99 + 30)
    got = scene_bodies(sm465_scene)["secondary_shaft_assembly"]["volume"]
    assert got == pytest.approx(want, rel=1e-9)


def test_untwisted_gear_alone_is_its_prism():
    shape, _ = build(S.gear(60, 0))
    assert shape.volume() == pytest.approx(straight(60), rel=1e-9)
    shape, _ = build(S.synchro_ring(48))
    assert shape.volume() == pytest.approx(ring(48), rel=1e-9)


# ---- the built scene: the spec's world-space bounds ------------------------------------


def test_case_bounds(sm465_scene: Path):
    lo, hi = world_mesh(sm465_scene, "case").bounds
    assert np.allclose(lo, (-164.99, -105, -12.5), atol=1e-4)
    assert np.allclose(hi, (164.99, 105, 312.5), atol=1e-4)


def _inside(mesh: trimesh.Trimesh, pts) -> np.ndarray:
    return mesh.contains(np.asarray(pts, dtype=np.float64))


def test_case_walls_inside_and_open_top(sm465_scene: Path):
    case = world_mesh(sm465_scene, "case")
    # the inside x in [-140, 140], y in [-80, 80], z >= 12.5 is empty, up through the open top
    g = (
        np.array(
            np.meshgrid(
                np.linspace(-139.9, 139.9, 9),
                np.linspace(-79.9, 79.9, 7),
                np.linspace(12.6, 400, 9),
            )
        )
        .reshape(3, -1)
        .T
    )
    assert not _inside(case, g).any()
    # the walls: end plates x = +-(140..165), side plates y = +-(80..105), base z -12.5..12.5
    walls = [
        (150, 100, 200),
        (-150, -100, 250),
        (160, 50, 20),
        (-141, 0, 300),
        (0, 90, 300),
        (0, -104, 20),
        (100, 85, 200),
        (0, 0, 0),
        (0, 0, -12),
    ]
    assert _inside(case, walls).all()
    # top edges: end plates at z = 312.5, side plates at 312.49
    assert _inside(case, [(150, 0, 312.45), (0, 90, 312.45)]).all()
    assert not _inside(case, [(150, 0, 312.55), (0, 90, 312.495)]).any()


@pytest.mark.parametrize("z", [227.5, 112.5])
@pytest.mark.parametrize("x", [152.49, -152.49])
def test_bores(sm465_scene: Path, x: float, z: float):
    case = world_mesh(sm465_scene, "case")
    # radius 40 30-gon bores along X at y = 0: open inside r cos(6 deg), material beyond 40
    inner = 40 * math.cos(math.radians(6)) - 0.01
    open_pts = [
        (x + dx, inner * math.cos(a), z + inner * math.sin(a))
        for dx in (-12, 0, 12)
        for a in np.linspace(0, 2 * math.pi, 13)
    ]
    assert not _inside(case, open_pts).any()
    solid_pts = [
        (x, 40.5 * math.cos(a), z + 40.5 * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 13)
    ]
    assert _inside(case, solid_pts).all()


@pytest.mark.parametrize("y", [-92.5, 92.5])
def test_pto_windows(sm465_scene: Path, y: float):
    case = world_mesh(sm465_scene, "case")
    # window 98 x 135 centred at (-70, y, 102.49): x -119..-21, z 34.99..169.99
    assert not _inside(case, [(-70, y, 102.49), (-118.9, y, 35.1), (-21.1, y, 169.9)]).any()
    assert _inside(
        case, [(-119.1, y, 102.49), (-20.9, y, 102.49), (-70, y, 34.9), (-70, y, 170.1)]
    ).all()


def _radius_about(mesh: trimesh.Trimesh, z_axis: float, x0: float, x1: float) -> float:
    """Largest vertex distance from the world X-parallel axis (y = 0, z = z_axis), x0 <= x <= x1."""
    v = mesh.vertices[(mesh.vertices[:, 0] >= x0) & (mesh.vertices[:, 0] <= x1)]
    return float(np.hypot(v[:, 1], v[:, 2] - z_axis).max())


def test_mainshaft_at_start(sm465_scene: Path):
    main = world_mesh(sm465_scene, "primary_shaft_assembly")
    lo, hi = main.bounds
    assert lo[0] == pytest.approx(-85, abs=1e-4) and hi[0] == pytest.approx(245, abs=1e-4)
    assert _radius_about(main, 227.5, -86, 246) == pytest.approx(65, abs=1e-4)  # 1st gear
    assert hi[2] <= 227.5 + 65 + 1e-4 and lo[2] >= 227.5 - 65 - 1e-4
    # the axis at y = 0, z = 227.5, with the centre holes (radius 9) open at both ends
    assert _inside(main, [(-85 + 33.5, 0, 227.5), (245 - 33.5, 0, 227.5)]).all()
    assert not _inside(main, [(-85 + 1, 0, 227.5), (245 - 1, 0, 227.5)]).any()
    # the tail runs out through the rear bore (x 140..165): only the shaft, radius 18
    xs = np.linspace(130, 244, 12)
    assert _inside(main, [(x, 0, 227.5 + 17.5) for x in xs]).all()
    assert not _inside(main, [(x, 0, 227.5 + 18.5) for x in xs]).any()
    assert not _inside(main, [(x, 18.5, 227.5) for x in xs]).any()


def test_countershaft_at_start(sm465_scene: Path):
    counter = world_mesh(sm465_scene, "secondary_shaft_assembly")
    lo, hi = counter.bounds
    assert lo[0] == pytest.approx(-165, abs=1e-4) and hi[0] == pytest.approx(165, abs=1e-4)
    assert _radius_about(counter, 112.5, -166, 166) == pytest.approx(70, abs=1e-4)
    # seated in both countershaft bores: shaft radius 18 at x = +-152.49 on y = 0, z = 112.5
    assert _inside(counter, [(152.49, 0, 112.5 + 17.5), (-152.49, 0, 112.5 - 17.5)]).all()


@pytest.mark.parametrize(
    "main_z, main_r, counter_z, counter_r",
    [(187, 65, 38, 50), (91, 53, 134, 62), (66, 45, 159, 70)],
)
def test_mated_gears_share_x_and_touch(sm465_scene: Path, main_z, main_r, counter_z, counter_r):
    # mainshaft local z -> world x = -85 + z; countershaft local z -> world x = 165 - z
    assert (-85 + main_z, -85 + main_z + 25) == (165 - counter_z - 25, 165 - counter_z)
    assert main_r + counter_r == 115 == 227.5 - 112.5
    mid = -85 + main_z + 12.5  # the twisted gears' middle vertex layer
    main = world_mesh(sm465_scene, "primary_shaft_assembly")
    counter = world_mesh(sm465_scene, "secondary_shaft_assembly")
    assert _radius_about(main, 227.5, mid - 1e-6, mid + 1e-6) == pytest.approx(main_r, abs=1e-4)
    assert _radius_about(counter, 112.5, mid - 1e-6, mid + 1e-6) == pytest.approx(
        counter_r, abs=1e-4
    )


# ---- against OpenSCAD 2021.01 ----------------------------------------------------------


def _export(wrapper: Path, target: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [OPENSCAD, "-o", str(target), str(wrapper)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


@pytest.fixture(scope="session")
def openscad_refs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """OpenSCAD's export (3MF) of each SM-465 body (local frame) and of each small fixture,
    run as parallel subprocesses once per session."""
    if OPENSCAD is None:
        pytest.skip(NO_OPENSCAD)
    out = tmp_path_factory.mktemp("openscad_refs")
    jobs: dict[str, tuple[subprocess.Popen, Path]] = {}
    for body in BODIES:
        wrapper = out / f"{body}.scad"
        wrapper.write_text(f"include <{(SCAD_DIR / 'sm465_lib.scad').as_posix()}>\n{body}();\n")
        jobs[body] = (_export(wrapper, out / f"{body}.3mf"), out / f"{body}.3mf")
    for name in FIXTURES:
        jobs[name] = (_export(DATA / f"{name}.scad", out / f"{name}.3mf"), out / f"{name}.3mf")
    jobs["pieces"] = (_export(PIECES_SCAD, out / "pieces.3mf"), out / "pieces.3mf")
    refs = {}
    for name, (proc, target) in jobs.items():
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0 and target.is_file(), f"openscad failed on {name}: {err!r}"
        refs[name] = target
    return refs


@pytest.fixture(scope="session")
def fixture_scenes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Our build of each small fixture."""
    out = tmp_path_factory.mktemp("fixture_scenes")
    return {name: build_scene(DATA / f"{name}.scad", out / name) for name in FIXTURES}


@needs_openscad
@pytest.mark.parametrize("body", BODIES)
def test_body_matches_openscad(sm465_scene: Path, openscad_refs: dict[str, Path], body: str):
    ours = local_mesh(sm465_scene, body)
    ref = load_3mf(openscad_refs[body])
    assert hausdorff(ours, ref) <= HAUSDORFF_MM
    volume = scene_bodies(sm465_scene)[body]["volume"]
    assert abs(volume - ref.volume) / ref.volume <= VOLUME_REL


@needs_openscad
@pytest.mark.parametrize("name", FIXTURES)
def test_fixture_matches_openscad(
    fixture_scenes: dict[str, Path], openscad_refs: dict[str, Path], name: str
):
    scene = fixture_scenes[name]
    (body,) = scene_bodies(scene)
    ours = world_mesh(scene, body)
    ref = load_3mf(openscad_refs[name])
    assert ours.is_watertight and ours.is_winding_consistent
    assert hausdorff(ours, ref) <= HAUSDORFF_MM
    volume = scene_bodies(scene)[body]["volume"]
    assert abs(volume - ref.volume) / ref.volume <= VOLUME_REL


@pytest.fixture(scope="session")
def pieces_scene(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Our build of tests/geometry/openscad/scad/diff/pieces.scad."""
    return build_scene(PIECES_SCAD, tmp_path_factory.mktemp("pieces_scene"))


def test_bodies_of_several_pieces(pieces_scene: Path):
    """Each body is one closed mesh holding all its pieces, counted in scene.json."""
    bodies = scene_bodies(pieces_scene)
    assert {n: b["pieces"] for n, b in bodies.items()} == PIECES
    for name, body in bodies.items():
        ours = world_mesh(pieces_scene, name)
        assert ours.is_watertight and ours.is_winding_consistent
        assert ours.volume == pytest.approx(body["volume"], rel=1e-6)
    assert bodies["bracket"]["volume"] == pytest.approx(2 * 30 * 4 * 20, rel=1e-12)
    assert bodies["split_plate"]["volume"] == pytest.approx(36 * 20 * 5, rel=1e-12)


@needs_openscad
def test_pieces_match_openscad(pieces_scene: Path, openscad_refs: dict[str, Path]):
    """OpenSCAD exports the file as one mesh: our bodies (disjoint from each other) together
    match it, and each body matches the reference's pieces inside its box."""
    ref = load_3mf(openscad_refs["pieces"])
    bodies = scene_bodies(pieces_scene)
    meshes = {name: world_mesh(pieces_scene, name) for name in bodies}
    ours = trimesh.util.concatenate(list(meshes.values()))
    assert hausdorff(ours, ref) <= HAUSDORFF_MM
    assert abs(sum(b["volume"] for b in bodies.values()) - ref.volume) / ref.volume <= VOLUME_REL
    surfaces = ref.split(only_watertight=False)
    assert len(surfaces) == 12  # 3 + 2 + 2 + (shell, cavity, ball) + 2
    for name, mesh in meshes.items():
        lo, hi = mesh.bounds
        mine = [c for c in surfaces if np.all((c.centroid > lo) & (c.centroid < hi))]
        theirs = trimesh.util.concatenate(mine)
        assert hausdorff(mesh, theirs) <= HAUSDORFF_MM, name
        assert abs(bodies[name]["volume"] - theirs.volume) / theirs.volume <= VOLUME_REL, name


def test_fixture_bodies_are_single_rigid_bodies(fixture_scenes: dict[str, Path]):
    for scene in fixture_scenes.values():
        (body,) = scene_bodies(scene).values()
        m = np.asarray(body["placement"])
        assert np.allclose(m[:3, :3].T @ m[:3, :3], np.eye(3)) and np.linalg.det(m[:3, :3]) > 0


def test_reference_nodes_agree_with_the_interpreter(sm465_scene: Path):
    """The hand-written CSG of tests/geometry/openscad/data/sm465_csg.py builds the same volumes."""
    from geometry.openscad.scene import build_bodies

    built = {b.body.name: b.volume for b in build_bodies(S.assembled(), "hand-written")}
    for name, body in scene_bodies(sm465_scene).items():
        assert built[name] == pytest.approx(body["volume"], rel=1e-12)
    assert isinstance(S.assembled()[0], csg.Transform)
