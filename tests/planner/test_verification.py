"""planner.verification, the home of verify's rules: it prints nothing, reports a long
check to its callback in order, refuses bad input before any check, and finds the first
failing segment."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from geometry.errors import InputError
from geometry.formats.path_csv import write_path
from geometry.formats.plan_json import Plan, Release, write_plan
from planner.verification import (
    SCENE_SIZES,
    Progress,
    ReleaseChecked,
    VerifyInput,
    prepare,
    run_checks,
    verify_file,
)
from tests.planner.scenes import box, write_scene

START = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


@pytest.fixture()
def scene(tmp_path: Path) -> Path:
    """A 10 mm cube at the origin and a 20 mm thick wall centred 50 mm along +x."""
    return write_scene(
        tmp_path / "scene",
        {
            "cube": (box((10.0, 10.0, 10.0)), np.eye(4)),
            "wall": (box((20.0, 100.0, 100.0), (50.0, 0.0, 0.0)), np.eye(4)),
        },
    )


def _path(folder: Path, *xs: float) -> Path:
    f = folder / "path.csv"
    write_path(f, [START + [x, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0] for x in xs])
    return f


def test_reports_in_order_and_prints_nothing(scene: Path, tmp_path: Path, capsys) -> None:
    events: list[object] = []
    job = prepare(_path(tmp_path, 0.0, -5.0, -5.0, -10.0), scene=scene, moving="cube")
    out = run_checks(job, progress=events.append, progress_s=0.0)
    assert out.ok and out.checked == 3 and out.what == "segments" and out.scene == scene
    assert out.min_exact_clearance_mm == pytest.approx(35.0)  # the start: 35 mm from the wall
    assert 0.0 < out.min_clearance_mm <= 35.0 and out.elapsed_s > 0.0
    assert events[0] is job
    assert [(e.done, e.total) for e in events[1:]] == [(0, 3), (1, 3), (2, 3)]
    assert all(isinstance(e, Progress) for e in events[1:])
    assert capsys.readouterr() == ("", "")


def test_first_failing_segment(scene: Path, tmp_path: Path) -> None:
    out = verify_file(_path(tmp_path, 0.0, -5.0, 60.0), scene=scene, moving="cube")
    assert not out.ok and out.segment == 1 and out.pose is not None and out.s is not None
    assert out.reason == "collision or not certifiable" and out.min_exact_clearance_mm is None
    near = verify_file(_path(tmp_path, 0.0, -5.0), scene=scene, moving="cube", clearance_mm=40)
    assert not near.ok and near.reason == "closer than 40 mm, or not certifiable"


def test_a_release_stating_too_much_travel_is_refused_unchecked(
    scene: Path, tmp_path: Path
) -> None:
    f = _path(tmp_path, 0.0, -5.0)
    write_plan(
        tmp_path / "plan.json", Plan(release_segment=True, release=Release(contact_travel_mm=0.5))
    )
    events: list[object] = []
    out = verify_file(f, scene=scene, moving="cube", progress=events.append)
    assert not out.ok and out.segment == 0 and out.pose is None and events == []
    assert "0.5 mm of contact travel (more than --max-contact-travel-mm 0.01)" in out.reason
    ok = verify_file(
        f, scene=scene, moving="cube", max_contact_travel_mm=1.0, progress=events.append
    )
    assert isinstance(events[0], VerifyInput) and isinstance(events[1], ReleaseChecked)
    assert ok.ok, ok.reason


def test_bad_input_before_any_check(scene: Path, tmp_path: Path) -> None:
    f = _path(tmp_path, 0.0, -5.0, -10.0)
    with pytest.raises(InputError, match=r"3 poses, more than the limit of 2 \(--max-rows 2"):
        prepare(f, scene=scene, max_rows=2)
    with pytest.raises(InputError, match=f"beyond the limit of {SCENE_SIZES:g} scene sizes"):
        prepare(f, scene=scene, moving="cube", clearance_mm=1e9)
    with pytest.raises(InputError, match="--reference-point: .* from the moving body"):
        prepare(f, scene=scene, moving="cube", reference_point=(1e6, 0.0, 0.0))
    far = _path(tmp_path / "far", 0.0, -1e5)
    with pytest.raises(InputError, match=r"row 3: the reference point is"):
        prepare(far, scene=scene, moving="cube")
