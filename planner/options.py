"""The planner's options (``[planner]`` of a problem file), each declared once.

Every field carries its problem-file key, unit, check and help text (``geometry.schema``):
the problem loader, the command-line overrides, plan.json's ``options`` block and the
README's options table are derived from these declarations. Lengths are body-point
displacements in mm (the SE(3) metric), times in s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from geometry.schema import (
    MAX_COUNT,
    MAX_LENGTH_MM,
    MAX_TIME_S,
    MIN_STEP_MM,
    Choice,
    Flag,
    Integer,
    Number,
    check_fields,
    option,
    to_table,
)
from planner.variants import variant_names

__all__ = ["PlannerOptions", "EDGE_POLICIES", "LENGTH", "STEP", "FRACTION"]

EDGE_POLICIES = ("lazy", "certified")
#: a length (mm): > 0, at most 1 km
LENGTH = Number(0.0, MAX_LENGTH_MM, lo_open=True)
#: a step or check spacing (mm): at least 1 um
STEP = Number(MIN_STEP_MM, MAX_LENGTH_MM)
#: a distance that may be 0 (mm)
DISTANCE = Number(0.0, MAX_LENGTH_MM)
#: a share of iterations or samples
FRACTION = Number(0.0, 1.0)
#: a count that may be 0, and one that may not
COUNT = Integer(0, MAX_COUNT)
POSITIVE_COUNT = Integer(1, MAX_COUNT)


@dataclass(frozen=True)
class PlannerOptions:
    """Planner settings; see each field's ``help`` (``geometry.schema.declared``) or the
    README's options table. Direct construction checks every field (ValueError)."""

    planner: str = option(
        "planner",
        "rrtconnect",
        Choice(variant_names),
        help="the search (planner.variants): RRT-Connect with two trees, or plain RRT "
        "with goal bias",
    )
    step_size: float = option(
        "step_size_mm", 60.0, STEP, unit="mm", help="longest tree edge (body-point displacement)"
    )
    goal_step_size: float | None = option(
        "goal_step_size_mm",
        200.0,
        STEP,
        unit="mm",
        help="the same for RRT-Connect's goal tree, which mostly grows in open space",
        none_means="step_size_mm",
    )
    resolution: float = option(
        "resolution_mm",
        8.0,
        STEP,
        unit="mm",
        help="spacing of the discrete checks along tree edges (a filter: paths are certified)",
    )
    goal_bias: float = option(
        "goal_bias", 0.05, FRACTION, help="share of plain-RRT samples that are the goal"
    )
    time_limit: float = option(
        "time_limit_s",
        60.0,
        Number(0.0, MAX_TIME_S, lo_open=True),
        unit="s",
        help="the search and the certification of the path it finds stop after this long "
        "(no path certified within it: exit 3); shortening and the trajectory come after it",
    )
    seed: int = option(
        "seed",
        1,
        Integer(0, MAX_COUNT),
        help="random seed: equal seeds and options give byte-identical path.csv and trajectory.csv",
    )
    max_iterations: int = option(
        "max_iterations", 10_000_000, POSITIVE_COUNT, help="planning stops after this many"
    )
    edge_policy: str = option(
        "edge_policy",
        "lazy",
        Choice(EDGE_POLICIES),
        help="'lazy': tree edges checked discretely, certified once on a solution; "
        "'certified': every edge certified when added",
    )
    gaussian_sigma: float = option(
        "gaussian_sigma_mm",
        30.0,
        LENGTH,
        unit="mm",
        help="scale of the Gaussian obstacle-boundary samples",
    )
    gaussian_fraction: float = option(
        "gaussian_fraction", 0.0, FRACTION, help="share of Gaussian obstacle-boundary samples"
    )
    balance: bool = option(
        "balance", True, Flag(), help="RRT-Connect extends the smaller tree (else they alternate)"
    )
    presmooth: bool = option(
        "presmooth",
        True,
        Flag(),
        help="shorten a found path under the discrete check before certifying it",
    )
    span_budget: int = option(
        "span_budget",
        200,
        POSITIVE_COUNT,
        unit="queries",
        help="query budget of the certified check of a pre-shortened span (past it the "
        "span is split)",
    )
    edge_budget: int = option(
        "edge_budget",
        5000,
        POSITIVE_COUNT,
        unit="queries",
        help="query budget of the certified check of a tree edge (past it the edge fails)",
    )
    escape: bool = option(
        "escape", True, Flag(), help="straight escape moves out of a tight start or goal"
    )
    escape_after: int = option(
        "escape_after",
        2000,
        COUNT,
        help="escape moves start once this many iterations found no path",
    )
    escape_clearance: float = option(
        "escape_clearance_mm",
        2.0,
        DISTANCE,
        unit="mm",
        help="a root closer than this to an obstacle gets escape moves",
    )
    escape_step: float = option(
        "escape_step_mm", 10.0, STEP, unit="mm", help="step of the escape chains"
    )
    escape_length: float | None = option(
        "escape_length_mm",
        None,
        LENGTH,
        unit="mm",
        help="longest escape chain",
        none_means="twice the body radius",
    )
    clearance: float = option(
        "clearance_mm",
        0.0,
        DISTANCE,
        unit="mm",
        help="every certified motion after the release keeps at least this distance from "
        "every body and the bench (0: not touching is enough)",
    )
    explore_fraction: float = option(
        "explore_fraction",
        0.0,
        FRACTION,
        help="share of KPIECE-style projection-cell expansions (planner.projection)",
    )
    explore_range: float | None = option(
        "explore_range_mm",
        None,
        LENGTH,
        unit="mm",
        help="reach of an expansion",
        none_means="half the body radius",
    )
    explore_cell: float | None = option(
        "explore_cell_mm",
        None,
        STEP,
        unit="mm",
        help="projection cell size",
        none_means="1/20 of the bounds' largest side",
    )
    guide_fraction: float = option(
        "guide_fraction",
        0.2,
        FRACTION,
        help="share of RRT-Connect iterations aimed at the workspace passage (planner.guide)",
    )
    guide_after: int = option(
        "guide_after", 1000, COUNT, help="guided iterations start once this many found no path"
    )
    guide_early_after: int = option(
        "guide_early_after",
        200,
        COUNT,
        help="once this many found no path the route is read on a coarse grid, and guided "
        "iterations start then if it is a detour (guide_detour)",
    )
    guide_detour: float = option(
        "guide_detour",
        2.0,
        Number(1.0, 1e6),
        help="route length over the straight start-goal distance from which the guide starts "
        "early (a maze: the workspace route winds)",
    )
    guide_tries: int = option(
        "guide_tries",
        8,
        Integer(0, 10_000, hi_open=False),
        help="perturbations of a passage pose that collides",
    )
    guide_patience: int = option(
        "guide_patience",
        200,
        POSITIVE_COUNT,
        help="guided iterations before the route's bottleneck is blocked and another route taken",
    )

    def __post_init__(self) -> None:
        check_fields(self)

    def to_json(self) -> dict[str, Any]:
        """plan.json's ``options.planner``: the problem-file table (None fields left out)."""
        return to_table(self)
