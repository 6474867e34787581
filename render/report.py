"""``report.md``: the write-up beside the figures, with the numbers from plan.json.

plan.json is read as its typed record (``geometry.formats.plan_json.Plan``); only keys
the contract fixes are required, every other number is shown when present.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from geometry.formats.jsonio import json_text
from geometry.formats.plan_json import (
    DenseSamples,
    Limits,
    Plan,
    Reached,
    Separation,
    TrajectorySummary,
)
from render.inputs import PlanOutputs
from render.output import atomic_path
from render.report_text import FIGURES, INTEGRATED, SM465_MOVING, WROTE


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if v == 0.0:
            return "0"
        if abs(v) >= 1e5 or abs(v) < 1e-3:
            return f"{v:.4g}"
        return f"{v:,.3f}".rstrip("0").rstrip(".")
    if isinstance(v, int):
        return f"{v:,}"
    if isinstance(v, list | tuple) and all(isinstance(x, int | float) for x in v):
        return "(" + ", ".join(f"{float(x):.4g}" for x in v) + ")"
    if isinstance(v, dict | list):
        return "`" + json_text(v, separators=(", ", ": "))[:300] + "`"
    return str(v)


def _label(key: str) -> str:
    text = key.replace("_", " ")
    for unit, nice in (
        (" mm3", " (mm³)"),
        (" mm", " (mm)"),
        (" deg", " (°)"),
        (" s", " (s)"),
        (" rad", " (rad)"),
    ):
        if text.endswith(unit):
            return text[: -len(unit)] + nice
    return text


def _table(
    rows: list[tuple[str, Any]], header: tuple[str, str] = ("quantity", "value")
) -> list[str]:
    out = [f"| {header[0]} | {header[1]} |", "| --- | --- |"]
    out += [f"| {k} | {_fmt(v)} |" for k, v in rows if v is not None]
    return out


def _flat(prefix: str, d: Any, skip: tuple[str, ...] = ()) -> list[tuple[str, Any]]:
    if not isinstance(d, dict):
        return [(prefix, d)]
    rows: list[tuple[str, Any]] = []
    for k, v in d.items():
        if k in skip:
            continue
        name = f"{prefix} {_label(str(k))}".strip()
        if isinstance(v, dict):
            rows += _flat(name, v)
        else:
            rows.append((name, v))
    return rows


def _records(items: Any, keys: tuple[str, ...]) -> list[str]:
    """A markdown table of a list of dicts (only the given keys)."""
    if not isinstance(items, list) or not items or not all(isinstance(x, dict) for x in items):
        return []
    out = [
        "| " + " | ".join(_label(k) for k in keys) + " |",
        "| " + " | ".join("---" for _ in keys) + " |",
    ]
    for it in items:
        out.append("| " + " | ".join(_fmt(it.get(k)) if k in it else "" for k in keys) + " |")
    return out


def planner_name(plan: Plan) -> str:
    """The planner's display name from plan.json (``options.planner[.planner]``)."""
    opts = plan.options.get("planner", "rrtconnect")
    if isinstance(opts, dict):
        opts = opts.get("planner", "rrtconnect")
    return {"rrtconnect": "RRT-Connect", "rrt": "RRT"}.get(str(opts), str(opts))


def _summary(outputs: PlanOutputs) -> str:
    plan = outputs.plan
    planner = planner_name(plan)
    t_cert = plan.timing("to_certified_path_s")
    iters = plan.counts.get("iterations")
    shortened = plan.lengths.get("shortened")
    parts = [f"{planner} (seed {plan.seed})"]
    if t_cert is not None:
        parts.append(
            f"found a {'certified' if plan.certified else 'uncertified'} path "
            f"in **{_fmt(t_cert)} s**"
        )
    if iters is not None:
        parts.append(f"after {_fmt(iters)} iterations")
    text = " ".join(parts) + (
        f"; the trees hold {len(outputs.trees.start_poses):,} (start) and "
        f"{len(outputs.trees.goal_poses):,} (goal) vertices."
    )
    if shortened is not None:
        text += (
            f" After shortcutting the path has {len(outputs.path)} waypoints, moves the "
            f"reference point {_fmt(shortened.translation_mm)} mm and turns the "
            f"body {_fmt(shortened.rotation_deg)}° in all"
        )
    else:
        text += f" The path has {len(outputs.path)} waypoints"
    if plan.min_clearance_mm is not None:
        text += f"; its smallest clearance (after the release) is {_fmt(plan.min_clearance_mm)} mm"
    text += (
        f". The time-parameterised trajectory lasts "
        f"{_fmt(float(outputs.times[-1] - outputs.times[0]))} s"
    )
    r2r = None if plan.trajectory is None else plan.trajectory.rest_to_rest_duration_s
    if r2r:
        text += f" (stopping at every waypoint would take {_fmt(r2r)} s)"
    return text + "."


def _release(plan: Plan) -> list[str]:
    """The release section: contact travel, direction, clearance, and how it is proven."""
    rl = plan.release
    if rl is None:
        return ["The start is free: no release segment was needed."]
    sep = rl.separation or Separation()
    cert = rl.certificate
    dense = sep.dense or DenseSamples()
    second = rl.second_segment
    lines = [
        f"The release leaves every contact at once: it touches for "
        f"**{_fmt(rl.contact_travel_mm)} mm** of body-point travel (the distance to every "
        "obstacle is > 0 at every pose after the exact start).",
        "",
    ]
    rows: list[tuple[str, Any]] = [
        ("contact travel (mm)", rl.contact_travel_mm),
        ("separating direction", rl.direction),
        (
            "then",
            None if second is None else f"{second.direction}, {_fmt(second.travel_mm)} mm",
        ),
        ("release length, body-point travel (mm)", rl.distance_mm),
        ("clearance reached (mm)", rl.end_clearance_mm),
        ("target clearance (mm)", rl.target_clearance_mm),
        (f"feature pairs within {_fmt(sep.within_mm)} mm", sep.pairs),
        ("of them touching", sep.touching),
        ("smallest normal speed at the contacts (mm per mm)", sep.min_normal_speed),
        ("first part, shown to separate (mm)", sep.first_part_mm),
        ("proven distance at its end (mm)", sep.lower_bound_mm),
        ("exact distance samples in it", dense.samples),
        ("smallest exact distance there (mm)", dense.min_distance_mm),
        (
            "certified after it, from / to (mm)",
            None if cert is None else [cert.from_mm, cert.to_mm],
        ),
        ("certificate backend", None if cert is None else cert.backend),
        ("release time (s)", plan.timing("release_s")),
    ]
    lines += _table(rows)
    if rl.verification:
        lines += ["", f"How it is shown: {rl.verification}."]
    return lines


#: planner options shown in the report's planning table (the rest are in plan.json)
REPORTED_OPTIONS = (
    "planner",
    "step_size_mm",
    "resolution_mm",
    "goal_bias",
    "time_limit_s",
    "edge_policy",
    "clearance_mm",
)


def _trajectory_rows(traj: TrajectorySummary | None) -> list[tuple[str, Any]]:
    """The trajectory's rows of the planning table: durations, stops, blends, limits."""
    if traj is None:
        return []
    rows: list[tuple[str, Any]] = [
        (f"trajectory: {label}", value)
        for label, value in (
            ("rest-to-rest duration on the same path (s)", traj.rest_to_rest_duration_s),
            ("stops at waypoints", list(traj.rest_waypoints) or None),
            ("corner blends (each certified)", traj.blend_certificates),
            ("smallest clearance along the executed motion (mm)", traj.min_clearance_mm),
        )
        if value is not None
    ]
    lim, got = traj.limits or Limits(), traj.reached or Reached()
    for name, limit, reached in (
        ("speed (mm/s)", lim.max_velocity_mm_s, got.velocity_mm_s),
        ("acceleration (mm/s²)", lim.max_acceleration_mm_s2, got.acceleration_mm_s2),
        ("jerk (mm/s³)", lim.max_jerk_mm_s3, got.jerk_mm_s3),
    ):
        if limit is not None:
            rows.append(
                (
                    f"trajectory: {name}, limit / largest bound reached",
                    f"{_fmt(limit)} / {_fmt(reached)}",
                )
            )
    return rows


def _generic_problem(outputs: PlanOutputs, world: dict[str, Any]) -> str:
    """The problem paragraph of a scene other than the SM-465's."""
    scene = outputs.scene
    bench = (
        f"on a workbench (top at z = {_fmt(world.get('workbench_top_mm'))})"
        if world.get("workbench", True)
        else "with no workbench"
    )
    return (
        f"The scene `{world.get('scene_source', scene.path)}` "
        f"({world.get('scene_kind', 'scene')}, {len(scene.bodies)} bodies). The moving body "
        f"is **`{outputs.moving}`**; the others stay where they are, {bench}. Every motion "
        "between waypoints moves the reference point on a straight line and turns the body "
        "by slerp, exactly as the collision checks assume."
    )


def _sm465_problem(outputs: PlanOutputs) -> str:
    """The problem paragraph of the SM-465."""
    scene = outputs.scene
    return (
        f"The assembly `{scene.data.get('source', scene.path)}` is converted into exact meshes "
        f"({len(scene.bodies)} bodies). The moving body is **`{outputs.moving}`**; the others "
        "stay where they are, on a workbench. In the assembled start the mainshaft's helical "
        "gears touch their countershaft mates exactly and its tail runs out through the rear "
        "bore, so it can neither simply lift nor slide out: it has to be released from the "
        "contact, lifted, tilted and withdrawn through the open top of the case, then set down "
        "on the bench. Every motion between waypoints moves the reference point on a straight "
        "line and turns the body by slerp, exactly as the collision checks assume."
    )


@dataclass(frozen=True)
class _Context:
    """What the sections of report.md share: the written files (names relative to the
    output folder), the render times, and plan.json's ``world`` record."""

    files: tuple[Path, ...]
    rel: dict[str, str]
    render_times: dict[str, float] | None
    world: dict[str, Any]


Section = Callable[[PlanOutputs, _Context], list[str]]


def _problem(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """The title and the problem's paragraph (the SM-465's, or any other scene's)."""
    if outputs.moving != SM465_MOVING:
        title = f"# Moving `{outputs.moving}`: a certified path"
        text = _generic_problem(outputs, ctx.world)
    else:
        title = "# Taking the SM-465 mainshaft out of its case: a certified disassembly path"
        text = _sm465_problem(outputs)
    return [title, "", "## Problem", "", text]


def _bodies(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """The table of bodies: triangles and colour, the moving one marked."""
    lines = ["", "| body | triangles | colour (RGBA) |", "| --- | --- | --- |"]
    for name, b in outputs.scene.bodies.items():
        mark = " (moving)" if name == outputs.moving else ""
        lines.append(f"| `{name}`{mark} | {len(b.mesh.faces):,} | {_fmt(list(b.color))} |")
    return lines


def _open_surfaces(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """The open surfaces of the world and what is not checked on them (when any)."""
    w = ctx.world
    if not w.get("surface_only"):
        return []
    return [
        "",
        f"Open surfaces (not closed solids): {', '.join(w.get('open_surfaces', []))}; "
        f"checked by {w.get('checked_on_open_surfaces')}; {w.get('not_checked')}.",
    ]


def _goal(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """The goal: the given pose, or the resting-goal options and the pose they gave."""
    plan = outputs.plan
    goal_spec = plan.problem.get("goal_spec")
    if plan.problem.get("goal") is not None:  # given: the resting-goal spec is unused
        return ["", f"Goal pose (given): {_fmt(plan.goal_pose)}."]
    if isinstance(goal_spec, dict):
        spec = ", ".join(f"{_label(k)} {_fmt(v)}" for k, v in goal_spec.items())
        return ["", f"Goal: {spec}; goal pose {_fmt(plan.goal_pose)}."]
    return []


def _method(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """What we wrote, what we integrated, the versions."""
    lines = ["", "## Method", "", "What we wrote:", ""]
    lines += [f"* **{a}** — {b}" for a, b in WROTE]
    lines += ["", "What we integrated:", ""]
    lines += [f"* **{a}** — {b}" for a, b in INTEGRATED]
    versions = outputs.plan.versions
    if versions:
        lines += ["", "Versions: " + ", ".join(f"{k} {v}" for k, v in versions.items()) + "."]
    return lines


def _duration(outputs: PlanOutputs) -> float:
    return float(outputs.times[-1] - outputs.times[0])


#: the planning table's first rows: (label, value from the outputs); None values are left out
PLANNING_ROWS: tuple[tuple[str, Callable[[PlanOutputs], Any]], ...] = (
    ("certified (every segment re-checked)", lambda o: o.plan.certified),
    ("solved", lambda o: o.plan.solved),
    ("message", lambda o: o.plan.message),
    ("seed", lambda o: o.plan.seed),
    ("start tree vertices", lambda o: len(o.trees.start_poses)),
    ("goal tree vertices", lambda o: len(o.trees.goal_poses)),
    ("raw path waypoints", lambda o: len(o.trees.raw_path)),
    ("final path waypoints", lambda o: len(o.path)),
    ("minimum clearance along the path (mm)", lambda o: o.plan.min_clearance_mm),
    ("path starts with the release segment", lambda o: o.plan.release_segment),
    ("trajectory duration (s)", _duration),
)


def _results(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """The summary paragraph and the planning table (outcome, trajectory, options)."""
    plan = outputs.plan
    rows = [(label, value(outputs)) for label, value in PLANNING_ROWS]
    rows += _trajectory_rows(plan.trajectory)
    rows = [(k, ", ".join(map(str, v)) if isinstance(v, list) else v) for k, v in rows]
    opts = plan.options.get("planner")
    if isinstance(opts, dict):
        rows += [(f"option: {_label(k)}", v) for k, v in opts.items() if k in REPORTED_OPTIONS]
    elif plan.options:
        rows += _flat("option:", plan.options)
    return ["", "## Results", "", _summary(outputs), "", "### Planning", "", *_table(rows)]


#: the flat tables of plan.json's mappings: (heading, Plan attribute, column headers)
FLAT_TABLES = (
    ("Timings", "timings", ("stage", "seconds")),
    ("Counts", "counts", ("counter", "value")),
)


def _flat_tables(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """Timings and counts, one row per (nested) key."""
    lines: list[str] = []
    for heading, attr, header in FLAT_TABLES:
        values = getattr(outputs.plan, attr)
        if values:
            lines += ["", f"### {heading}", "", *_table(_flat("", values), header)]
    return lines


def _path_length(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """The raw and shortened paths' lengths, one column per quantity."""
    if not outputs.plan.lengths:
        return []
    lengths = {
        name: {k: x for k, x in v.to_json().items() if x is not None}
        for name, v in outputs.plan.lengths.items()
    }
    keys = list(dict.fromkeys(k for v in lengths.values() for k in v))
    lines = [
        "",
        "### Path length",
        "",
        "| | " + " | ".join(_label(k) for k in keys) + " |",
        "| --- | " + " | ".join("---" for _ in keys) + " |",
    ]
    for name, v in lengths.items():
        lines.append(f"| {name} | " + " | ".join(_fmt(v.get(k)) for k in keys) + " |")
    return lines


#: the columns of the start contact's obstacle table
CONTACT_COLUMNS = (
    "name",
    "in_collision",
    "distance_mm",
    "intersection_volume_mm3",
    "contact_count",
)


def _start_contact(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """The start's contact report, and one row per obstacle."""
    lines = ["", "### Start contact", ""]
    sc = outputs.plan.start_contact
    if not isinstance(sc, dict):
        return [*lines, _fmt(sc)]
    lines += _table(_flat("", sc, skip=("obstacles", "pose")))
    obstacles = _records(sc.get("obstacles"), CONTACT_COLUMNS)
    return lines + (["", *obstacles] if obstacles else [])


def _release_section(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """The release out of the touching start (``_release``)."""
    return ["", "### Release", "", *_release(outputs.plan)]


def _figures(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """Each written figure (``FIGURES``): title, image, caption, PDF link."""
    lines = ["", "## Figures", ""]
    for stem, title, caption in FIGURES:
        png, pdf = f"{stem}.png", f"{stem}.pdf"
        if png not in ctx.rel:
            continue
        link = f" ([PDF]({ctx.rel[pdf]}))" if pdf in ctx.rel else ""
        lines += [f"### {title}", "", f"![{title}]({ctx.rel[png]})", "", caption + link, ""]
    return lines


def _animation(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """The GIF preview and the link to the video (when written)."""
    mp4 = next((p for p in ctx.files if p.suffix == ".mp4"), None)
    gif = next((p for p in ctx.files if p.suffix == ".gif"), None)
    if mp4 is None and gif is None:
        return []
    lines = ["### Animation", ""]
    if gif is not None:
        lines += [f"![Animation preview]({ctx.rel[gif.name]})", ""]
    if mp4 is not None:
        lines += [
            f"The mainshaft moving along the trajectory: [{mp4.name}]({ctx.rel[mp4.name]}) "
            "(H.264, 1280×720, the trajectory's time scaled to the video length). "
            "The preview above is a reduced GIF.",
            "",
        ]
    return lines


def _rendering(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """How long each render stage took (when given)."""
    if not ctx.render_times:
        return []
    times = ", ".join(f"{k} {v:.1f} s" for k, v in ctx.render_times.items())
    return [
        "## Rendering",
        "",
        f"Off-screen (pyvista/VTK through EGL, Mesa llvmpipe) on this machine: {times}.",
        "",
    ]


def _reproduce(outputs: PlanOutputs, ctx: _Context) -> list[str]:
    """The make commands that reproduce the outputs."""
    plan_line = (
        "make plan        # meshes, plan, figures, animation"
        if outputs.moving == SM465_MOVING
        else f"make plan PROBLEM={outputs.plan.problem.get('file')}  # plan, figures, animation"
    )
    return [
        "## Reproduce",
        "",
        "```sh",
        plan_line,
        "make verify      # re-check the path independently",
        f"make render OUT={outputs.out_dir.name}  # figures and video from existing outputs",
        "```",
        "",
    ]


#: report.md, section by section in order; each returns its lines (none when it has nothing)
SECTIONS: tuple[tuple[str, Section], ...] = (
    ("problem", _problem),
    ("bodies", _bodies),
    ("open surfaces", _open_surfaces),
    ("goal", _goal),
    ("method", _method),
    ("results", _results),
    ("timings and counts", _flat_tables),
    ("path length", _path_length),
    ("start contact", _start_contact),
    ("release", _release_section),
    ("figures", _figures),
    ("animation", _animation),
    ("rendering", _rendering),
    ("reproduce", _reproduce),
)


def build_report(
    outputs: PlanOutputs, files: list[Path], *, render_times: dict[str, float] | None = None
) -> str:
    """The markdown text of report.md (``SECTIONS`` in order); figure links are relative
    to the output folder."""
    ctx = _Context(
        files=tuple(files),
        rel={p.name: os.path.relpath(p, outputs.out_dir) for p in files},
        render_times=render_times,
        world=outputs.plan.extra.get("world") or {},
    )
    return "\n".join(line for _, section in SECTIONS for line in section(outputs, ctx))


def write_report(
    outputs: PlanOutputs,
    files: list[Path],
    dest: Path,
    *,
    render_times: dict[str, float] | None = None,
) -> Path:
    """Write report.md atomically; returns its path."""
    text = build_report(outputs, files, render_times=render_times)
    with atomic_path(dest) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return dest
