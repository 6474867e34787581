"""Scale-aware defaults: derived from the body radius and the workspace unless given."""

from __future__ import annotations

import pytest

from planner.rrt import PlannerOptions
from planner.scale_defaults import Scale, derive


def test_a_50_mm_body_gets_the_fixed_values() -> None:
    """The rules give the fixed defaults they were calibrated on at radius 50."""
    d = derive(PlannerOptions(), frozenset(), Scale(50.0, 800.0))
    o = d.planner
    assert (o.step_size, o.goal_step_size, o.resolution, o.escape_step) == pytest.approx(
        (60.0, 200.0, 8.0, 10.0)
    )
    assert (d.release_clearance, d.release_travel) == (0.5, 20.0)
    assert all(v["source"] == "derived" for v in d.record["values"].values())


def test_a_small_body_gets_proportionally_smaller_lengths() -> None:
    """Bugtrap's scale (radius 5.95, bounds 64.1 across): ten times smaller, not 8 units."""
    d = derive(PlannerOptions(), frozenset(), Scale(5.95, 64.1))
    o = d.planner
    assert o.resolution == pytest.approx(5.95 / 6.25) and o.resolution < 1.0
    assert o.step_size == pytest.approx(1.2 * 5.95)
    assert o.goal_step_size == pytest.approx(4 * 5.95)
    assert o.escape_step == pytest.approx(1.25 * o.resolution)
    assert d.release_clearance == pytest.approx(5.95 / 20)
    assert d.release_travel == pytest.approx(11.9)
    assert d.record["radius_mm"] == 5.95 and d.record["workspace_mm"] == 64.1


def test_the_workspace_caps_a_body_large_in_it() -> None:
    o = derive(PlannerOptions(), frozenset(), Scale(100.0, 200.0)).planner
    assert (o.step_size, o.goal_step_size, o.resolution) == pytest.approx((40.0, 100.0, 4.0))


def test_given_values_are_kept_and_the_escape_step_follows_the_resolution() -> None:
    """The SM-465's file gives step 60, goal step 200, resolution 8: kept, and the derived
    escape step is its fixed 10 exactly (its path stays byte-identical); its release keeps
    0.5 mm and 20 mm."""
    given = PlannerOptions(step_size=60.0, goal_step_size=200.0, resolution=8.0)
    d = derive(given, frozenset({"step_size", "goal_step_size", "resolution"}), Scale(166.0, 990))
    assert d.planner == given  # escape_step 10.0 == the dataclass default
    assert d.planner.escape_step == 10.0
    assert (d.release_clearance, d.release_travel) == (0.5, 20.0)
    values = d.record["values"]
    assert values["resolution"] == {"value": 8.0, "source": "given", "rule": None}
    assert values["escape_step"]["source"] == "derived"
    rel = derive(given, frozenset(), Scale(5.0, 50.0), {"release_clearance": 0.25})
    assert rel.release_clearance == 0.25
    assert rel.record["values"]["release_clearance"]["source"] == "given"
