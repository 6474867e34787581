"""``report.md``: the write-up beside the figures, with the numbers from plan.json.

plan.json is read as its typed record (``geometry.formats.plan_json.Plan``); only keys
the contract fixes are required, every other number is shown when present.
"""

from __future__ import annotations

import os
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

WROTE = [
    (
        "OpenSCAD interpreter",
        "parser wrapper with located errors, evaluator (scopes, include/use, "
        "modules, functions, list comprehensions, special variables) to a CSG tree",
    ),
    (
        "mesh builder",
        "CSG tree → exact manifold meshes with OpenSCAD 2021.01's tessellation "
        "rules (`$fn`, `$fa`, `$fs`, twisted extrusions), one STL per body plus per-face colours",
    ),
    (
        "collision world",
        "the moving body against the static bodies and an analytic workbench "
        "half-space; distances, contacts and exact intersection volumes",
    ),
    (
        "certified motion checker",
        "tunnelling-free segment checks: if the body is at least d "
        "from every obstacle at motion parameter s and no body point moves more than "
        "B = |Δc| + r·Δθ per unit of s, every pose in [s − d/B, s + d/B] is free; the segment "
        "is covered with such intervals (conservative advancement or threshold tests)",
    ),
    (
        "release segment",
        "the motion out of the touching assembled start (the gears' outer radii and two "
        "gear faces touch exactly) that leaves every contact at once: the twist from a "
        "small LP over the contacts' normals, a first-order proof with exact distances "
        "for its first 0.01 mm, the certificate after",
    ),
    (
        "planner",
        "SE(3) space, RRT-Connect (and RRT) with lazily certified edges, "
        "shortcutting, re-certification of the final path",
    ),
    (
        "smooth trajectory",
        "constant-speed cruises, jerk-limited S-curve speed changes and corner "
        "blends (C², bounded jerk), speed, acceleration and jerk limited on every body point; "
        "each blend certified as a curve, shrunk or turned into a stop where the case is close",
    ),
    ("renders", "this report, the figures and the animation (off-screen pyvista, EGL)"),
]
INTEGRATED = [
    ("openscad-parser", "OpenSCAD grammar → syntax tree"),
    ("manifold3d", "robust mesh booleans, extrusions, hulls"),
    ("trimesh", "mesh I/O and properties"),
    ("python-fcl / coal", "collision and distance queries on the meshes' BVHs"),
    ("numpy / scipy", "maths, rotations, KD-trees"),
    ("pyvista / VTK", "3D rendering off-screen through EGL + Mesa llvmpipe"),
    ("matplotlib", "2D tree projections"),
    ("imageio-ffmpeg", "H.264 encoding with its bundled ffmpeg"),
]

FIGURES = [
    (
        "path",
        "Path of the reference point",
        "The reference point (centre of the mainshaft's "
        "bounding box) along the time-parameterised trajectory, coloured by time; black dots are "
        "the path's waypoints. Top: 3D view; bottom: orthographic views along y (x–z) and along "
        "x (y–z), which show the lift, tilt and withdrawal. The mainshaft is ghosted at start "
        "and goal.",
    ),
    (
        "trees_3d",
        "RRT-Connect trees in 3D",
        "Every tree node drawn at its reference point, "
        "edges to its parent; start tree and goal tree in two colours, the raw path and the "
        "shortcut solution highlighted.",
    ),
    (
        "trees_2d",
        "RRT-Connect trees, orthographic projections",
        "The same trees projected on "
        "a side view (the vertical plane along the withdrawal) and a top view, equal scales, "
        "with the case, the countershaft and the mainshaft at start and goal for scale.",
    ),
    (
        "keyposes",
        "Key poses",
        "The mainshaft at about six configurations along the path "
        "(start, release, lift, tilt, clear of the case, at rest): start and rest in the model's "
        "colours, the poses between as tinted ghosts; same three views as the path figure.",
    ),
    (
        "kinematics",
        "Speed, acceleration and jerk",
        "The largest speed, acceleration and jerk over the mainshaft's convex-hull vertices "
        "(its fastest point at each instant), measured by divided differences of the samples "
        "in trajectory.csv, with the limits dashed. The motion stops only where it must: at "
        "the start, at the ends of the release and of the set-down, at the goal.",
    ),
]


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


def build_report(
    outputs: PlanOutputs, files: list[Path], *, render_times: dict[str, float] | None = None
) -> str:
    """The markdown text of report.md; figure links are relative to the output folder."""
    scene = outputs.scene
    world = outputs.plan.extra.get("world") or {}
    if outputs.moving != "primary_shaft_assembly":
        lines = [f"# Moving `{outputs.moving}`: a certified path", "", "## Problem", ""]
        lines += [_generic_problem(outputs, world)]
    else:
        lines = [
            "# Taking the SM-465 mainshaft out of its case: a certified disassembly path",
            "",
            "## Problem",
            "",
            _sm465_problem(outputs),
        ]
    lines += [
        "",
        "| body | triangles | colour (RGBA) |",
        "| --- | --- | --- |",
    ]
    for name, b in scene.bodies.items():
        mark = " (moving)" if name == outputs.moving else ""
        lines.append(f"| `{name}`{mark} | {len(b.mesh.faces):,} | {_fmt(list(b.color))} |")
    if world.get("surface_only"):
        lines += [
            "",
            f"Open surfaces (not closed solids): {', '.join(world.get('open_surfaces', []))}; "
            f"checked by {world.get('checked_on_open_surfaces')}; {world.get('not_checked')}.",
        ]
    return _report_rest(outputs, files, lines, render_times)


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


def _report_rest(
    outputs: PlanOutputs,
    files: list[Path],
    lines: list[str],
    render_times: dict[str, float] | None,
) -> str:
    """report.md after the problem's paragraph and body table."""
    plan = outputs.plan
    out_dir = outputs.out_dir
    rel = {p.name: os.path.relpath(p, out_dir) for p in files}
    goal_spec = plan.problem.get("goal_spec")
    if plan.problem.get("goal") is not None:  # given: the resting-goal spec is unused
        lines += ["", f"Goal pose (given): {_fmt(plan.goal_pose)}."]
    elif isinstance(goal_spec, dict):
        lines += [
            "",
            "Goal: "
            + ", ".join(f"{_label(k)} {_fmt(v)}" for k, v in goal_spec.items())
            + f"; goal pose {_fmt(plan.goal_pose)}.",
        ]
    lines += ["", "## Method", "", "What we wrote:", ""]
    lines += [f"* **{a}** — {b}" for a, b in WROTE]
    lines += ["", "What we integrated:", ""]
    lines += [f"* **{a}** — {b}" for a, b in INTEGRATED]
    if plan.versions:
        lines += [
            "",
            "Versions: " + ", ".join(f"{k} {v}" for k, v in plan.versions.items()) + ".",
        ]

    lines += ["", "## Results", "", _summary(outputs), "", "### Planning", ""]
    opts = plan.options.get("planner")
    rows: list[tuple[str, Any]] = [
        ("certified (every segment re-checked)", plan.certified),
        ("solved", plan.solved),
        ("message", plan.message),
        ("seed", plan.seed),
        ("start tree vertices", len(outputs.trees.start_poses)),
        ("goal tree vertices", len(outputs.trees.goal_poses)),
        ("raw path waypoints", len(outputs.trees.raw_path)),
        ("final path waypoints", len(outputs.path)),
        ("minimum clearance along the path (mm)", plan.min_clearance_mm),
        ("path starts with the release segment", plan.release_segment),
        ("trajectory duration (s)", float(outputs.times[-1] - outputs.times[0])),
    ]
    rows += _trajectory_rows(plan.trajectory)
    rows = [(k, ", ".join(map(str, v)) if isinstance(v, list) else v) for k, v in rows]
    if isinstance(opts, dict):
        rows += [(f"option: {_label(k)}", v) for k, v in opts.items() if k in REPORTED_OPTIONS]
    elif plan.options:
        rows += _flat("option:", plan.options)
    lines += _table(rows)
    if plan.timings:
        lines += ["", "### Timings", ""] + _table(_flat("", plan.timings), ("stage", "seconds"))
    if plan.counts:
        lines += ["", "### Counts", ""] + _table(_flat("", plan.counts), ("counter", "value"))
    if plan.lengths:
        lengths = {
            name: {k: x for k, x in v.to_json().items() if x is not None}
            for name, v in plan.lengths.items()
        }
        keys = list(dict.fromkeys(k for v in lengths.values() for k in v))
        lines += [
            "",
            "### Path length",
            "",
            "| | " + " | ".join(_label(k) for k in keys) + " |",
            "| --- | " + " | ".join("---" for _ in keys) + " |",
        ]
        for name, v in lengths.items():
            lines.append(f"| {name} | " + " | ".join(_fmt(v.get(k)) for k in keys) + " |")

    lines += ["", "### Start contact", ""]
    sc = plan.start_contact
    if isinstance(sc, dict):
        lines += _table(_flat("", sc, skip=("obstacles", "pose")))
        obstacles = _records(
            sc.get("obstacles"),
            ("name", "in_collision", "distance_mm", "intersection_volume_mm3", "contact_count"),
        )
        if obstacles:
            lines += ["", *obstacles]
    else:
        lines.append(_fmt(sc))
    lines += ["", "### Release", "", *_release(plan)]

    lines += ["", "## Figures", ""]
    for stem, title, caption in FIGURES:
        png, pdf = f"{stem}.png", f"{stem}.pdf"
        if png not in rel:
            continue
        lines += [
            f"### {title}",
            "",
            f"![{title}]({rel[png]})",
            "",
            caption + (f" ([PDF]({rel[pdf]}))" if pdf in rel else ""),
            "",
        ]
    mp4 = next((p for p in files if p.suffix == ".mp4"), None)
    gif = next((p for p in files if p.suffix == ".gif"), None)
    if mp4 is not None or gif is not None:
        lines += ["### Animation", ""]
        if gif is not None:
            lines += [f"![Animation preview]({rel[gif.name]})", ""]
        if mp4 is not None:
            lines += [
                f"The mainshaft moving along the trajectory: [{mp4.name}]({rel[mp4.name]}) "
                "(H.264, 1280×720, the trajectory's time scaled to the video length). "
                "The preview above is a reduced GIF.",
                "",
            ]
    if render_times:
        lines += [
            "## Rendering",
            "",
            "Off-screen (pyvista/VTK through EGL, Mesa llvmpipe) on this machine: "
            + ", ".join(f"{k} {v:.1f} s" for k, v in render_times.items())
            + ".",
            "",
        ]
    lines += [
        "## Reproduce",
        "",
        "```sh",
        "make plan        # meshes, plan, figures, animation"
        if outputs.moving == "primary_shaft_assembly"
        else f"make plan PROBLEM={plan.problem.get('file')}  # plan, figures, animation",
        "make verify      # re-check the path independently",
        f"make render OUT={out_dir.name}  # figures and video from existing outputs",
        "```",
        "",
    ]
    return "\n".join(lines)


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
