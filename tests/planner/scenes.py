"""Small scenes for the planner tests, written by the scene.json writer
(``geometry.formats.scene_json``)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import trimesh

from geometry.formats.scene_json import BodyRecord, write_scene_json


def write_scene(folder: Path, bodies: dict[str, tuple[trimesh.Trimesh, np.ndarray]]) -> Path:
    """Write ``scene.json`` plus one STL per body (local frame) with its 4x4 placement."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "meshes").mkdir(exist_ok=True)
    records = []
    for name, (mesh, placement) in bodies.items():
        rel = f"meshes/{name}.stl"
        mesh.export(folder / rel)
        colors = np.tile(np.array([[128, 128, 128, 255]], dtype=np.uint8), (len(mesh.faces), 1))
        np.save(folder / f"meshes/{name}.colors.npy", colors)
        records.append(
            BodyRecord(
                name=name,
                mesh=rel,
                face_colors=f"meshes/{name}.colors.npy",
                placement=np.asarray(placement, dtype=float),
                color=(0.5, 0.5, 0.5, 1.0),
                triangles=len(mesh.faces),
                volume=float(mesh.volume),
                pieces=len(mesh.split(only_watertight=False)),
                sha256=hashlib.sha256((folder / rel).read_bytes()).hexdigest(),
            )
        )
    return write_scene_json(folder / "scene.json", records, "tests", "test")


def box(
    extents: tuple[float, float, float], center: tuple[float, float, float] = (0, 0, 0)
) -> trimesh.Trimesh:
    """An axis-aligned box mesh."""
    m = trimesh.creation.box(extents=extents)
    m.apply_translation(center)
    return m


def cubes(size: float, *centres: tuple[float, float, float]) -> trimesh.Trimesh:
    """One mesh of disjoint cubes (a body of several pieces, nothing joining them)."""
    return trimesh.util.concatenate([box((size,) * 3, c) for c in centres])


def plate_with_holes(
    holes: list[tuple[float, float, float]], thickness: float = 10.0
) -> trimesh.Trimesh:
    """A 300 x 300 plate normal to x, ``thickness`` mm thick, with round holes along x at
    ``(y, z, radius)``."""
    cuts = []
    for y, z, r in holes:
        c = trimesh.creation.cylinder(radius=r, height=4.0 * thickness, sections=48)
        c.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
        c.apply_translation([0.0, y, z])
        cuts.append(c)
    plate = box((thickness, 300.0, 300.0))
    return trimesh.boolean.difference([plate, *cuts], engine="manifold") if cuts else plate


def peg() -> trimesh.Trimesh:
    """A peg of radius 8 and length 80 along its local z."""
    return trimesh.creation.cylinder(radius=8.0, height=80.0, sections=32)


def resting_cube(folder: Path, cube_z: float = 0.0) -> Path:
    """A 10 mm cube (its mesh centred at height ``cube_z``) over a plate whose top is
    z = 0, and a post beside it at x = 30: with ``cube_z = 5`` the cube rests on the plate
    (face contact) where the scene places it."""
    return write_scene(
        folder,
        {
            "cube": (box((10.0, 10.0, 10.0), (0.0, 0.0, cube_z)), np.eye(4)),
            "plate": (box((100.0, 100.0, 10.0), (0.0, 0.0, -5.0)), np.eye(4)),
            "post": (box((10.0, 10.0, 40.0), (30.0, 0.0, 20.0)), np.eye(4)),
        },
    )


def box_in_closed_box(folder: Path) -> Path:
    """A 20 mm box ("inner") inside a closed hollow box ("shell", 100 mm outside, 80 mm
    inside), both at the origin: no way out."""
    shell = trimesh.boolean.difference(
        [box((100.0, 100.0, 100.0)), box((80.0, 80.0, 80.0))], engine="manifold"
    )
    inner = box((20.0, 20.0, 20.0))
    return write_scene(folder, {"inner": (inner, np.eye(4)), "shell": (shell, np.eye(4))})
