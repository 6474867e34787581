"""Planner lengths that scale with the problem: derived from the moving body's radius and
the workspace when the problem file does not give them.

Fixed lengths in mm (60 mm steps, an 8 mm discrete resolution, ...) suit a body of about
50 mm radius: OMPL.app's cubicles, Easy, Abstract, Home and Twistycool robots (radius 47
to 53 units), on which they were measured to work. On a problem ten times smaller they
are wrong: OMPL.app's bugtrap (robot radius 6, bounds 64 across) with an 8-unit discrete
check found paths that mostly failed certification. Here each length is a fraction of
the body radius ``r`` (about the reference point) that gives the fixed value at r = 50,
capped by a fraction of the workspace ``w`` (the longest edge of the reference-point
bounds) for a body large in its workspace::

    step_size          min(1.2 r, w / 5)      r = 50: 60
    goal_step_size     min(4 r, w / 2)        r = 50: 200
    resolution         min(r / 6.25, w / 50)  r = 50: 8
    escape_step        1.25 x resolution      r = 50: 10 (and 10 from a given 8)
    release clearance  min(0.5, r / 20)       r >= 10: 0.5
    release travel     min(20, 2 r)           r >= 10: 20

The release's lengths (how far from everything the release out of a touching start ends,
and the longest release segment searched) only shrink from the fixed values. A value
the problem gives is kept (the escape step follows a given resolution): the SM-465's
file gives the lengths measured on it (radius 166 mm, a cluttered start: finer steps
than the rule's), and the rule reproduces its escape step and release. ``derive``
returns the options used and, per length, whether it was given or derived and by which
rule: plan.json records it (``scale_defaults``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from planner.options import PlannerOptions

__all__ = ["RULES", "Scale", "ScaledDefaults", "derive"]


@dataclass(frozen=True)
class Scale:
    """What the defaults scale with: the body ``radius`` about the reference point and
    the ``workspace`` (the longest edge of the reference-point bounds), both mm."""

    radius: float
    workspace: float

    @classmethod
    def of(cls, radius: float, lo: ArrayLike, hi: ArrayLike) -> Scale:
        """The scale of a body of ``radius`` in the bounds ``lo``..``hi``."""
        span = np.asarray(hi, dtype=np.float64) - np.asarray(lo, dtype=np.float64)
        return cls(float(radius), float(span.max()))


Rule = Callable[[Scale, dict[str, float]], float]

#: name -> (rule text, rule); rules see the values settled so far (given or derived)
RULES: dict[str, tuple[str, Rule]] = {
    "step_size": ("min(1.2 r, w / 5)", lambda s, v: min(1.2 * s.radius, s.workspace / 5)),
    "goal_step_size": ("min(4 r, w / 2)", lambda s, v: min(4.0 * s.radius, s.workspace / 2)),
    "resolution": (
        "min(r / 6.25, w / 50)",
        lambda s, v: min(s.radius / 6.25, s.workspace / 50),
    ),
    "escape_step": ("1.25 x resolution", lambda s, v: 1.25 * v["resolution"]),
    "release_clearance": ("min(0.5, r / 20)", lambda s, v: min(0.5, s.radius / 20)),
    "release_travel": ("min(20, 2 r)", lambda s, v: min(20.0, 2 * s.radius)),
}
#: the lengths that are planner options (the release's two are the pipeline's)
PLANNER_FIELDS = ("step_size", "goal_step_size", "resolution", "escape_step")


@dataclass(frozen=True)
class ScaledDefaults:
    """The planner options with the scale-aware lengths filled in, the release's target
    clearance and longest segment (mm), and the record of every length."""

    planner: PlannerOptions
    release_clearance: float
    release_travel: float
    record: dict[str, Any]


def derive(
    options: PlannerOptions,
    given: frozenset[str],
    scale: Scale,
    release: Mapping[str, float] | None = None,
) -> ScaledDefaults:
    """Fill in every length of RULES not given from ``scale``: planner lengths named in
    ``given`` (PlannerOptions field names) keep ``options``' values, the release's in
    ``release`` (``release_clearance``, ``release_travel``) theirs. Returns the options
    used and the record ``{"radius_mm", "workspace_mm", "values": {name: {"value",
    "source", "rule"}}}``."""
    release = {} if release is None else dict(release)
    values: dict[str, float] = {}
    entries: dict[str, dict[str, Any]] = {}
    for name, (text, rule) in RULES.items():
        if name in given or name in release:
            values[name] = float(release[name] if name in release else getattr(options, name))
            entries[name] = {"value": values[name], "source": "given", "rule": None}
        else:
            values[name] = float(rule(scale, values))
            entries[name] = {"value": values[name], "source": "derived", "rule": text}
    planner = replace(options, **{k: values[k] for k in PLANNER_FIELDS})
    record = {
        "radius_mm": scale.radius,
        "workspace_mm": scale.workspace,
        "values": entries,
    }
    return ScaledDefaults(planner, values["release_clearance"], values["release_travel"], record)
