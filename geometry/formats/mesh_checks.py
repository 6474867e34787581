"""Checks on the meshes a scene file names: their recorded hash, and whether they close.

``file_sha256`` hashes a file in blocks; ``open_edge_count`` counts the edges that keep a
triangle mesh from being a closed, consistently oriented surface (vertices merged by
exact position, as an STL stores every triangle's corners on their own). Both are linear
(one ``np.unique`` over the edges), so every command that reads a scene can afford them.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["SHA256_HEX", "file_sha256", "open_edge_count"]

#: a sha256 digest as scene.json records it: 64 lowercase hexadecimal digits
SHA256_HEX = re.compile(r"^[0-9a-f]{64}$")
_BLOCK = 1 << 20


def file_sha256(path: Path) -> str:
    """The sha256 hex digest of the bytes of ``path`` (read in 1 MiB blocks; OSError
    propagates)."""
    h = hashlib.sha256()
    with path.open("rb") as fh:
        while block := fh.read(_BLOCK):
            h.update(block)
    return h.hexdigest()


def open_edge_count(vertices: ArrayLike, faces: ArrayLike) -> int:
    """How many directed edges of the mesh break closedness: 0 when the triangles (corners
    merged by exact position) close a surface in which every edge is used once in each
    direction by two triangles; else the number of directed edges that are repeated,
    degenerate (both ends one point), or have no reverse edge (a border: a hole)."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(f) == 0:
        return 0
    _, merged = np.unique(v, axis=0, return_inverse=True)
    f = merged.reshape(-1)[f]
    tail = f.reshape(-1)
    head = f[:, [1, 2, 0]].reshape(-1)
    n = int(merged.max()) + 1
    directed = tail * n + head
    reverse = head * n + tail
    unique, counts = np.unique(directed, return_counts=True)
    repeated = int(np.sum(counts[counts > 1]))
    degenerate = int(np.sum(tail == head))
    pos = np.searchsorted(unique, reverse)
    pos = np.minimum(pos, len(unique) - 1)
    unmatched = int(np.sum(unique[pos] != reverse))
    return repeated + degenerate + unmatched
