"""The search core's time limit: it covers the certification of a found path.

A fake clock (``time.perf_counter`` replaced) makes every certified check of the fake
world cost one second, so the tests decide by counting, not by the machine's speed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import pytest
import trimesh

from planner import guide as guide_module
from planner.options import PlannerOptions
from planner.rrt import solve
from planner.se3 import SE3Space
from planner.search import Search
from planner.variants import ADVANCED
from tests.planner.fakes import FakeCheck, FakeWorld, RecordingWorld
from tests.planner.scenes import plate_with_holes

A = np.array([-50.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
B = np.array([50.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


class FakeClock:
    """``time.perf_counter`` stand-in: 1 us per reading, plus what ``spend`` adds."""

    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        self.now += 1e-6
        return self.now

    def spend(self, seconds: float) -> None:
        self.now += seconds


class SlowWorld(RecordingWorld):
    """Open space (or the given boxes) where each certified check takes one (fake) second."""

    clock: FakeClock | None = None

    def motion_is_free(self, a: np.ndarray, b: np.ndarray, **options: object) -> FakeCheck:
        assert self.clock is not None
        self.clock.spend(1.0)
        return super().motion_is_free(a, b, **options)


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> FakeClock:
    c = FakeClock()
    monkeypatch.setattr(time, "perf_counter", c)
    return c


def _space(world: FakeWorld) -> SE3Space:
    return SE3Space(world.reference_point, world.radius, [-100.0] * 3, [100.0] * 3)


def _opts(time_limit: float) -> PlannerOptions:
    return PlannerOptions(step_size=20.0, resolution=2.0, seed=3, time_limit=time_limit)


def test_a_path_certified_after_the_limit_is_not_accepted(clock: FakeClock) -> None:
    """Open space: the trees meet at once and the path needs one certified check (1 s).
    With a 0.5 s limit that check ends past the limit: no path, nothing removed; with 2 s
    the same search is solved."""
    world = SlowWorld(visible=[])
    world.clock = clock
    late = solve(world, _space(world), A, B, _opts(0.5))
    assert not late.solved and late.path is None
    assert late.counts["certify_calls"] == 1 and late.counts["paths_found"] == 1
    assert late.counts["edges_removed"] == 0
    assert late.time_to_certified_s is None
    assert 1.0 < late.elapsed_s < 1.01  # stopped right after the check that passed the limit
    in_time = solve(world, _space(world), A, B, _opts(2.0))
    assert in_time.solved and in_time.elapsed_s <= 2.0


def test_every_certified_check_gets_the_deadline(clock: FakeClock) -> None:
    world = SlowWorld(visible=[])
    world.clock = clock
    s = Search(world, _space(world), A, B, _opts(30.0))
    assert s.deadline == pytest.approx(s.started + 30.0)
    assert s.motion.certify(A, B).free
    assert world.seen == [{"deadline": s.deadline}]


def test_connect_stops_at_the_limit(clock: FakeClock) -> None:
    world = FakeWorld(visible=[])
    s = Search(world, _space(world), A, B, _opts(10.0))
    clock.spend(11.0)
    status, last = s.connect(0, B, B[:3])
    assert (status, last) == (ADVANCED, -1) and len(s.trees[0]) == 1


def test_an_edge_check_stopped_by_the_limit_keeps_the_edge(clock: FakeClock) -> None:
    """A tree edge whose certified check fails is removed, unless the check ended past the
    time limit (the fake cannot tell the two apart: the search must)."""
    hidden = [((0.0, 0.0, 0.0), (2.0, 2.0, 2.0))]  # on the segment, seen only when certifying
    for spend, removed in ((0.0, 1), (11.0, 0)):
        world = FakeWorld(visible=[], hidden=hidden)
        s = Search(world, _space(world), A, B, _opts(10.0))
        i = s.trees[0].add(B, B[:3], 0)
        clock.spend(spend)
        assert not s.certify_edge(0, i)
        assert s.edges_removed == removed and s.trees[0].n_alive() == 2 - removed


@dataclass
class PlateWorld(FakeWorld):
    """Open space for every check; for the workspace guide, a plate with a hole between
    A and B (the guide's scene of tests/planner/test_guide.py)."""

    radius: float = 41.0
    plate: trimesh.Trimesh = field(default_factory=lambda: plate_with_holes([(30.0, -20.0, 12.0)]))
    moving_mesh: trimesh.Trimesh = field(default_factory=lambda: trimesh.creation.box((60, 20, 20)))

    def obstacle_triangles(self) -> np.ndarray:
        return np.asarray(self.plate.triangles)


def _plate_space(world: FakeWorld) -> SE3Space:
    return SE3Space(world.reference_point, world.radius, [-120, -100, -100], [120, 100, 100])


def test_no_guide_is_built_past_the_limit(
    clock: FakeClock, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Before the limit the scene has a guide; past it the build stops before marking a
    voxel and the search goes on without one."""
    world = PlateWorld(visible=[])
    assert Search(world, _plate_space(world), A, B, _opts(10.0)).guide() is not None
    marked: list[int] = []
    mark = guide_module.mark_surfaces
    monkeypatch.setattr(guide_module, "mark_surfaces", lambda *a: marked.append(1) or mark(*a))
    late = Search(world, _plate_space(world), A, B, _opts(10.0))
    clock.spend(11.0)
    assert late.guide() is None and not late.has_guide() and marked == []


def test_a_slow_guide_build_ends_the_run_within_one_stage_of_its_limit(
    clock: FakeClock, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Each stage of the build (marking, distances, each route) takes 0.4 fake seconds and
    the limit is 0.5 s: the build, asked for at the first iteration, stops after the
    distances (0.8 s), the run ends unsolved; the whole build took 1.2 s or more."""

    def slow(f: Any) -> Any:
        def run(*args: Any) -> Any:
            clock.spend(0.4)
            return f(*args)

        return run

    for name in ("mark_surfaces", "_distance", "_route"):
        monkeypatch.setattr(guide_module, name, slow(getattr(guide_module, name)))
    world = PlateWorld(visible=[])
    opts = replace(_opts(0.5), guide_after=0, guide_fraction=1.0)
    late = solve(world, _plate_space(world), A, B, opts)
    assert not late.solved and late.path is None
    assert late.elapsed_s <= 0.5 + 0.4 + 0.01
