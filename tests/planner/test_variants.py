"""The variant table: the planner option reads it, solve dispatches through it, and a new
variant is one function and one entry."""

from __future__ import annotations

import numpy as np
import pytest

from geometry.errors import InputError
from geometry.schema import read_section
from planner import variants
from planner.options import PlannerOptions
from planner.rrt import solve
from planner.se3 import SE3Space
from planner.search import Search
from planner.variants import REACHED, VARIANTS, Core, Variant, variant_names
from tests.planner.fakes import FakeWorld

START = np.array([-60.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
GOAL = np.array([60.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


def _space(world: FakeWorld) -> SE3Space:
    return SE3Space(world.reference_point, world.radius, [-100.0] * 3, [100.0] * 3)


def straight_line(s: Core, it: int) -> bool:
    """A toy variant: connect the start tree straight to the goal, every iteration."""
    status, i = s.connect(0, s.goal, s.goal_center)
    return status == REACHED and s.found(s.path_indices(i, 0))


def test_the_built_in_variants_are_the_option_s_choices() -> None:
    assert variant_names() == ("rrtconnect", "rrt")
    assert PlannerOptions().planner == variant_names()[0]  # the first entry is the default
    with pytest.raises(ValueError, match="one of 'rrtconnect', 'rrt'"):
        PlannerOptions(planner="straight")


def test_a_new_variant_is_one_function_and_one_entry(monkeypatch: pytest.MonkeyPatch) -> None:
    """Registered, the option accepts it (in code and in a problem file) and solve runs it;
    in open space it solves at the first iteration with one certified straight path."""
    calls: list[int] = []

    def step(s: Core, it: int) -> bool:
        calls.append(it)
        return straight_line(s, it)

    monkeypatch.setitem(VARIANTS, "straight", Variant(step, "a straight line"))
    opts = PlannerOptions(planner="straight", step_size=30.0, resolution=2.0, time_limit=10.0)
    kw = read_section(PlannerOptions, {"planner": "straight"}, "p.toml", "planner")
    assert kw == {"planner": "straight"}
    world = FakeWorld(visible=[])
    res = solve(world, _space(world), START, GOAL, opts)
    assert res.solved and calls == [1] and res.iterations == 1
    np.testing.assert_array_equal(res.path[[0, -1]], [START, GOAL])
    # without its entry the name is refused again, naming the key and the value
    monkeypatch.delitem(VARIANTS, "straight")
    with pytest.raises(InputError, match="p.toml: planner.planner must be one of"):
        read_section(PlannerOptions, {"planner": "straight"}, "p.toml", "planner")


def test_a_variant_that_never_succeeds_stops_at_the_iteration_limit(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(VARIANTS, "idle", Variant(lambda s, it: False, "does nothing"))
    world = FakeWorld(visible=[])
    res = solve(world, _space(world), START, GOAL, PlannerOptions(planner="idle", max_iterations=7))
    assert not res.solved and res.iterations == 7 and res.path is None


def test_the_search_core_implements_what_variants_use() -> None:
    """Every member of the Core protocol exists on planner.search.Search."""
    world = FakeWorld(visible=[])
    s = Search(world, _space(world), START, GOAL, PlannerOptions())
    members = {n for n in vars(Core) if not n.startswith("_")} | set(Core.__annotations__)
    assert members >= {"extend", "connect", "found", "opts", "goal", "active"}
    missing = [n for n in sorted(members) if not hasattr(s, n)]
    assert missing == []
    for name in ("balance", "goal_bias", "guide_fraction", "guide_after", "explore_fraction"):
        assert hasattr(s.opts, name) and name in vars(variants.Settings)
