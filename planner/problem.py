"""Problem files (TOML): scene, moving body, start, goal, bounds and planner options.

Layout (every section optional except the two top-level keys)::

    scene = "../build/scene.json"      # relative to the problem file's folder: a scene.json,
                                       # an OMPL.app .cfg or a .toml of [[bodies]]
    moving = "primary_shaft_assembly"
    # or, instead of scene: the bodies' mesh files here (geometry.scene_sources)
    # [[bodies]]
    # name = "peg"; mesh = "peg.stl"; position = [...]; rotation_deg = [...]

    [world]                            # geometry.world_options: workbench on/off/height,
    workbench = true                   # open meshes, the reference point

    [start]                            # default: the body's placement in the scene
    pose = [x, y, z, qw, qx, qy, qz]   # or: position = [x, y, z], rotation_deg = [rx, ry, rz]
    liftoff_mm = 3.0                   # and the options of StartSpec

    [goal]                             # default: at rest on the bench beside the case
    side = "+y"                        # the options of planner.goal.GoalSpec, or
    # pose = [...] / position + rotation_deg: an explicit goal instead

    [bounds]                           # planner.bounds.BoundsSpec
    [planner]                          # planner.options.PlannerOptions
    [shortcut]                         # planner.shortcut.ShortcutOptions
    [trajectory]                       # planner.trajectory.TrajectoryOptions

Each option is declared once, on its dataclass field (``geometry.schema.option``: key,
unit, check, help); ``SECTIONS`` maps the file's sections to those dataclasses, and the
loader, the command-line overrides (``apply_overrides``, ``apply_settings``), plan.json's
``options`` block and the README's options table (``options_table``) are derived from
them (``[world]``'s dataclass is ``geometry.world_options.WorldOptions``, declared the
same way: geometry may not import the planner, so the declarations live in
``geometry.schema``). An OMPL.app ``.cfg`` is a problem too
(``planner.omplapp_problem.load_any_problem``). Angles in the file are degrees
(OpenSCAD's ``rotate([rx, ry, rz])`` order); everything inside is mm and radians.
Every error is an ``InputError`` of one line naming the file, the dotted key and the
value.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry import pose as P
from geometry.errors import InputError
from geometry.formats.poses import QUAT_TOL
from geometry.schema import (
    MAX_LENGTH_MM,
    Number,
    Vector,
    check_fields,
    check_value,
    declared,
    docs_rows,
    option,
    parse_override,
    parse_setting,
    read_section,
    to_table,
)
from geometry.text_input import parse_toml, read_text_file
from geometry.world_options import WorldOptions, defaults_for_scene, read_world_options
from planner.bounds import BoundsSpec
from planner.goal import GoalSpec
from planner.options import LENGTH, PlannerOptions
from planner.shortcut import ShortcutOptions
from planner.trajectory import TrajectoryOptions

__all__ = [
    "Problem",
    "StartSpec",
    "SECTIONS",
    "load_problem",
    "apply_overrides",
    "apply_settings",
    "options_table",
    "rotation_deg_to_quat",
    "locate_error",
]

#: keys of [start] and [goal] that give a pose (read here, not declared options)
POSE_KEYS = ("pose", "position", "rotation_deg")
POSE = Vector(7)
POSITION = Vector(3)
ROTATION_DEG = Vector(3)


@dataclass(frozen=True)
class StartSpec:
    """How planning leaves the start (``[start]`` besides its pose), declared once."""

    liftoff: float = option(
        "liftoff_mm",
        0.0,
        Number(0.0, MAX_LENGTH_MM),
        unit="mm",
        help="continue the release out of a touching start this much further before "
        "planning (0: off)",
    )
    release_clearance: float | None = option(
        "release_clearance_mm",
        None,
        LENGTH,
        unit="mm",
        help="the release out of a touching start ends this far from everything (beyond "
        "planner.clearance_mm)",
        none_means="derived from the body radius (planner.scale_defaults)",
    )
    release_travel: float | None = option(
        "release_travel_mm",
        None,
        LENGTH,
        unit="mm",
        help="longest release segment searched (body-point travel)",
        none_means="derived from the body radius (planner.scale_defaults)",
    )

    def __post_init__(self) -> None:
        check_fields(self)

    def release_given(self) -> tuple[tuple[str, float], ...]:
        """The release lengths given (``release_clearance``, ``release_travel``: mm), for
        ``planner.scale_defaults.derive``."""
        names = ("release_clearance", "release_travel")
        return tuple((n, float(getattr(self, n))) for n in names if getattr(self, n) is not None)


#: the problem file's option sections and the dataclass each one fills
SECTIONS: dict[str, type] = {
    "world": WorldOptions,
    "start": StartSpec,
    "goal": GoalSpec,
    "bounds": BoundsSpec,
    "planner": PlannerOptions,
    "shortcut": ShortcutOptions,
    "trajectory": TrajectoryOptions,
}
TOP_KEYS = ("scene", "bodies", "moving", *SECTIONS)
#: the Problem field of each section
FIELDS = {
    "world": "world",
    "start": "start_spec",
    "goal": "goal_spec",
    "bounds": "bounds",
    "planner": "planner",
    "shortcut": "shortcut",
    "trajectory": "trajectory",
}


@dataclass(frozen=True, eq=False)
class Problem:
    """A validated problem file. Poses are (7,) arrays or None for the defaults."""

    source: Path
    scene: Path
    moving: str
    start: NDArray[np.float64] | None
    goal: NDArray[np.float64] | None
    start_spec: StartSpec
    goal_spec: GoalSpec
    bounds: BoundsSpec
    planner: PlannerOptions
    shortcut: ShortcutOptions
    trajectory: TrajectoryOptions
    world: WorldOptions = WorldOptions()
    #: the PlannerOptions fields the file (or the command line) gave; the others are
    #: defaults, some of them derived from the problem's scale (planner.scale_defaults)
    planner_given: frozenset[str] = frozenset()
    #: the problem-file keys (``planner.seed``, ``bounds.lo``) set on the command line
    #: (``apply_settings``, ``apply_overrides``): errors about them name the option, not
    #: the file (``locate_error``)
    overridden: frozenset[str] = frozenset()

    @property
    def liftoff_mm(self) -> float:
        """``start.liftoff_mm``."""
        return self.start_spec.liftoff

    @property
    def release_given(self) -> tuple[tuple[str, float], ...]:
        """``start.release_clearance_mm`` and ``release_travel_mm`` when given."""
        return self.start_spec.release_given()

    def options_json(self) -> dict[str, dict[str, Any]]:
        """plan.json's ``options``: the planner, shortcut and trajectory sections as
        problem-file tables (paste them back into a problem file)."""
        return {
            k: to_table(getattr(self, FIELDS[k])) for k in ("planner", "shortcut", "trajectory")
        }

    def to_json(self) -> dict[str, Any]:
        """Plain-data summary for plan.json's ``problem``."""

        def _l(a: NDArray[np.float64] | None) -> list[float] | None:
            return None if a is None else [float(x) for x in a]

        return {
            "file": str(self.source),
            "scene": str(self.scene),
            "world": self.world.to_json(),
            "moving": self.moving,
            "start": _l(self.start),
            "liftoff_mm": self.liftoff_mm,
            "goal": _l(self.goal),
            "goal_spec": to_table(self.goal_spec),
            "bounds": to_table(self.bounds, keep_none=True),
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


def _pose(src: str, section: str, table: dict[str, Any]) -> NDArray[np.float64] | None:
    """The pose a [start] or [goal] table gives (``pose``, or ``position`` with an optional
    ``rotation_deg``), or None."""
    where = f"{src}: {section}"
    if "pose" in table:
        if "position" in table or "rotation_deg" in table:
            raise InputError(f"{where}.pose excludes {section}.position/rotation_deg")
        p = check_value(POSE, table["pose"], f"{where}.pose")
        n = float(np.linalg.norm(p[3:]))
        if not abs(n - 1.0) <= QUAT_TOL:  # the pose files' rule
            raise InputError(f"{where}.pose quaternion must be unit, norm {n!r}")
        return np.concatenate([p[:3], p[3:] / n])
    if "rotation_deg" in table and "position" not in table:
        raise InputError(f"{src}: missing {section}.position (given rotation_deg)")
    if "position" in table:
        pos = check_value(POSITION, table["position"], f"{where}.position")
        rot = check_value(
            ROTATION_DEG, table.get("rotation_deg", [0, 0, 0]), f"{where}.rotation_deg"
        )
        return np.concatenate([pos, rotation_deg_to_quat(list(rot))])
    return None


def _section(
    src: str, data: dict[str, Any], section: str, extra: Iterable[str] = ()
) -> tuple[Any, frozenset[str]]:
    """The dataclass of ``section`` read from the file's table (absent: the defaults) and
    the names of the fields the table gave."""
    cls = SECTIONS[section]
    kwargs = read_section(cls, data.get(section, {}), src, section, extra)
    try:
        return cls(**kwargs), frozenset(kwargs)
    except ValueError as e:  # a rule across fields (bounds.lo with bounds.hi)
        raise InputError(f"{src}: {e}") from None


def _read_toml(path: Path) -> dict[str, Any]:
    """The TOML table of the problem file ``path`` (``geometry.text_input``'s reading and
    one-line errors naming the file)."""
    return parse_toml(read_text_file(path, "problem file"), str(path))


def load_problem(path: str | Path) -> Problem:
    """Read and validate a problem file; raises InputError naming the file, key and value."""
    path = Path(path)
    src = str(path)
    data = _read_toml(path)
    for k in data:
        if k not in TOP_KEYS:
            raise InputError(f"{src}: unknown key {k!r} (allowed: {', '.join(sorted(TOP_KEYS))})")
    if "bodies" in data:  # the scene is this file's [[bodies]]
        if "scene" in data:
            raise InputError(f"{src}: scene and [[bodies]] exclude each other (give one)")
        data = {**data, "scene": path.name}
    for key in ("scene", "moving"):
        if key not in data:
            raise InputError(f"{src}: missing required key {key!r}")
        if not isinstance(data[key], str) or not data[key]:
            raise InputError(f"{src}: {key} must be a non-empty string, got {data[key]!r}")
    scene = Path(data["scene"])
    if not scene.is_absolute():
        scene = Path(os.path.normpath(path.parent / scene))
    specs = {  # [world] below: its defaults depend on the scene source
        k: _section(src, data, k, POSE_KEYS if k in ("start", "goal") else ())
        for k in SECTIONS
        if k != "world"
    }
    return Problem(
        source=path,
        scene=scene,
        moving=data["moving"],
        start=_pose(src, "start", data.get("start", {})),
        goal=_pose(src, "goal", data.get("goal", {})),
        world=read_world_options(src, data.get("world", {}), defaults_for_scene(scene)),
        planner_given=specs["planner"][1],
        **{FIELDS[k]: spec for k, (spec, _) in specs.items()},
    )


def _with(problem: Problem, section: str, where: str, **changes: Any) -> Problem:
    """``problem`` with fields of one section's dataclass replaced (checked again; a rule
    across fields broken is an InputError starting with ``where``); planner fields so
    set count as given (``planner_given``)."""
    name = FIELDS[section]
    given = problem.planner_given | (frozenset(changes) if section == "planner" else frozenset())
    keys = {f: opt.key for f, opt, _ in declared(SECTIONS[section])}
    overridden = problem.overridden | {f"{section}.{keys[f]}" for f in changes}
    try:
        spec = replace(getattr(problem, name), **changes)
    except ValueError as e:
        raise InputError(f"{where}: {e}") from None
    return replace(problem, **{name: spec}, planner_given=given, overridden=overridden)


#: the leading key of a problem-level error (``start: pose ... is outside the bounds``,
#: ``planner.clearance_mm = 2: the goal is only ...``, ``trajectory: ... samples ...``)
_LEADING_KEY = re.compile(r"^(goal approach|\w+(?:\.\w+)?)(?: = [^:]*)?: ")
#: leading keys whose value only the file (or the scene) gives, never the command line
_FILE_ONLY = ("start", "goal", "goal approach", "moving")
#: every leading key ``locate_error`` knows: the sections and their declared keys
_KEYS = frozenset(
    [*_FILE_ONLY, *SECTIONS]
    + [f"{sec}.{opt.key}" for sec, cls in SECTIONS.items() for _, opt, _ in declared(cls)]
)


def locate_error(problem: Problem, message: str) -> str:
    """``message`` prefixed with the problem file's path when it begins with a
    problem-level key (``start: ...``, ``bounds.around: ...``, ``planner.clearance_mm =
    2: ...``) that the command line did not set (``Problem.overridden``: then the
    message, naming the option, is right as it is); any other message unchanged."""
    m = _LEADING_KEY.match(message)
    if m is None or m.group(1) not in _KEYS:
        return message
    key = m.group(1)
    if key not in _FILE_ONLY and any(
        k == key or k.startswith(key + ".") for k in problem.overridden
    ):
        return message
    return f"{problem.source}: {message}"


def apply_overrides(
    problem: Problem, seed: Any = None, time_limit: Any = None, planner: Any = None
) -> Problem:
    """The problem with the command line's ``--seed``, ``--time-limit`` and ``--planner``
    applied (strings or values), each parsed and checked by its declaration."""
    kw: dict[str, Any] = {}
    for name, value, flag in (
        ("seed", seed, "--seed"),
        ("time_limit", time_limit, "--time-limit"),
        ("planner", planner, "--planner"),
    ):
        if value is not None:
            kw[name] = parse_override(PlannerOptions, name, value, flag)
    return _with(problem, "planner", "command line", **kw) if kw else problem


def apply_settings(problem: Problem, settings: Iterable[str], flag: str = "--set") -> Problem:
    """The problem with ``SECTION.KEY=VALUE`` settings applied (problem-file keys,
    command-line values: ``planner.clearance_mm=0.25``, ``bounds.lo=-10,-10,0``); a later
    setting of the same key wins, and each section's rules across fields (bounds.lo with
    bounds.hi) are checked once its settings are all in."""
    changes: dict[str, dict[str, Any]] = {}
    for text in settings:
        section, name, value = parse_setting(SECTIONS, text, flag)
        changes.setdefault(section, {})[name] = value
    for section, kw in changes.items():
        problem = _with(problem, section, flag, **kw)
    return problem


def options_table() -> list[str]:
    """The README's options table (Markdown rows), from the declarations; the lengths
    ``planner.scale_defaults`` derives when a file does not give them show their rule."""
    from planner.scale_defaults import PLANNER_FIELDS, RULES

    fields = {name: "planner" for name in PLANNER_FIELDS}
    fields.update(release_clearance="start", release_travel="start")
    return docs_rows(
        SECTIONS, {f"{sec}.{name}": f"{RULES[name][0]} †" for name, sec in fields.items()}
    )
