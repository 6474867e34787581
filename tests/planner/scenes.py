"""Small scenes for the planner tests, written in the scene/1 format of docs/architecture.md."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import trimesh


def write_scene(folder: Path, bodies: dict[str, tuple[trimesh.Trimesh, np.ndarray]]) -> Path:
    """Write ``scene.json`` plus one STL per body (local frame) with its 4x4 placement."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "meshes").mkdir(exist_ok=True)
    out = []
    for name, (mesh, placement) in bodies.items():
        rel = f"meshes/{name}.stl"
        mesh.export(folder / rel)
        colors = np.tile(np.array([[128, 128, 128, 255]], dtype=np.uint8), (len(mesh.faces), 1))
        np.save(folder / f"meshes/{name}.colors.npy", colors)
        out.append(
            {
                "name": name,
                "mesh": rel,
                "face_colors": f"meshes/{name}.colors.npy",
                "placement": np.asarray(placement, dtype=float).tolist(),
                "color": [0.5, 0.5, 0.5, 1.0],
                "triangles": int(len(mesh.faces)),
                "volume": float(mesh.volume),
                "sha256": hashlib.sha256((folder / rel).read_bytes()).hexdigest(),
            }
        )
    doc = {"format": "scene/1", "source": "tests", "inputs_sha256": "test", "bodies": out}
    path = folder / "scene.json"
    path.write_text(json.dumps(doc, indent=2))
    return path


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
