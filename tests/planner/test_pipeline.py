"""The pipeline around a touching start: the release, the lift-off, the required clearance,
and the final checks that now cover the release too."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from geometry.pose import displacement_bound
from planner.pipeline import (
    certify_options,
    full_path,
    plan_only,
    prepare,
    release_segment_count,
    run,
)
from planner.problem import load_problem
from planner.validity import CertifyOptions
from tests.planner.fakes import RecordingWorld, fake_setup
from tests.planner.scenes import box, resting_cube, write_scene

PROBLEM = """scene = "{scene}"
moving = "cube"
[start]
position = [0.0, 0.0, 5.0]
{start}
[goal]
position = [60.0, 0.0, 30.0]
[bounds]
lo = [-80.0, -80.0, -20.0]
hi = [80.0, 80.0, 80.0]
[planner]
seed = 2
time_limit_s = 20.0
step_size_mm = 30.0
resolution_mm = 1.0
{planner}
[shortcut]
iterations = 10
"""


@pytest.fixture(scope="module")
def resting(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 10 mm cube resting on a plate (face contact at z = 0), a post beside it."""
    return resting_cube(tmp_path_factory.mktemp("resting"))


def _setup(tmp_path: Path, scene: Path, start: str = "", planner: str = ""):
    p = tmp_path / "p.toml"
    p.write_text(PROBLEM.format(scene=scene, start=start, planner=planner))
    return prepare(load_problem(p))


def test_touching_start_gets_a_release_the_final_checks_cover(
    resting: Path, tmp_path: Path
) -> None:
    """The cube lifts off the plate leaving the contact at once; the final re-check and the
    dense trajectory check go over every sample pair, the release's included."""
    setup = _setup(tmp_path, resting)
    rel = setup.release
    assert rel is not None and rel.contact_travel_mm == 0.0
    np.testing.assert_allclose(rel.twist.v, [0.0, 0.0, 1.0], atol=1e-12)
    assert "release_s" in setup.timings and "start_contact_s" in setup.timings
    out = run(setup)
    assert out.path is not None
    np.testing.assert_array_equal(out.path[0], setup.start)
    np.testing.assert_array_equal(out.path[1], rel.end)
    assert out.dense_certified == len(out.trajectory.poses) - 1
    assert np.any(out.trajectory.segment == 0)


def test_a_failing_release_proof_is_caught(
    resting: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """post_process re-proves the release: a proof that fails there is an internal error."""
    import geometry.collision.release as release

    setup = _setup(tmp_path, resting)
    monkeypatch.setattr(
        release, "certify_release_motion", lambda *a, **k: {"ok": False, "reason": "test"}
    )
    with pytest.raises(RuntimeError, match="release segment 0"):
        run(setup)


def test_liftoff_continues_the_release(resting: Path, tmp_path: Path) -> None:
    """start.liftoff_mm continues the release's motion by that much, certified."""
    setup = _setup(tmp_path, resting, start="liftoff_mm = 4.0")
    rel = setup.release
    assert setup.liftoff is not None
    b = displacement_bound(rel.end, setup.liftoff, setup.world.reference_point, 1.0)
    assert b == pytest.approx(4.0, rel=1e-9)
    np.testing.assert_allclose(setup.liftoff[:2], rel.end[:2], atol=1e-12)
    out = run(setup)
    assert out.path is not None
    np.testing.assert_array_equal(out.path[2], setup.liftoff)


def test_required_clearance_with_a_release(resting: Path, tmp_path: Path) -> None:
    """planner.clearance_mm = 1: the release ends start.release_clearance_mm = 0.5 mm beyond
    it (1.5 mm), everything after the release keeps 1 mm."""
    setup = _setup(
        tmp_path, resting, start="release_clearance_mm = 0.5", planner="clearance_mm = 1.0"
    )
    assert setup.scale_record["values"]["release_clearance"]["source"] == "given"
    assert setup.release.target_clearance_mm == 1.5
    assert setup.world.clearance(setup.plan_start) >= 1.5
    out = run(setup)
    assert out.path is not None and out.min_clearance_mm >= 1.0


def test_a_two_segment_release_through_the_pipeline_and_verify(tmp_path: Path) -> None:
    """A cube on a pedestal under a ceiling 0.2 mm above it: the release goes up 0.08 mm,
    then out +x; both segments start the path, the final checks cover them, and verify's
    checks (planner.verification) accept the path with the release's two segments stated."""
    from planner.verification import check_poses

    scene = write_scene(
        tmp_path / "scene",
        {
            "cube": (box((10.0, 10.0, 10.0)), np.eye(4)),
            "pedestal": (box((10.0, 10.0, 10.0), (0.0, 0.0, -5.0)), np.eye(4)),
            "ceiling": (box((60.0, 100.0, 10.0), (-25.0, 0.0, 15.2)), np.eye(4)),
        },
    )
    setup = _setup(tmp_path, scene)
    rel = setup.release
    assert len(rel.waypoints) == 3 and rel.second["direction"] == "+x"
    out = run(setup)
    assert out.path is not None
    np.testing.assert_array_equal(out.path[:3], np.asarray(rel.waypoints))
    assert out.dense_certified == len(out.trajectory.poses) - 1
    assert check_poses(setup.world, out.path, True, 0.0, rel.contact_travel_mm, 2).ok


def test_plan_only_certifies_with_the_planner_s_options(tmp_path: Path) -> None:
    """A fake world in a hand-made Setup: the planner's certified checks skip the world's
    own pre-check and keep planner.clearance_mm as the margin (CertifyOptions)."""
    world = RecordingWorld(visible=[((0.0, 0.0, 0.0), (5.0, 40.0, 40.0))])
    start = np.array([-60.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    goal = np.array([60.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    planner = "clearance_mm = 0.4\nstep_size_mm = 20.0\nresolution_mm = 2.0\nseed = 3"
    setup = fake_setup(tmp_path, world, start, goal, planner)
    res = plan_only(setup)
    assert res.solved and world.seen
    assert all(s["margin"] == 0.4 and s["precheck_resolution_mm"] == 0.0 for s in world.seen)
    assert certify_options(0.4) == CertifyOptions(margin=0.4, precheck_resolution_mm=0.0)
    # full_path: a free start and an explicit goal add nothing around the planned middle
    np.testing.assert_array_equal(full_path(setup, res.path), res.path)
    assert release_segment_count(setup) == 0
