"""Static figures: the path, the RRT trees (3D and 2D) and the key poses.

Each function writes a PNG and a one-page PDF into ``fig_dir`` (atomically) and returns
the paths. 3D views are rendered by pyvista; the PDF embeds the PNG. The 2D tree figure
is drawn by matplotlib (vector PDF).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyvista as pv
from numpy.typing import NDArray

from geometry.pose import pose_to_matrix, reference_point_world
from render.keyposes import KeyPose, case_body, key_poses
from render.output import save_figure, save_pdf_from_png, save_png
from render.scene3d import (
    BENCH_COLOR,
    GOAL_MARK,
    GOAL_TREE_COLOR,
    RAW_PATH_COLOR,
    SOLUTION_COLOR,
    START_MARK,
    START_TREE_COLOR,
    SceneMeshes,
    add_body,
    new_plotter,
    oblique_direction,
    polyline,
    tree_edges,
    view_setup,
)
from render.silhouette import silhouette

Array = NDArray[np.float64]
FIG_WIDTH = 1600
GHOST_COLORS = (
    (0.12, 0.47, 0.71),
    (0.58, 0.40, 0.74),
    (0.09, 0.62, 0.55),
    (0.85, 0.37, 0.01),
    (0.84, 0.15, 0.16),
)


def _dense_reference(meshes: SceneMeshes, n: int = 600) -> tuple[Array, Array]:
    out = meshes.outputs
    ts = np.linspace(out.times[0], out.times[-1], n)
    return ts, reference_point_world(out.poses_at(ts), out.reference_point)


def _scale(meshes: SceneMeshes) -> float:
    pts = meshes.content_points(meshes.outputs.path)
    return float(np.linalg.norm(np.ptp(pts, axis=0)))


#: the three panels of the path and key-pose figures: (subplot, camera direction, title)
THREE_VIEWS = (
    ((0, 0), None, "3D view"),
    ((1, 0), np.array([0.0, -1.0, 0.0]), "side view x–z (orthographic)"),
    ((1, 1), np.array([1.0, 0.0, 0.0]), "end view y–z (orthographic)"),
)


def _three_view_plotter() -> pv.Plotter:
    """A 1600x1600 plotter: a wide 3D panel on top, two orthographic views below."""
    import pyvista

    size = (FIG_WIDTH, FIG_WIDTH)
    pl = pyvista.Plotter(
        off_screen=True, window_size=list(size), shape=(2, 2), groups=[(0, np.s_[:])], border=False
    )
    for (r, c), _, _ in THREE_VIEWS:
        pl.subplot(r, c)
        pl.set_background("white")
        pl.enable_depth_peeling(number_of_peels=4, occlusion_ratio=0.0)
    pl.subplot(0, 0)
    pl.enable_anti_aliasing("ssaa")
    return pl


def _set_views(
    pl: pv.Plotter, meshes: SceneMeshes, fit: Array, title: str, margin: float = 0.06
) -> None:
    for (r, c), direction, name in THREE_VIEWS:
        pl.subplot(r, c)
        if direction is None:
            d = oblique_direction(azimuth_deg=meshes.views.azimuth_deg)
            view_setup(pl, fit, direction=d, margin=margin)
            pl.add_text(f"{title}: {name}", position="upper_left", font_size=12, color="black")
        else:
            view_setup(pl, fit, direction=direction, parallel=True, margin=margin)
            pl.add_text(name, position="upper_left", font_size=10, color="black")
        pl.add_axes(line_width=3, labels_off=False)


def _screenshot(pl: pv.Plotter) -> NDArray[np.uint8]:
    img = pl.screenshot(return_img=True)
    pl.close()
    return np.asarray(img, dtype=np.uint8)


def _write_pair(img: NDArray[np.uint8], fig_dir: Path, stem: str) -> list[Path]:
    png = save_png(img, fig_dir / f"{stem}.png")
    return [png, save_pdf_from_png(png.read_bytes(), fig_dir / f"{stem}.pdf")]


def path_figure(meshes: SceneMeshes, fig_dir: Path) -> list[Path]:
    """The reference point's trajectory as a time-coloured tube, with case, countershaft,
    the mainshaft ghosted at start and goal, start and goal marked; oblique and side views."""
    out = meshes.outputs
    ts, pts = _dense_reference(meshes)
    scale = _scale(meshes)
    line = polyline(pts)
    line.point_data["time (s)"] = ts
    tube = line.tube(radius=scale * 0.004, n_sides=10)
    wps = reference_point_world(out.path, out.reference_point)
    fit = np.vstack([meshes.content_points(out.path), pts])
    pl = _three_view_plotter()
    for (r, c), _, _ in THREE_VIEWS:
        pl.subplot(r, c)
        meshes.add_static(pl)
        add_body(pl, meshes.moving, pose_to_matrix(out.path[0]), opacity=0.3)
        add_body(pl, meshes.moving, pose_to_matrix(out.path[-1]), opacity=0.3)
        pl.add_mesh(
            tube,
            scalars="time (s)",
            cmap="viridis",
            smooth_shading=True,
            show_scalar_bar=(r, c) == (0, 0),
            scalar_bar_args={
                "title": "time (s)",
                "color": "black",
                "vertical": True,
                "position_x": 0.92,
                "position_y": 0.15,
                "height": 0.7,
                "width": 0.04,
            },
        )
        pl.add_mesh(
            pv.PolyData(wps).glyph(geom=pv.Sphere(radius=scale * 0.006), scale=False, orient=False),
            color="black",
        )
        for p, colour in ((pts[0], START_MARK), (pts[-1], GOAL_MARK)):
            pl.add_mesh(
                pv.Sphere(radius=scale * 0.014, center=p), color=colour, smooth_shading=True
            )
        pl.add_point_labels(
            np.array([pts[0], pts[-1]]),
            ["start", "goal"],
            font_size=20,
            point_size=1,
            shape_color="white",
            shape_opacity=0.7,
            always_visible=True,
            text_color="black",
        )
    _set_views(pl, meshes, fit, "Reference-point path")
    return _write_pair(_screenshot(pl), fig_dir, "path")


def tree_figure_3d(meshes: SceneMeshes, fig_dir: Path) -> list[Path]:
    """Both RRT trees' edges (reference points) in two colours, the solution highlighted."""
    out = meshes.outputs
    tr = out.trees
    ref = out.reference_point
    scale = _scale(meshes)
    start_edges = tree_edges(tr.start_poses, tr.start_parents, ref)
    goal_edges = tree_edges(tr.goal_poses, tr.goal_parents, ref)
    sol = polyline(reference_point_world(tr.solution_path, ref))
    raw = polyline(reference_point_world(tr.raw_path, ref))
    allpts = np.vstack([start_edges.points, goal_edges.points])
    fit = np.vstack([meshes.content_points(out.path), allpts])
    pl = new_plotter((1600, 1200))
    meshes.add_static(pl)
    pl.add_mesh(start_edges, color=START_TREE_COLOR, line_width=1.5, opacity=0.9)
    pl.add_mesh(goal_edges, color=GOAL_TREE_COLOR, line_width=1.5, opacity=0.9)
    pl.add_mesh(raw, color=RAW_PATH_COLOR, line_width=3)
    pl.add_mesh(
        sol.tube(radius=scale * 0.004, n_sides=10), color=SOLUTION_COLOR, smooth_shading=True
    )
    for p, colour in ((sol.points[0], START_MARK), (sol.points[-1], GOAL_MARK)):
        pl.add_mesh(pv.Sphere(radius=scale * 0.012, center=p), color=colour)
    legend = [
        (f"start tree ({len(tr.start_poses):,} nodes)", START_TREE_COLOR),
        (f"goal tree ({len(tr.goal_poses):,} nodes)", GOAL_TREE_COLOR),
        ("raw path", RAW_PATH_COLOR),
        ("solution (shortcut)", SOLUTION_COLOR),
    ]
    for k, (text, colour) in enumerate(legend):  # plain text actors: never clipped
        pl.add_text(
            f"— {text}", position=(1600 - 430, 1200 - 60 - 34 * k), font_size=14, color=colour
        )
    view_setup(pl, fit, direction=oblique_direction(azimuth_deg=meshes.views.azimuth_deg))
    pl.add_text(
        "RRT-Connect trees (reference point of each node)",
        position="upper_left",
        font_size=12,
        color="black",
    )
    pl.add_axes(line_width=3)
    return _write_pair(_screenshot(pl), fig_dir, "trees_3d")


def _pale(rgb: tuple[float, ...], alpha: float) -> tuple[float, float, float]:
    """The colour ``rgb`` at opacity ``alpha`` over white, as an opaque colour."""
    return tuple(1.0 - alpha * (1.0 - float(c)) for c in rgb[:3])  # type: ignore[return-value]


def _outline(ax: object, pts2d: Array, colour: tuple[float, ...]) -> None:
    """The convex outline of projected points, drawn above the trees for scale."""
    from scipy.spatial import ConvexHull

    try:
        hull = ConvexHull(pts2d)
    except Exception:  # degenerate projection (flat body seen edge-on)
        return
    loop = pts2d[np.append(hull.vertices, hull.vertices[0])]
    ax.plot(loop[:, 0], loop[:, 1], "-", color=colour, lw=1.0, zorder=3.5)  # type: ignore[attr-defined]


def _static_label(name: str, is_case: bool) -> str:
    if is_case and "case" in name.lower():
        return "case"
    if "secondary" in name or "counter" in name:
        return "countershaft"
    return name.replace("_", " ")


def _moving_label(name: str) -> str:
    """The moving body's label: "mainshaft" for the SM-465's, else its name."""
    return "mainshaft" if name == "primary_shaft_assembly" else name.replace("_", " ")


def tree_figure_2d(meshes: SceneMeshes, fig_dir: Path) -> list[Path]:
    """The trees in orthographic projections: side view x-z over top view x-y, equal scales,
    with the case, the countershaft and the mainshaft (start and goal) outlined for scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    out = meshes.outputs
    tr = out.trees
    ref = out.reference_point
    start_pts = reference_point_world(tr.start_poses, ref)
    goal_pts = reference_point_world(tr.goal_poses, ref)
    sol = reference_point_world(tr.solution_path, ref)
    raw = reference_point_world(tr.raw_path, ref)
    case = case_body(out)
    placed = []
    for bm in meshes.static:
        b = bm.body
        v = np.asarray(b.mesh.vertices) @ b.placement[:3, :3].T + b.placement[:3, 3]
        is_case = b is case
        colour = _pale(bm.rgb, 0.35) if is_case else (0.55, 0.55, 0.58)
        placed.append(
            (
                v,
                np.asarray(b.mesh.faces),
                colour,
                1.0 if is_case else 1.1,
                _static_label(b.name, is_case),
            )
        )
    mv = meshes.moving.body.mesh
    for pose, colour, lab in (
        (out.path[0], (0.80, 0.78, 0.62), f"{_moving_label(out.moving)} at start"),
        (out.path[-1], (0.86, 0.84, 0.72), f"{_moving_label(out.moving)} at goal"),
    ):
        m = pose_to_matrix(pose)
        placed.append(
            (
                np.asarray(mv.vertices) @ m[:3, :3].T + m[:3, 3],
                np.asarray(mv.faces),
                colour,
                1.2,
                lab,
            )
        )
    every = np.vstack([start_pts, goal_pts, sol, raw] + [p[0] for p in placed])
    lo, hi = every.min(axis=0), every.max(axis=0)
    if out.has_workbench:
        lo[2] = min(lo[2], out.bench_z)
    pad = 0.04 * float(np.max(hi - lo))
    lo, hi = lo - pad, hi + pad
    h = meshes.views.horizontal  # the axis the withdrawal mostly runs along
    o = 1 - h
    hr, orr, zr = (hi - lo)[h], (hi - lo)[o], (hi - lo)[2]
    names = "xyz"
    views = [
        ((h, 2), f"side view ({names[h]}–z)", "z (mm)"),
        ((h, o), "top view (x–y, from above)", f"{names[o]} (mm)"),
    ]
    ratios = [zr, orr]
    if h != 0:  # the x–z side view too, along the shafts' axis
        views.append(((0, 2), "side view (x–z), along the shafts", "z (mm)"))
        ratios.append(zr * hr / (hi - lo)[0])
    width = 14.0
    height = float(np.clip(width * 0.92 * sum(ratios[1:] + [zr]) / hr + 2.2, 7.0, 30.0))
    fig, axs = plt.subplots(
        len(views),
        1,
        figsize=(width, height),
        gridspec_kw={"height_ratios": ratios},
        layout="constrained",
    )
    for ax, (ij, title, ylabel) in zip(axs, views, strict=True):
        i, j = ij
        for v, faces, colour, z, lab in placed:
            silhouette(ax, v, faces, ij, colour, z, lab)
            if lab == "case":  # the case's convex outline is its true outline
                _outline(ax, v[:, [i, j]], tuple(0.55 * c for c in colour))
        for pts, parents, colour, name in (
            (start_pts, tr.start_parents, START_TREE_COLOR, f"start tree ({len(start_pts)} nodes)"),
            (goal_pts, tr.goal_parents, GOAL_TREE_COLOR, f"goal tree ({len(goal_pts)} nodes)"),
        ):
            child = np.flatnonzero(parents >= 0)
            segs = np.stack([pts[parents[child]], pts[child]], axis=1)[:, :, [i, j]]
            ax.add_collection(
                LineCollection(
                    segs, colors=[colour], linewidths=0.5, alpha=0.55, zorder=2, label=name
                )
            )
            ax.plot(pts[:, i], pts[:, j], ".", ms=1.5, color=colour, zorder=2)
        ax.plot(raw[:, i], raw[:, j], "-", color=RAW_PATH_COLOR, lw=1.2, zorder=3, label="raw path")
        ax.plot(
            sol[:, i],
            sol[:, j],
            "-o",
            color=SOLUTION_COLOR,
            lw=2.4,
            ms=3.5,
            zorder=4,
            label="solution (shortcut)",
        )
        ax.plot(sol[0, i], sol[0, j], "o", ms=10, color=START_MARK, zorder=5, label="start")
        ax.plot(sol[-1, i], sol[-1, j], "s", ms=10, color=GOAL_MARK, zorder=5, label="goal")
        if j == 2 and out.has_workbench:
            ax.axhspan(
                lo[2] - pad,
                out.bench_z,
                color=BENCH_COLOR,
                alpha=0.5,
                zorder=0.5,
                lw=0,
                label="workbench",
            )
        ax.set_xlim(lo[i], hi[i])
        if j == 0:  # y to the right, seen from above: x points down
            ax.set_ylim(hi[j], lo[j])
        else:
            ax.set_ylim(lo[j], hi[j])
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(title)
        ax.set_ylabel(ylabel)
        ax.set_xlabel(f"{names[i]} (mm)")
        ax.grid(True, lw=0.3, alpha=0.5)
    handles, labels = axs[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=6, fontsize=9, frameon=False)
    fig.suptitle("RRT-Connect trees: every node at its reference point (orthographic projections)")
    paths = save_figure(fig, fig_dir / "trees_2d.png", fig_dir / "trees_2d.pdf", dpi=150)
    plt.close(fig)
    return paths


def _label_anchor(meshes: SceneMeshes, pose: Array, k: int) -> Array:
    """A point at one end of the moving body (alternating with k) to hang a label on."""
    mesh = meshes.moving.body.mesh
    lo, hi = np.asarray(mesh.bounds[0]), np.asarray(mesh.bounds[1])
    axis = int(np.argmax(hi - lo))
    local = (lo + hi) / 2.0
    local[axis] = hi[axis] if k % 2 == 0 else lo[axis]
    m = pose_to_matrix(pose)
    return m[:3, :3] @ local + m[:3, 3]


def keyposes_figure(
    meshes: SceneMeshes, fig_dir: Path, poses: list[KeyPose] | None = None
) -> list[Path]:
    """The mainshaft ghosted at about six labelled configurations, in the case."""
    out = meshes.outputs
    kps = poses if poses is not None else key_poses(out)
    _, pts = _dense_reference(meshes)
    fit = np.vstack([meshes.content_points(np.array([k.pose for k in kps])), pts])
    n = len(kps)
    pl = _three_view_plotter()
    labels = [f"{i + 1} {k.label}" for i, k in enumerate(kps)]
    anchors = np.array([_label_anchor(meshes, k.pose, i) for i, k in enumerate(kps)])
    for (r, c), _, _ in THREE_VIEWS:
        pl.subplot(r, c)
        meshes.add_static(pl)
        pl.add_mesh(polyline(pts), color="black", line_width=2)
        for i, k in enumerate(kps):
            if i in (0, n - 1):  # start and rest: the model's colours, opaque
                add_body(pl, meshes.moving, pose_to_matrix(k.pose), opacity=1.0)
                colour = "black"
            else:  # in between: tinted ghosts, one colour per pose
                colour = GHOST_COLORS[(i - 1) % len(GHOST_COLORS)]
                add_body(pl, meshes.moving, pose_to_matrix(k.pose), opacity=0.38, color=colour)
            pl.add_point_labels(
                anchors[i : i + 1],
                labels[i : i + 1],
                font_size=18,
                point_size=6,
                point_color=colour,
                shape_color="white",
                shape_opacity=0.8,
                always_visible=True,
                text_color=colour,
                bold=True,
            )
    _set_views(pl, meshes, fit, "Key poses, ghosted", margin=0.2)
    return _write_pair(_screenshot(pl), fig_dir, "keyposes")


__all__ = ["path_figure", "tree_figure_3d", "tree_figure_2d", "keyposes_figure"]
