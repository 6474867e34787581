"""A search tree stored as growing numpy arrays: vertex poses, parents, edge flags.

Vertex 0 is the root (parent -1). The edge of vertex i joins ``parent[i]`` to i; it is
``certified`` once the certified motion check has proved it free. A failed lazy
certification *removes* an edge: the child's whole subtree is marked dead and is no
longer offered for nearest-neighbour queries or paths.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Tree"]


class Tree:
    """Vertices (poses and their reference-point centres), parent links and edge flags."""

    def __init__(self, root: ArrayLike, root_center: ArrayLike, capacity: int = 1024) -> None:
        """Create a tree holding only ``root`` (pose (7,), its reference point (3,))."""
        self._poses = np.empty((capacity, 7))
        self._centers = np.empty((capacity, 3))
        self._parents = np.empty(capacity, dtype=np.int64)
        self._certified = np.zeros(capacity, dtype=bool)
        self._alive = np.zeros(capacity, dtype=bool)
        self._n = 0
        self.add(root, root_center, -1, certified=True)

    def __len__(self) -> int:
        """Number of vertices ever added (dead ones included)."""
        return self._n

    @property
    def poses(self) -> NDArray[np.float64]:
        """(N, 7) vertex poses (a view)."""
        return self._poses[: self._n]

    @property
    def centers(self) -> NDArray[np.float64]:
        """(N, 3) world reference-point positions of the vertices (a view)."""
        return self._centers[: self._n]

    @property
    def parents(self) -> NDArray[np.int64]:
        """(N,) parent indices, -1 for the root (a view)."""
        return self._parents[: self._n]

    @property
    def alive(self) -> NDArray[np.bool_]:
        """(N,) False for vertices cut off by a removed edge (a view)."""
        return self._alive[: self._n]

    def n_alive(self) -> int:
        """Number of live vertices."""
        return int(self._alive[: self._n].sum())

    def _grow(self) -> None:
        cap = 2 * self._poses.shape[0]
        for name in ("_poses", "_centers", "_parents", "_certified", "_alive"):
            old = getattr(self, name)
            new = np.zeros((cap,) + old.shape[1:], dtype=old.dtype)
            new[: self._n] = old[: self._n]
            setattr(self, name, new)

    def add(self, pose: ArrayLike, center: ArrayLike, parent: int, certified: bool = False) -> int:
        """Append a vertex joined to ``parent`` and return its index."""
        if self._n == self._poses.shape[0]:
            self._grow()
        i = self._n
        self._poses[i] = pose
        self._centers[i] = center
        self._parents[i] = parent
        self._certified[i] = certified
        self._alive[i] = True
        self._n += 1
        return i

    def is_certified(self, i: int) -> bool:
        """True when the edge parent[i] -> i has been certified (the root counts as certified)."""
        return bool(self._certified[i])

    def mark_certified(self, i: int) -> None:
        """Record that the edge parent[i] -> i is certified free."""
        self._certified[i] = True

    def path_to_root(self, i: int) -> list[int]:
        """Vertex indices from i up to the root, i first."""
        out = [i]
        while self._parents[out[-1]] >= 0:
            out.append(int(self._parents[out[-1]]))
        return out

    def remove_edge(self, i: int) -> int:
        """Remove the edge parent[i] -> i: kill the subtree rooted at i; return how many died."""
        n = self._n
        parents = self._parents[:n]
        dead = np.zeros(n, dtype=bool)
        dead[i] = True
        # Children always have larger indices than their parents, so one forward sweep suffices.
        for j in range(i + 1, n):
            p = parents[j]
            if p >= 0 and dead[p]:
                dead[j] = True
        newly = dead & self._alive[:n]
        self._alive[:n] &= ~dead
        return int(newly.sum())

    def compact(self) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """Live vertices and their parents re-indexed (for output): ``(poses, parents)``."""
        alive = self.alive
        idx = np.flatnonzero(alive)
        remap = -np.ones(self._n, dtype=np.int64)
        remap[idx] = np.arange(idx.size)
        par = self.parents[idx]
        new_par = np.where(par >= 0, remap[np.maximum(par, 0)], -1)
        return self.poses[idx].copy(), new_par
