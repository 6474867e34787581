"""Straight escape moves out of a tight spot, to seed a tree before random sampling.

A disassembly usually starts in the tightest place of the whole problem: a shaft in its
bores, a pin in its hole. Uniform sampling almost never proposes the one motion that gets
out (a pure translation along the bore), so a root whose clearance is small gets a few
chains of poses along straight lines first: translations along the body's principal axes
and the world axes, both ways, each walked in ``step`` mm steps under the discrete check
until it is blocked or ``max_length`` mm long. The chains become ordinary tree edges
(certified lazily like every other edge when a path uses them).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.se3 import SE3Space

__all__ = ["escape_directions", "escape_chain"]

Array = NDArray[np.float64]


def escape_directions(rotation: ArrayLike, body_vertices: ArrayLike | None) -> Array:
    """Unit world directions to try: ± the body's principal axes (of its vertex cloud, put
    in the world by the 3x3 ``rotation``) and ± the world axes, near-duplicates dropped.
    Without vertices (None) only the world axes.

    Returns an (N, 3) array, N <= 12, the body's axes first (longest extent first).
    """
    candidates: list[Array] = []
    if body_vertices is not None:
        v = np.asarray(body_vertices, dtype=np.float64)
        v = v - v.mean(axis=0)
        _, _, vt = np.linalg.svd(v, full_matrices=False)  # rows: axes, longest first
        candidates.extend((np.asarray(rotation, dtype=np.float64) @ vt.T).T)
    candidates.extend(np.eye(3))
    out: list[Array] = []
    for d in candidates:
        d = d / np.linalg.norm(d)
        for s in (d, -d):
            if all(float(s @ o) < 1.0 - 1e-6 for o in out):
                out.append(s)
    return np.array(out)


def escape_chain(
    space: SE3Space,
    root: ArrayLike,
    direction: ArrayLike,
    step: float,
    max_length: float,
    motion_ok: Callable[[Array, Array], bool],
    gallop: bool = False,
) -> list[Array]:
    """Poses root + k * step * direction (k = 1, 2, ...; orientation kept) for as long as
    each motion from the previous pose passes ``motion_ok`` and stays in the bounds, up to
    ``max_length`` mm. Returns the free poses in order (empty when the first step fails).

    ``gallop``: the stride (in steps) doubles after each motion that passes and falls back
    to one step after one that fails; the walk ends where a single step fails, as the
    one-step walk does, so it reaches as far (poses at the same k, the same bits) with a
    few long motions where the open space allows them instead of many short ones."""
    root = np.asarray(root, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    chain: list[Array] = []
    prev = root
    n = int(np.floor(max_length / step + 1e-9))
    k, stride = 0, 1
    while k < n:
        kn = min(k + stride, n)
        pose = root.copy()
        pose[:3] += (kn * step) * d
        if space.contains(pose) and motion_ok(prev, pose):
            chain.append(pose)
            prev, k = pose, kn
            if gallop:
                stride *= 2
        elif kn == k + 1:
            break
        else:
            stride = 1
    return chain
