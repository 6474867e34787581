"""Axis-aligned bounding boxes of placed meshes, and the default reference point.

The one home of two small formulas every stage uses: a body's vertices placed in the
world by its 4x4 placement (``v @ R.T + t``), the box (lo, hi) of placed bodies, and the
centre of a vertex set's box, which is the moving body's default interpolation reference
point (local mm). Plain numpy, so the numbers are the same wherever they are computed.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

__all__ = ["box_centre", "placed_box", "placed_vertices"]


def placed_vertices(vertices: ArrayLike, placement: ArrayLike) -> Array:
    """Local vertices (N, 3) in the world under a 4x4 rigid placement: (N, 3) mm."""
    v = np.asarray(vertices, dtype=np.float64)
    m = np.asarray(placement, dtype=np.float64)
    return v @ m[:3, :3].T + m[:3, 3]


def placed_box(bodies: Iterable[tuple[ArrayLike, ArrayLike]]) -> tuple[Array, Array]:
    """The world bounding box (lo, hi), each (3,), of (vertices, placement) pairs: every
    body's vertices as placed (``placed_vertices``); ValueError for no vertices at all."""
    pts = [placed_vertices(v, m) for v, m in bodies]
    if not pts:
        raise ValueError("a bounding box needs at least one body")
    allp = np.vstack(pts)
    return allp.min(axis=0), allp.max(axis=0)


def box_centre(vertices: ArrayLike) -> Array:
    """The centre (3,) of the bounding box of vertices (N, 3): (lo + hi) / 2, the default
    reference point of a moving body (of its mesh's local vertices)."""
    v = np.asarray(vertices, dtype=np.float64)
    return (v.min(axis=0) + v.max(axis=0)) / 2.0
