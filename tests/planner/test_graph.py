"""Trees as growing arrays: parents, paths to the root, edge removal, compact output."""

from __future__ import annotations

import numpy as np

from planner.graph import Tree


def _pose(x: float) -> np.ndarray:
    return np.array([x, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


def test_tree_grows_paths_and_removal() -> None:
    t = Tree(_pose(0), np.zeros(3), capacity=2)
    a = t.add(_pose(1), np.zeros(3), 0)
    b = t.add(_pose(2), np.zeros(3), a)
    c = t.add(_pose(3), np.zeros(3), 0)
    d = t.add(_pose(4), np.zeros(3), b)
    assert len(t) == 5 and t.parents.tolist() == [-1, 0, 1, 0, 2]
    assert t.path_to_root(d) == [d, b, a, 0]
    assert t.is_certified(0) and not t.is_certified(a)
    t.mark_certified(a)
    assert t.is_certified(a)
    assert t.remove_edge(b) == 2  # b and its child d
    assert t.alive.tolist() == [True, True, False, True, False]
    poses, parents = t.compact()
    assert poses[:, 0].tolist() == [0, 1, 3] and parents.tolist() == [-1, 0, 0]
    assert c == 3
