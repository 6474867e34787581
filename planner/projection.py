"""KPIECE-style exploration cells that steer where a tree grows.

A tree's vertices are binned by a projection, the position of the body's reference point,
into cubic cells of side ``cell_size`` mm. A cell's importance follows KPIECE (Sucan &
Kavraki 2009): cells with few populated neighbours (the frontier), few selections, few
vertices and a good record of successful expansions are preferred. ``select`` draws a
cell by importance and then one of its vertices, the newer ones more likely; the caller
expands that vertex toward a nearby random pose and reports back with ``feedback``: a
failed expansion lowers the cell's score, so cells against a wall stop being chosen while
cells at the mouth of a passage, where expansions succeed now and then, keep being chosen.

Deterministic for a given random generator; no clock, no hashing of floats beyond the cell
keys (integer tuples).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["CellGrid"]

#: face neighbours of a 3D cell
_NEIGHBOURS = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))


class CellGrid:
    """Vertices of one tree binned into projection cells, with KPIECE's importance."""

    def __init__(self, cell_size: float, failure_factor: float = 0.7) -> None:
        """Cells of side ``cell_size`` mm; a failed expansion multiplies a cell's score by
        ``failure_factor`` (in (0, 1])."""
        if not cell_size > 0:
            raise ValueError(f"cell_size must be > 0, got {cell_size!r}")
        if not 0.0 < failure_factor <= 1.0:
            raise ValueError(f"failure_factor must be in (0, 1], got {failure_factor!r}")
        self.cell_size = float(cell_size)
        self.failure_factor = float(failure_factor)
        self._index: dict[tuple[int, int, int], int] = {}
        self._members: list[list[int]] = []
        self._keys: list[tuple[int, int, int]] = []
        cap = 64
        self._score = np.ones(cap)
        self._selections = np.zeros(cap)
        self._count = np.zeros(cap)
        self._nbrs = np.zeros(cap)

    def __len__(self) -> int:
        """Number of populated cells."""
        return len(self._members)

    def key(self, center: ArrayLike) -> tuple[int, int, int]:
        """The integer cell key of a reference-point position (world mm)."""
        c = np.floor(np.asarray(center, dtype=np.float64) / self.cell_size)
        return (int(c[0]), int(c[1]), int(c[2]))

    def _new_cell(self, key: tuple[int, int, int]) -> int:
        j = len(self._members)
        if j == self._score.shape[0]:
            for name in ("_score", "_selections", "_count", "_nbrs"):
                old = getattr(self, name)
                new = np.zeros(2 * old.shape[0])
                new[:j] = old
                setattr(self, name, new)
        self._index[key] = j
        self._members.append([])
        self._keys.append(key)
        self._score[j] = 1.0
        self._selections[j] = 0.0
        self._count[j] = 0.0
        n = 0
        for d in _NEIGHBOURS:
            o = self._index.get((key[0] + d[0], key[1] + d[1], key[2] + d[2]))
            if o is not None:
                self._nbrs[o] += 1.0
                n += 1
        self._nbrs[j] = float(n)
        return j

    def add(self, vertex: int, center: ArrayLike) -> int:
        """Put tree vertex ``vertex`` (reference point ``center``) in its cell; returns the cell."""
        key = self.key(center)
        j = self._index.get(key)
        if j is None:
            j = self._new_cell(key)
        self._members[j].append(int(vertex))
        self._count[j] += 1.0
        return j

    def importance(self) -> NDArray[np.float64]:
        """(cells,) selection weights: score / ((1 + neighbours)(1 + selections) sqrt(vertices))."""
        n = len(self._members)
        return self._score[:n] / (
            (1.0 + self._nbrs[:n])
            * (1.0 + self._selections[:n])
            * np.sqrt(np.maximum(self._count[:n], 1.0))
        )

    def select(
        self, rng: np.random.Generator, alive: NDArray[np.bool_] | None = None
    ) -> tuple[int, int] | None:
        """Draw a cell by importance, then one of its vertices (newer ones likelier: a
        half-normal index from the newest). Vertices with ``alive[v] == False`` are skipped
        (dropped from their cell). Returns ``(cell, vertex)`` or None when no cell has a
        live vertex."""
        for _ in range(8):
            w = self.importance()
            total = float(w.sum())
            if not total > 0:
                return None
            j = int(np.searchsorted(np.cumsum(w), rng.random() * total, side="right"))
            j = min(j, len(w) - 1)
            members = self._members[j]
            if alive is not None:
                live = [v for v in members if alive[v]]
                if len(live) != len(members):
                    members[:] = live
                    self._count[j] = float(len(live))
            if not members:
                self._score[j] = 0.0
                continue
            self._selections[j] += 1.0
            back = min(int(abs(rng.normal(0.0, len(members) / 3.0))), len(members) - 1)
            return j, members[len(members) - 1 - back]
        return None

    def feedback(self, cell: int, grew: bool) -> None:
        """Record the outcome of an expansion from ``cell``: a failure lowers its score."""
        if not grew:
            self._score[cell] *= self.failure_factor
