"""The workspace guide: a route through the hole, its narrow part, rerouting, determinism,
and its deadline."""

from __future__ import annotations

import time

import numpy as np
import pytest

from planner.guide import PROBE_CELLS, WorkspaceGuide, mark_surfaces
from tests.planner.scenes import box, plate_with_holes
from tests.planner.test_guide_reference import reference_marks

LO, HI = np.array([-120.0, -100.0, -100.0]), np.array([120.0, 100.0, 100.0])
START, GOAL = np.array([-70.0, 0.0, 0.0]), np.array([70.0, 0.0, 0.0])


def _guide(plate, radius: float = 41.0) -> WorkspaceGuide | None:
    return WorkspaceGuide.build(plate.triangles, LO, HI, START, GOAL, radius)


def test_route_goes_through_the_hole_and_its_narrow_part_is_there() -> None:
    g = _guide(plate_with_holes([(30.0, -20.0, 12.0)]))
    assert g is not None
    np.testing.assert_allclose(g.points[0], START, atol=g.pitch)
    np.testing.assert_allclose(g.points[-1], GOAL, atol=g.pitch)
    inside = np.abs(g.points[:, 0]) < 5.0
    assert inside.any()
    lateral = np.linalg.norm(g.points[inside, 1:] - [30.0, -20.0], axis=1)
    assert np.all(lateral < 12.0)
    # the narrow part holds the hole, where the route runs along x
    narrow = g.points[g.narrow]
    assert np.abs(narrow[:, 0]).min() < 5.0
    j = g.narrow[np.argmin(np.abs(narrow[:, 0]))]
    assert abs(g.tangents[j, 0]) > 0.9
    np.testing.assert_allclose(g.weights.sum(), 1.0)


def test_no_guide_without_a_route_or_without_a_narrow_part() -> None:
    assert _guide(plate_with_holes([])) is None  # a closed plate: no route
    far = box((10.0, 10.0, 10.0), (0.0, 95.0, 95.0))  # nothing near the straight route
    assert _guide(far, radius=5.0) is None


def test_reroute_takes_the_other_hole_then_comes_back() -> None:
    plate = plate_with_holes([(50.0, 0.0, 14.0), (-50.0, 0.0, 11.0)])
    g = _guide(plate)
    assert g is not None

    def hole_y(guide: WorkspaceGuide) -> float:
        inside = np.abs(guide.points[:, 0]) < 5.0
        return float(np.mean(guide.points[inside, 1]))

    assert hole_y(g) > 30.0  # the wider hole first
    g2 = g.reroute()
    assert g2 is not None and hole_y(g2) < -30.0
    g3 = g2.reroute()  # both blocked: the blocks are lifted
    assert g3 is not None and hole_y(g3) > 30.0


def test_build_is_deterministic_and_marks_every_triangle() -> None:
    plate = plate_with_holes([(0.0, 0.0, 12.0)])
    a, b = _guide(plate), _guide(plate)
    assert a is not None and b is not None
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.weights, b.weights)
    tri = np.array([[[0.5, 0.5, 0.5], [9.5, 0.5, 0.5], [0.5, 9.5, 9.5]]])
    grid = mark_surfaces(tri, np.zeros(3), 1.0, (10, 10, 10))
    assert grid[0, 0, 0] and grid[9, 0, 0] and grid[0, 9, 9]
    assert grid[4, 4, 4]  # a point inside the triangle
    assert not grid[9, 9, 0]


def test_marks_exactly_the_voxels_of_the_barycentric_samples() -> None:
    """Every triangle is sampled at i/n, j/n (i + j <= n, n = its longest edge / pitch,
    rounded up) and exactly the voxels holding a sample are marked: triangles of several
    sizes, sampled together by subdivision count, against a plain loop."""
    rng = np.random.default_rng(2)
    tris = rng.uniform(-20.0, 20.0, (40, 3, 3)) * rng.choice([0.05, 0.3, 1.0], (40, 1, 1))
    lo, pitch, shape = np.full(3, -15.0), 0.7, (40, 38, 42)
    want = reference_marks(tris, lo, pitch, shape)
    got = mark_surfaces(tris, lo, pitch, shape)
    assert want.sum() > 500
    assert np.array_equal(got, want)


def test_detour_is_about_one_through_a_straight_hole_and_more_round_a_far_one() -> None:
    straight = _guide(plate_with_holes([(0.0, 0.0, 14.0)]))
    far = _guide(plate_with_holes([(75.0, 75.0, 14.0)]))  # near the bounds' corner
    assert straight is not None and far is not None
    assert 1.0 <= straight.detour < 1.2
    # the route climbs to the hole and back: more than the straight 140 mm by far
    assert far.detour > 1.5 * straight.detour


def test_the_coarse_probe_reads_the_guides_detour_or_none_without_a_route() -> None:
    for hole in ((0.0, 0.0, 20.0), (75.0, 75.0, 20.0)):
        plate = plate_with_holes([hole])
        g = _guide(plate)
        probe = _coarse(plate)
        assert g is not None and probe is not None and probe.pitch > 1.9 * g.pitch
        assert abs(probe.detour - g.detour) < 0.15 * g.detour
    assert _coarse(plate_with_holes([])) is None  # no route
    # a hole the coarse grid cannot see (the guide's own grid sees it)
    small = plate_with_holes([(0.0, 0.0, 9.0)])
    assert _coarse(small) is None and _guide(small, radius=8.0) is not None


def _coarse(plate) -> WorkspaceGuide | None:
    return WorkspaceGuide.build(
        plate.triangles, LO, HI, START, GOAL, 41.0, max_cells=PROBE_CELLS, finer=False
    )


class CountingClock:
    """``time.perf_counter`` stand-in: 1 us per reading, counted."""

    def __init__(self) -> None:
        self.now = 1000.0
        self.readings = 0

    def __call__(self) -> float:
        self.readings += 1
        self.now += 1e-6
        return self.now


def test_the_build_stops_at_the_first_check_past_its_deadline(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The deadline is read between the stages and in their loops: a deadline passing at
    any of those readings stops the build right there (no further reading: nothing more
    is computed) with no guide. One never reached changes nothing, bit for bit."""
    plate = plate_with_holes([(30.0, -20.0, 12.0)])
    ref = _guide(plate)
    assert ref is not None
    clock = CountingClock()
    monkeypatch.setattr(time, "perf_counter", clock)
    full = WorkspaceGuide.build(plate.triangles, LO, HI, START, GOAL, 41.0, deadline=1e9)
    assert full is not None
    for name in ("points", "clearance", "tangents", "narrow", "weights", "voxels"):
        assert np.array_equal(getattr(full, name), getattr(ref, name)), name
    checks = clock.readings
    assert checks >= 10  # every stage, and inside the marking, distances and route
    for k in range(checks):
        clock.readings = 0
        deadline = clock.now + (k + 0.5) * 1e-6  # reading k + 1 is the first past it
        late = WorkspaceGuide.build(plate.triangles, LO, HI, START, GOAL, 41.0, deadline=deadline)
        assert late is None and clock.readings == k + 1, k
    # a guide keeps its deadline for reroute: past it, no new route
    g = WorkspaceGuide.build(plate.triangles, LO, HI, START, GOAL, 41.0, deadline=clock.now + 1.0)
    assert g is not None and g.reroute() is not None
    clock.now += 2.0
    assert g.reroute() is None
