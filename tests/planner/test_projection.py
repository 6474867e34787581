"""KPIECE-style projection cells: keys, importance, selection, feedback, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from planner.projection import CellGrid


def test_cells_neighbours_and_importance() -> None:
    g = CellGrid(10.0)
    g.add(0, [1.0, 1.0, 1.0])
    g.add(1, [2.0, 3.0, 4.0])  # same cell
    g.add(2, [11.0, 1.0, 1.0])  # the neighbour along +x
    g.add(3, [55.0, 55.0, 55.0])  # alone
    assert len(g) == 3
    assert g.key([-0.5, 0.0, 19.9]) == (-1, 0, 1)
    w = g.importance()
    # cell 0: 1 neighbour, 2 vertices; cell 1: 1 neighbour, 1 vertex; cell 2: none, 1 vertex
    assert w[2] > w[1] > w[0]
    g.feedback(2, grew=False)
    assert g.importance()[2] < w[2]
    g.feedback(1, grew=True)
    assert g.importance()[1] == w[1]
    with pytest.raises(ValueError):
        CellGrid(0.0)


def test_select_is_deterministic_skips_dead_vertices_and_counts_selections() -> None:
    def run() -> list[tuple[int, int]]:
        g = CellGrid(5.0)
        for i in range(40):
            g.add(i, [float(i % 7) * 5.0, float(i % 3) * 5.0, 0.0])
        rng = np.random.default_rng(3)
        return [g.select(rng) for _ in range(30)]

    assert run() == run()
    g = CellGrid(5.0)
    for i in range(4):
        g.add(i, [0.0, 0.0, 0.0])
    alive = np.array([False, True, False, False])
    rng = np.random.default_rng(0)
    for _ in range(10):
        assert g.select(rng, alive) == (0, 1)
    assert g.select(rng, np.zeros(4, dtype=bool)) is None
