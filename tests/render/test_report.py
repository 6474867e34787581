"""render.report: report.md section by section from a synthetic plan folder (no rendering)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from geometry.formats.plan_json import Limits, Reached, TrajectorySummary
from render.inputs import PlanOutputs, load_outputs
from render.report import SECTIONS, build_report, write_report
from render.report_text import FIGURES


@pytest.fixture
def outputs(plan_copy: Path) -> PlanOutputs:
    """The synthetic SM-465-like plan folder, loaded."""
    return load_outputs(plan_copy)


def _figure_files(out: Path, *stems: str) -> list[Path]:
    return [out / "figures" / f"{s}.{ext}" for s in stems for ext in ("png", "pdf")]


def test_the_report_is_its_sections_in_order(outputs: PlanOutputs) -> None:
    files = [*_figure_files(outputs.out_dir, "path"), outputs.out_dir / "animation.gif"]
    text = build_report(outputs, files, render_times={"path figure": 1.25})
    headings = [line for line in text.splitlines() if line.startswith("## ")]
    assert headings == [
        "## Problem",
        "## Method",
        "## Results",
        "## Figures",
        "## Rendering",
        "## Reproduce",
    ]
    # the table of sections decides the order: the same text, section by section
    assert [name for name, _ in SECTIONS][:2] == ["problem", "bodies"]
    assert text.startswith("# Taking the SM-465 mainshaft out of its case")
    assert "path figure 1.2 s" in text and "make plan        #" in text


def test_only_written_figures_are_linked(outputs: PlanOutputs) -> None:
    files = _figure_files(outputs.out_dir, "path", "kinematics")[:3]  # kinematics.pdf missing
    text = build_report(outputs, files)
    assert "![Path of the reference point](figures/path.png)" in text
    assert "([PDF](figures/path.pdf))" in text
    assert "figures/kinematics.png" in text and "figures/kinematics.pdf" not in text
    for stem, title, _ in FIGURES:
        if stem not in ("path", "kinematics"):
            assert f"### {title}\n" not in text
    assert "### Animation" not in text and "## Rendering" not in text


def test_another_scene_gets_the_generic_problem(outputs: PlanOutputs) -> None:
    world = {
        "workbench": False,
        "surface_only": True,
        "open_surfaces": ["wall"],
        "checked_on_open_surfaces": "their surfaces",
        "not_checked": "pieces wholly inside them",
        "scene_source": "cubicles.cfg",
        "scene_kind": "OMPL.app cfg",
    }
    plan = replace(
        outputs.plan,
        extra={**outputs.plan.extra, "world": world},
        problem={"goal": [1.0, 2.0, 3.0, 1.0, 0.0, 0.0, 0.0], "file": "p.toml"},
        release=None,
    )
    text = build_report(replace(outputs, moving="countershaft", plan=plan), [])
    assert text.startswith("# Moving `countershaft`: a certified path")
    assert "`cubicles.cfg` (OMPL.app cfg, 3 bodies)" in text and "with no workbench" in text
    assert "Open surfaces (not closed solids): wall; checked by their surfaces" in text
    assert "Goal pose (given):" in text
    assert "The start is free: no release segment was needed." in text
    assert "make plan PROBLEM=p.toml" in text
    assert "| `countershaft` (moving) |" in text


def test_planning_table_leaves_out_what_plan_json_lacks(outputs: PlanOutputs) -> None:
    plan = replace(outputs.plan, trajectory=None, timings={}, counts={}, message=None)
    text = build_report(replace(outputs, plan=plan), [])
    assert "| final path waypoints |" in text and "| message |" not in text
    assert "### Timings" not in text and "### Counts" not in text
    assert "trajectory: " not in text
    traj = TrajectorySummary(
        rest_to_rest_duration_s=9.5,
        rest_waypoints=(0, 2),
        limits=Limits(max_velocity_mm_s=100.0, max_jerk_mm_s3=2000.0),
        reached=Reached(velocity_mm_s=99.5, jerk_mm_s3=1500.0),
    )
    full = build_report(replace(outputs, plan=replace(outputs.plan, trajectory=traj)), [])
    assert "### Timings" in full and "| trajectory: stops at waypoints | 0, 2 |" in full
    assert "| trajectory: speed (mm/s), limit / largest bound reached | 100 / 99.5 |" in full
    assert "acceleration (mm/s²)" not in full  # no limit given: no row
    assert "stopping at every waypoint would take 9.5 s" in full


def test_write_report_writes_atomically(outputs: PlanOutputs, tmp_path: Path) -> None:
    folder = tmp_path / "report"
    folder.mkdir()
    dest = folder / "report.md"
    assert write_report(outputs, [], dest) == dest
    assert dest.read_text(encoding="utf-8") == build_report(outputs, [])
    assert [p.name for p in folder.iterdir()] == ["report.md"]  # no temporary left
