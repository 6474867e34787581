"""Problem files (TOML): scene, moving body, start, goal, bounds and planner options.

Layout (every section optional except the two top-level keys)::

    scene = "../build/scene.json"      # relative to the problem file's folder
    moving = "primary_shaft_assembly"

    [start]                            # default: the body's placement in the scene
    pose = [x, y, z, qw, qx, qy, qz]   # or: position = [x, y, z], rotation_deg = [rx, ry, rz]
    liftoff_mm = 0.0                   # continue the release motion this far (0: off)

    [goal]                             # default: at rest on the bench beside the case
    side = "+y"                        # which wall of the static bodies' box
    distance_mm = 300.0                # reference point to the wall's outer face
    gap_mm = 0.5                       # lowest point above the bench (0 < gap <= 1)
    approach_height_mm = 300.0         # the set-down segment's length
    # pose = [...] / position + rotation_deg: an explicit goal instead

    [bounds]                           # default: static bodies' box grown by the body length
    lo = [x, y, z]                     # reference-point bounds (mm), both or neither
    hi = [x, y, z]
    around = ["case"]                  # bodies whose box is grown (default: all static)
    margin_mm = 330.0                  # default: the moving body's length

    [planner]
    planner = "rrtconnect"             # or "rrt"
    step_size_mm = 60.0
    goal_step_size_mm = 200.0          # RRT-Connect's goal tree (mostly in open space)
    resolution_mm = 8.0
    goal_bias = 0.05                   # plain RRT only
    time_limit_s = 60.0
    seed = 1
    max_iterations = 10000000
    edge_policy = "lazy"               # or "certified"
    balance = true                     # RRT-Connect grows the smaller tree
    presmooth = true                   # shorten (discrete) before certifying a found path
    gaussian_fraction = 0.0            # share of Gaussian obstacle-boundary samples
    gaussian_sigma_mm = 30.0
    escape = true                      # straight escape moves out of a tight start/goal
    escape_after = 2000                # ... when no path after this many iterations
    escape_clearance_mm = 2.0          # ... for a root closer than this to an obstacle
    escape_step_mm = 10.0
    # escape_length_mm = ...           # longest escape chain (default: 2 x body radius)
    clearance_mm = 0.0                 # keep at least this far from everything (0: off)
    guide_fraction = 0.2               # share of iterations aimed at the workspace passage
    guide_after = 1000                 # ... once this many iterations found no path
    guide_tries = 8                    # perturbations of a passage pose that collides
    guide_patience = 200               # ... then another route (bottleneck blocked)
    explore_fraction = 0.0             # share of KPIECE-style projection-cell expansions
    # explore_range_mm = ...           # their reach (default: half the body radius)
    # explore_cell_mm = ...            # their cell size (default: 1/20 of the bounds)

    [shortcut]
    iterations = 60
    partial_fraction = 0.5

    [trajectory]                       # limits on any body point (within the radius)
    max_velocity_mm_s = 100.0
    max_acceleration_mm_s2 = 200.0
    max_jerk_mm_s3 = 1000.0
    dt_s = 0.0333                      # sample spacing of trajectory.csv
    max_step_mm = 5.0                  # ... and at most this much body-point motion

Angles in the file are degrees (OpenSCAD's ``rotate([rx, ry, rz])`` order); everything
inside is mm and radians. Every error is an ``InputError`` naming the key and value.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry import pose as P
from geometry.errors import InputError
from planner.goal import SIDES, GoalSpec
from planner.options import EDGE_POLICIES, PlannerOptions
from planner.shortcut import ShortcutOptions
from planner.trajectory import TrajectoryOptions
from planner.variants import variant_names

__all__ = ["Problem", "load_problem", "apply_overrides", "rotation_deg_to_quat"]

TOP_KEYS = {"scene", "moving", "start", "goal", "bounds", "planner", "shortcut", "trajectory"}
POSE_KEYS = {"pose", "position", "rotation_deg"}
START_KEYS = POSE_KEYS | {"liftoff_mm"}
GOAL_KEYS = POSE_KEYS | {"side", "distance_mm", "gap_mm", "approach_height_mm"}
BOUNDS_KEYS = {"lo", "hi", "around", "margin_mm"}
PLANNER_KEYS = {
    "planner": "planner",
    "step_size_mm": "step_size",
    "goal_step_size_mm": "goal_step_size",
    "resolution_mm": "resolution",
    "goal_bias": "goal_bias",
    "time_limit_s": "time_limit",
    "seed": "seed",
    "max_iterations": "max_iterations",
    "edge_policy": "edge_policy",
    "gaussian_fraction": "gaussian_fraction",
    "gaussian_sigma_mm": "gaussian_sigma",
    "balance": "balance",
    "presmooth": "presmooth",
    "escape": "escape",
    "escape_after": "escape_after",
    "escape_clearance_mm": "escape_clearance",
    "escape_step_mm": "escape_step",
    "escape_length_mm": "escape_length",
    "clearance_mm": "clearance",
    "guide_fraction": "guide_fraction",
    "guide_after": "guide_after",
    "guide_tries": "guide_tries",
    "guide_patience": "guide_patience",
    "explore_fraction": "explore_fraction",
    "explore_range_mm": "explore_range",
    "explore_cell_mm": "explore_cell",
}
BOOLEAN = {"balance", "presmooth", "escape"}
SHORTCUT_KEYS = {"iterations": "iterations", "partial_fraction": "partial_fraction"}
TRAJECTORY_KEYS = {
    "max_velocity_mm_s": "max_velocity",
    "max_acceleration_mm_s2": "max_acceleration",
    "max_jerk_mm_s3": "max_jerk",
    "dt_s": "dt",
    "max_step_mm": "max_step_mm",
}
POSITIVE = {
    "step_size_mm",
    "goal_step_size_mm",
    "resolution_mm",
    "time_limit_s",
    "gaussian_sigma_mm",
    "max_velocity_mm_s",
    "max_acceleration_mm_s2",
    "max_jerk_mm_s3",
    "dt_s",
    "max_step_mm",
    "distance_mm",
    "approach_height_mm",
    "margin_mm",
    "escape_step_mm",
    "escape_length_mm",
    "explore_range_mm",
    "explore_cell_mm",
}
INTEGER = {
    "seed",
    "max_iterations",
    "iterations",
    "escape_after",
    "guide_after",
    "guide_tries",
    "guide_patience",
}
#: integers that may be 0
ZERO_OK = {"iterations", "escape_after", "guide_after", "guide_tries"}
NONNEGATIVE = {"escape_clearance_mm", "clearance_mm"}


@dataclass(frozen=True)
class Problem:
    """A validated problem file. Poses are (7,) arrays or None for the defaults."""

    source: Path
    scene: Path
    moving: str
    start: NDArray[np.float64] | None
    goal: NDArray[np.float64] | None
    goal_spec: GoalSpec
    bounds_lo: NDArray[np.float64] | None
    bounds_hi: NDArray[np.float64] | None
    bounds_around: tuple[str, ...] | None
    bounds_margin: float | None
    planner: PlannerOptions
    shortcut: ShortcutOptions
    trajectory: TrajectoryOptions
    liftoff_mm: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """Plain-data summary for plan.json."""

        def _l(a: NDArray[np.float64] | None) -> list[float] | None:
            return None if a is None else [float(x) for x in a]

        return {
            "file": str(self.source),
            "scene": str(self.scene),
            "moving": self.moving,
            "start": _l(self.start),
            "liftoff_mm": self.liftoff_mm,
            "goal": _l(self.goal),
            "goal_spec": {
                "side": self.goal_spec.side,
                "distance_mm": self.goal_spec.distance,
                "gap_mm": self.goal_spec.gap,
                "approach_height_mm": self.goal_spec.approach_height,
            },
            "bounds": {
                "lo": _l(self.bounds_lo),
                "hi": _l(self.bounds_hi),
                "around": None if self.bounds_around is None else list(self.bounds_around),
                "margin_mm": self.bounds_margin,
            },
        }


def rotation_deg_to_quat(rot_deg: list[float]) -> NDArray[np.float64]:
    """Quaternion (w, x, y, z) of OpenSCAD's ``rotate([rx, ry, rz])`` (degrees): Rz . Ry . Rx."""
    rx, ry, rz = (math.radians(float(a)) for a in rot_deg)

    def axis_q(ax: int, a: float) -> NDArray[np.float64]:
        q = np.zeros(4)
        q[0] = math.cos(a / 2)
        q[1 + ax] = math.sin(a / 2)
        return q

    q = P.quat_multiply(axis_q(2, rz), P.quat_multiply(axis_q(1, ry), axis_q(0, rx)))
    return P.quat_normalize(q)


def _where(section: str, key: str) -> str:
    return f"{section}.{key}" if section else key


def _number(src: str, section: str, key: str, value: Any) -> float | int:
    name = _where(section, key)
    if key in INTEGER:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{src}: {name} must be an integer, got {value!r}")
        if key != "seed" and value < (0 if key in ZERO_OK else 1):
            raise InputError(f"{src}: {name} must be positive, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{src}: {name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{src}: {name} must be finite, got {value!r}")
    if key in POSITIVE and v <= 0:
        raise InputError(f"{src}: {name} must be > 0, got {value!r}")
    if key in NONNEGATIVE and v < 0:
        raise InputError(f"{src}: {name} must be >= 0, got {value!r}")
    return v


def _vector(src: str, name: str, value: Any, n: int) -> NDArray[np.float64]:
    if (
        not isinstance(value, list)
        or len(value) != n
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    ):
        raise InputError(f"{src}: {name} must be a list of {n} numbers, got {value!r}")
    arr = np.array(value, dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{src}: {name} must be finite, got {value!r}")
    return arr


def _check_keys(src: str, section: str, table: Any, allowed: set[str] | dict[str, str]) -> None:
    if not isinstance(table, dict):
        raise InputError(f"{src}: [{section}] must be a table, got {table!r}")
    for k in table:
        if k not in allowed:
            raise InputError(
                f"{src}: unknown key {_where(section, k)!r} (allowed: {', '.join(sorted(allowed))})"
            )


def _pose(src: str, section: str, table: dict[str, Any]) -> NDArray[np.float64] | None:
    if "pose" in table:
        if "position" in table or "rotation_deg" in table:
            raise InputError(f"{src}: {section}.pose excludes {section}.position/rotation_deg")
        p = _vector(src, f"{section}.pose", table["pose"], 7)
        n = float(np.linalg.norm(p[3:]))
        if abs(n - 1.0) > 1e-6:
            raise InputError(f"{src}: {section}.pose quaternion must be unit, norm {n!r}")
        return np.concatenate([p[:3], p[3:] / n])
    if "rotation_deg" in table and "position" not in table:
        raise InputError(f"{src}: missing {section}.position (given rotation_deg)")
    if "position" in table:
        pos = _vector(src, f"{section}.position", table["position"], 3)
        rot = _vector(src, f"{section}.rotation_deg", table.get("rotation_deg", [0, 0, 0]), 3)
        return np.concatenate([pos, rotation_deg_to_quat(list(rot))])
    return None


def _options(src: str, section: str, table: dict[str, Any], keys: dict[str, str]) -> dict[str, Any]:
    _check_keys(src, section, table, keys)
    out: dict[str, Any] = {}
    for k, v in table.items():
        if k in BOOLEAN:
            if not isinstance(v, bool):
                raise InputError(f"{src}: {section}.{k} must be true or false, got {v!r}")
            out[keys[k]] = v
        elif k in ("planner", "edge_policy"):
            choices = {"planner": variant_names(), "edge_policy": EDGE_POLICIES}[k]
            if v not in choices:
                raise InputError(f"{src}: {section}.{k} must be one of {choices}, got {v!r}")
            out[keys[k]] = v
        else:
            out[keys[k]] = _number(src, section, k, v)
    return out


def load_problem(path: str | Path) -> Problem:
    """Read and validate a problem file; raises InputError naming the key and value."""
    path = Path(path)
    src = str(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{src}: problem file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{src}: cannot read problem file: {e}") from None
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{src}: not valid TOML: {e}") from None
    _check_keys(src, "", data, TOP_KEYS)
    for key in ("scene", "moving"):
        if key not in data:
            raise InputError(f"{src}: missing required key {key!r}")
        if not isinstance(data[key], str) or not data[key]:
            raise InputError(f"{src}: {key} must be a non-empty string, got {data[key]!r}")
    scene = Path(data["scene"])
    if not scene.is_absolute():
        scene = Path(os.path.normpath(path.parent / scene))

    start_t = data.get("start", {})
    _check_keys(src, "start", start_t, START_KEYS)
    start = _pose(src, "start", start_t)
    liftoff = 0.0
    if "liftoff_mm" in start_t:
        liftoff = float(_number(src, "start", "liftoff_mm", start_t["liftoff_mm"]))
        if liftoff < 0:
            raise InputError(f"{src}: start.liftoff_mm must be >= 0, got {start_t['liftoff_mm']!r}")

    goal_t = data.get("goal", {})
    _check_keys(src, "goal", goal_t, GOAL_KEYS)
    goal = _pose(src, "goal", goal_t)
    side = goal_t.get("side", "+y")
    if side not in SIDES:
        raise InputError(f"{src}: goal.side must be one of {SIDES}, got {side!r}")
    gkw: dict[str, Any] = {"side": side}
    for k, field_name in (
        ("distance_mm", "distance"),
        ("gap_mm", "gap"),
        ("approach_height_mm", "approach_height"),
    ):
        if k in goal_t:
            gkw[field_name] = _number(src, "goal", k, goal_t[k])
    if "gap_mm" in goal_t and not 0.0 < gkw["gap"] <= 1.0:
        raise InputError(f"{src}: goal.gap_mm must be in (0, 1], got {goal_t['gap_mm']!r}")
    goal_spec = GoalSpec(**gkw)

    b = data.get("bounds", {})
    _check_keys(src, "bounds", b, BOUNDS_KEYS)
    if ("lo" in b) != ("hi" in b):
        raise InputError(
            f"{src}: missing bounds.{'hi' if 'lo' in b else 'lo'} "
            "(bounds.lo and bounds.hi go together)"
        )
    lo = _vector(src, "bounds.lo", b["lo"], 3) if "lo" in b else None
    hi = _vector(src, "bounds.hi", b["hi"], 3) if "hi" in b else None
    if lo is not None and hi is not None and not np.all(hi > lo):
        raise InputError(
            f"{src}: bounds.hi must exceed bounds.lo on every axis, "
            f"got lo={b['lo']!r} hi={b['hi']!r}"
        )
    around = b.get("around")
    if around is not None and (
        not isinstance(around, list) or not around or not all(isinstance(x, str) for x in around)
    ):
        raise InputError(f"{src}: bounds.around must be a list of body names, got {around!r}")
    margin = _number(src, "bounds", "margin_mm", b["margin_mm"]) if "margin_mm" in b else None

    try:
        planner = PlannerOptions(**_options(src, "planner", data.get("planner", {}), PLANNER_KEYS))
        short = ShortcutOptions(
            **_options(src, "shortcut", data.get("shortcut", {}), SHORTCUT_KEYS)
        )
        traj = TrajectoryOptions(
            **_options(src, "trajectory", data.get("trajectory", {}), TRAJECTORY_KEYS)
        )
    except ValueError as e:
        raise InputError(f"{src}: {e}") from None
    return Problem(
        path,
        scene,
        data["moving"],
        start,
        goal,
        goal_spec,
        lo,
        hi,
        None if around is None else tuple(around),
        margin,
        planner,
        short,
        traj,
        liftoff,
    )


def apply_overrides(
    problem: Problem, seed: Any = None, time_limit: Any = None, planner: Any = None
) -> Problem:
    """The problem with CLI overrides (``--seed``, ``--time-limit``, ``--planner``) applied."""
    kw: dict[str, Any] = {}
    if seed is not None:
        try:
            kw["seed"] = int(str(seed), 10)
        except ValueError:
            raise InputError(f"--seed must be an integer, got {seed!r}") from None
    if time_limit is not None:
        try:
            t = float(time_limit)
        except ValueError:
            raise InputError(f"--time-limit must be a number, got {time_limit!r}") from None
        if not (t > 0 and math.isfinite(t)):
            raise InputError(f"--time-limit must be > 0, got {time_limit!r}")
        kw["time_limit"] = t
    if planner is not None:
        if planner not in variant_names():
            raise InputError(f"--planner must be one of {variant_names()}, got {planner!r}")
        kw["planner"] = planner
    return replace(problem, planner=replace(problem.planner, **kw)) if kw else problem
