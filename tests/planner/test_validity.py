"""The typed interface to the world: CertifyOptions reach every certified check as the
world's keyword options (the planner's, the motion validator's, the pipeline's)."""

from __future__ import annotations

import numpy as np
import pytest

from planner.motion import MotionValidator
from planner.options import PlannerOptions
from planner.rrt import solve
from planner.se3 import SE3Space
from planner.validity import CertifyOptions
from tests.planner.fakes import FakeWorld, RecordingWorld


def _space(world: FakeWorld) -> SE3Space:
    return SE3Space(world.reference_point, world.radius, [-100.0] * 3, [100.0] * 3)


A = np.array([-50.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
B = np.array([50.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


def test_keyword_options_leave_defaults_to_the_world() -> None:
    assert CertifyOptions().kwargs() == {}
    assert CertifyOptions(margin=0.25).kwargs() == {"margin": 0.25}
    opts = CertifyOptions.after_discrete(0.5)
    assert opts.kwargs() == {"margin": 0.5, "precheck_resolution_mm": 0.0}
    assert opts.with_budget(None) is opts
    assert opts.with_budget(200).kwargs() == {
        "margin": 0.5,
        "precheck_resolution_mm": 0.0,
        "max_queries": 200,
    }
    assert opts.kwargs() == {"margin": 0.5, "precheck_resolution_mm": 0.0}  # frozen


@pytest.mark.parametrize(
    "kw", [{"margin": -1.0}, {"precheck_resolution_mm": -0.5}, {"max_queries": 0}]
)
def test_bad_certify_options_are_refused(kw: dict[str, float]) -> None:
    with pytest.raises(ValueError, match=next(iter(kw))):
        CertifyOptions(**kw)


def test_the_motion_validator_passes_its_options_and_the_budget() -> None:
    world = RecordingWorld(visible=[])
    mv = MotionValidator(world, _space(world), 2.0, CertifyOptions(margin=1.0))
    assert mv.certify(A, B).free and mv.certify(A, B, budget=50).free
    assert world.seen == [{"margin": 1.0}, {"margin": 1.0, "max_queries": 50}]
    assert mv.certify_calls == 2 and mv.min_clearance > 1e9  # open space


def test_solve_certifies_with_the_given_options() -> None:
    """Every certified check of a search gets the options; tree edges and spans add their
    budgets (edge_budget / span_budget)."""
    world = RecordingWorld(visible=[((0.0, 0.0, 0.0), (5.0, 40.0, 40.0))])
    opts = PlannerOptions(step_size=20.0, resolution=2.0, seed=3, time_limit=20.0)
    res = solve(world, _space(world), A, B, opts, certify=CertifyOptions.after_discrete(0.3))
    assert res.solved and world.seen
    for seen in world.seen:
        assert seen["margin"] == 0.3 and seen["precheck_resolution_mm"] == 0.0
        assert seen.get("max_queries") in (None, opts.span_budget, opts.edge_budget)
    # the same options as keyword arguments of motion_is_free (what the world is given)
    world.seen.clear()
    kw = CertifyOptions.after_discrete(0.3).kwargs()
    assert kw == {"margin": 0.3, "precheck_resolution_mm": 0.0}
    again = solve(world, _space(world), A, B, opts, certify=CertifyOptions(**kw))
    np.testing.assert_array_equal(again.path, res.path)
