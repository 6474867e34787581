"""The search core's time limit: it covers the certification of a found path.

A fake clock (``time.perf_counter`` replaced) makes every certified check of the fake
world cost one second, so the tests decide by counting, not by the machine's speed.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from planner.options import PlannerOptions
from planner.rrt import solve
from planner.se3 import SE3Space
from planner.search import Search
from planner.variants import ADVANCED
from tests.planner.fakes import FakeCheck, FakeWorld, RecordingWorld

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
