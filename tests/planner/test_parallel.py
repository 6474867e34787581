"""The OR-parallel race: first certified path of k forked seeds, post-processed as usual."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from planner.parallel import solve_parallel, worker_seeds
from planner.pipeline import prepare
from planner.problem import load_problem
from tests.planner.scenes import box, write_scene


def test_race_returns_a_certified_winner(tmp_path: Path) -> None:
    wall = trimesh.boolean.difference(
        [box((10.0, 300.0, 300.0)), box((30.0, 40.0, 40.0))], engine="manifold"
    )
    scene = write_scene(
        tmp_path / "scene",
        {"cube": (box((10.0, 10.0, 10.0)), np.eye(4)), "wall": (wall, np.eye(4))},
    )
    prob = tmp_path / "p.toml"
    prob.write_text(f'''scene = "{scene}"
moving = "cube"
[start]
position = [-60.0, 0.0, 0.0]
[goal]
position = [60.0, 0.0, 0.0]
rotation_deg = [0.0, 0.0, 45.0]
[bounds]
lo = [-100.0, -100.0, -100.0]
hi = [100.0, 100.0, 100.0]
[planner]
seed = 5
step_size_mm = 30.0
''')
    setup = prepare(load_problem(prob))
    out = solve_parallel(setup, k=2, time_limit=20.0)
    assert out.path is not None and out.winner_seed in worker_seeds(5, 2)
    assert out.seeds == tuple(worker_seeds(5, 2))
    assert out.result.time_to_certified_s is not None and out.result.time_to_certified_s > 0
    w = setup.world
    assert all(
        w.motion_is_free(out.path[i], out.path[i + 1]).free for i in range(len(out.path) - 1)
    )
    np.testing.assert_array_equal(out.path[0], setup.start)
    np.testing.assert_array_equal(out.path[-1], setup.goal)
    assert worker_seeds(5, 1) == [5]
    late = solve_parallel(setup, k=2, time_limit=20.0, stagger_s=0.01)
    assert late.path is not None and late.winner_seed in worker_seeds(5, 2)
