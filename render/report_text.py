"""The fixed prose of report.md: what we wrote, what we integrated, the figures' captions."""

from __future__ import annotations

#: the SM-465's moving body (its report has its own problem paragraph)
SM465_MOVING = "primary_shaft_assembly"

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
