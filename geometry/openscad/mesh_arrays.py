"""The mesh builder's coloured results: per-leaf colours by manifold original ID, and a
solid's vertices, triangles and per-triangle colours as plain arrays.

Every leaf solid gets its own manifold "original ID", mapped to the RGBA in force at its
statement (``ColorTable``); manifold keeps the original ID of every output triangle
through booleans, so ``mesh_arrays`` recovers a per-triangle colour of any result.
Uncoloured geometry gets ``DEFAULT_RGBA``: OpenSCAD's own default face colour (#f9d72c,
the CGAL render's yellow).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import manifold3d as mf
import numpy as np

from geometry.openscad import csg

DEFAULT_RGBA: csg.RGBA = (249 / 255, 215 / 255, 44 / 255, 1.0)


@dataclass
class ColorTable:
    """Maps manifold original IDs of leaf solids to their RGBA (None: uncoloured)."""

    rgba: dict[int, csg.RGBA | None] = field(default_factory=dict)

    def lookup(self, original_id: int, default: csg.RGBA = DEFAULT_RGBA) -> csg.RGBA:
        """Colour of ``original_id``; ``default`` when unknown or uncoloured."""
        c = self.rgba.get(original_id)
        return default if c is None else c


@dataclass(frozen=True)
class MeshArrays:
    """A triangle mesh in STL order with per-triangle colours.

    ``vertices`` (V, 3) float64, ``triangles`` (T, 3) int64, ``palette`` (K, 4) RGBA floats,
    ``face_palette`` (T,) index into the palette.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    palette: np.ndarray
    face_palette: np.ndarray

    @property
    def face_colors(self) -> np.ndarray:
        """(T, 4) uint8 RGBA per triangle."""
        return rgba_to_uint8(self.palette)[self.face_palette].reshape(-1, 4)


def mesh_arrays(
    solid: mf.Manifold, colors: ColorTable, default: csg.RGBA = DEFAULT_RGBA
) -> MeshArrays:
    """Vertices, triangles and per-triangle colours of ``solid`` (manifold's triangle order)."""
    mesh = solid.to_mesh64()
    verts = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    tris = np.asarray(mesh.tri_verts, dtype=np.int64).reshape(-1, 3)
    palette: list[csg.RGBA] = []
    face = np.zeros(len(tris), dtype=np.int64)
    run_index = list(mesh.run_index)
    for k, oid in enumerate(mesh.run_original_id):
        rgba = tuple(colors.lookup(oid, default))
        if rgba not in palette:
            palette.append(rgba)
        face[run_index[k] // 3 : run_index[k + 1] // 3] = palette.index(rgba)
    pal = np.array(palette or [default], dtype=np.float64).reshape(-1, 4)
    return MeshArrays(verts, tris, pal, face)


def rgba_to_uint8(rgba: Sequence[float] | np.ndarray) -> np.ndarray:
    """RGBA floats 0..1 -> uint8 0..255 (any leading shape)."""
    return np.clip(np.round(np.asarray(rgba, dtype=np.float64) * 255.0), 0, 255).astype(np.uint8)
