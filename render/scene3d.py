"""pyvista building blocks shared by the figures and the animation.

Meshes are converted once (:class:`SceneMeshes`) and shared by every plotter; a body's
placement is the actor's ``user_matrix``, so moving it costs nothing per frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyvista as pv
from numpy.typing import NDArray

from geometry.pose import pose_to_matrix, reference_point_world
from render.inputs import Body, PlanOutputs, world_bounds

Array = NDArray[np.float64]

START_TREE_COLOR = (0.12, 0.47, 0.71)
GOAL_TREE_COLOR = (1.0, 0.50, 0.05)
SOLUTION_COLOR = (0.84, 0.15, 0.16)
RAW_PATH_COLOR = (0.45, 0.25, 0.60)
START_MARK = (0.17, 0.63, 0.17)
GOAL_MARK = (0.84, 0.15, 0.16)
BENCH_COLOR = (0.70, 0.58, 0.42)
TRANSLUCENT_BELOW = 0.7  # body alpha below this renders translucent, otherwise opaque


@dataclass
class BodyMesh:
    """A body converted for pyvista: local-frame polydata with per-cell RGB colours."""

    body: Body
    poly: pv.PolyData
    rgb: tuple[float, float, float]
    opacity: float
    has_cell_colors: bool


class SceneMeshes:
    """All scene bodies converted once, plus the workbench slab, for reuse across plotters."""

    def __init__(self, outputs: PlanOutputs) -> None:
        self.outputs = outputs
        self.bodies: dict[str, BodyMesh] = {
            name: _convert(body) for name, body in outputs.scene.bodies.items()
        }
        self.bench = _bench(outputs)
        self.moving_hull = _hull_points(outputs.moving_body)
        self.views = choose_views(outputs)

    @property
    def moving(self) -> BodyMesh:
        """The moving body."""
        return self.bodies[self.outputs.moving]

    @property
    def static(self) -> list[BodyMesh]:
        """The static bodies."""
        return [b for n, b in self.bodies.items() if n != self.outputs.moving]

    def add_static(
        self,
        pl: pv.Plotter,
        *,
        bench: bool = True,
        case_opacity: float | None = None,
    ) -> None:
        """Add the static bodies at their placements (and the workbench) to a plotter."""
        for bm in self.static:
            op = bm.opacity if case_opacity is None or bm.opacity >= 1.0 else case_opacity
            add_body(pl, bm, bm.body.placement, opacity=op)
        if bench and self.outputs.has_workbench:
            pl.add_mesh(
                self.bench, color=BENCH_COLOR, smooth_shading=False, ambient=0.25, name="workbench"
            )

    def content_points(self, poses: Array | None = None, max_poses: int = 60) -> Array:
        """Convex-hull vertices of the static bodies and of the moving body at the poses."""
        pts = []
        for bm in self.static:
            m = bm.body.placement
            pts.append(_hull_points(bm.body) @ m[:3, :3].T + m[:3, 3])
        if poses is not None and len(poses):
            hull = _hull_points(self.moving.body)
            step = max(1, int(np.ceil(len(poses) / max_poses)))
            for p in list(poses[::step]) + [poses[-1]]:
                m = pose_to_matrix(p)
                pts.append(hull @ m[:3, :3].T + m[:3, 3])
        return np.vstack(pts)


def _hull_points(body: Body) -> Array:
    try:
        return np.asarray(body.mesh.convex_hull.vertices)
    except Exception:  # qhull can fail on degenerate input; fall back to all vertices
        return np.asarray(body.mesh.vertices)


def _convert(body: Body) -> BodyMesh:
    mesh = body.mesh
    faces = np.asarray(mesh.faces, dtype=np.int64)
    poly = pv.PolyData.from_regular_faces(np.asarray(mesh.vertices, dtype=np.float64), faces)
    rgb = tuple(float(c) for c in body.color[:3])
    opacity = body.alpha if body.alpha < TRANSLUCENT_BELOW else 1.0
    has_cells = False
    if body.face_colors is not None:
        fc = body.face_colors[:, :3]
        if not np.all(fc == fc[0]):
            poly.cell_data["rgb"] = np.ascontiguousarray(fc, dtype=np.uint8)
            has_cells = True
        else:
            rgb = tuple(float(c) / 255.0 for c in fc[0])
    return BodyMesh(body, poly, rgb, opacity, has_cells)  # type: ignore[arg-type]


def _bench(outputs: PlanOutputs) -> pv.PolyData:
    """A slab whose top is the workbench plane, covering the case and the whole motion."""
    z = outputs.bench_z
    pts = [world_bounds(b.mesh, b.placement) for b in outputs.static_bodies]
    ref = reference_point_world(outputs.trajectory, outputs.reference_point)
    lo = np.min([p[0] for p in pts] + [ref.min(axis=0)], axis=0)
    hi = np.max([p[1] for p in pts] + [ref.max(axis=0)], axis=0)
    r = float(np.linalg.norm(outputs.moving_body.mesh.extents)) / 2.0
    margin = 0.6 * r + 40.0
    thick = 25.0
    return pv.Box(
        bounds=(lo[0] - margin, hi[0] + margin, lo[1] - margin, hi[1] + margin, z - thick, z)
    )


def add_body(
    pl: pv.Plotter,
    bm: BodyMesh,
    matrix: Array | None = None,
    *,
    opacity: float | None = None,
    name: str | None = None,
    color: tuple[float, float, float] | None = None,
) -> pv.Actor:
    """Add a body's mesh with its colours (or one ``color``); ``matrix`` (4x4) becomes the
    actor's user_matrix."""
    op = bm.opacity if opacity is None else opacity
    kw = dict(
        opacity=op,
        smooth_shading=False,
        specular=0.2,
        ambient=0.15,
        name=name,
        show_scalar_bar=False,
    )
    if color is not None:
        actor = pl.add_mesh(bm.poly, color=color, **kw)
    elif bm.has_cell_colors:
        actor = pl.add_mesh(bm.poly, scalars="rgb", rgb=True, **kw)
    else:
        actor = pl.add_mesh(bm.poly, color=bm.rgb, **kw)
    if matrix is not None:
        actor.user_matrix = np.asarray(matrix, dtype=np.float64)
    return actor


def polyline(points: Array) -> pv.PolyData:
    """A single polyline through the points."""
    return pv.lines_from_points(np.asarray(points, dtype=np.float64))


def tree_edges(poses: Array, parents: NDArray[np.int64], ref: Array) -> pv.PolyData:
    """Line segments from each tree node's reference point to its parent's."""
    pts = reference_point_world(poses, ref)
    child = np.flatnonzero(parents >= 0)
    if len(child) == 0:
        return pv.PolyData(pts)
    lines = np.column_stack([np.full(len(child), 2), parents[child], child]).ravel()
    return pv.PolyData(pts, lines=lines)


def view_setup(
    pl: pv.Plotter,
    points: Array,
    *,
    direction: Array,
    up: Array = (0, 0, 1),
    zoom: float = 1.0,
    parallel: bool = False,
    margin: float = 0.06,
) -> None:
    """Fit the points (N, 3) tightly into the active view seen from ``direction``.

    ``direction`` points from the scene towards the camera. The points are projected on
    the view plane, so the fit is tight for any aspect ratio (unlike a bounding sphere).
    """
    corners = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    d, right, upv = view_basis(direction, up)
    u, v, w = corners @ right, corners @ upv, corners @ d
    centre = right * (u.max() + u.min()) / 2 + upv * (v.max() + v.min()) / 2 + d * w.mean()
    half_w = (u.max() - u.min()) / 2 * (1 + margin) / zoom
    half_h = (v.max() - v.min()) / 2 * (1 + margin) / zoom
    aspect = viewport_aspect(pl)
    half = max(half_h, half_w / aspect)
    cam = pl.camera
    cam.focal_point = tuple(centre)
    cam.up = tuple(upv)
    if parallel:
        pl.enable_parallel_projection()
        cam.parallel_scale = half
        dist = (w.max() - w.min()) * 2 + 1.0
    else:
        dist = _perspective_distance(
            corners - centre,
            right,
            upv,
            d,
            half_w,
            half_h,
            aspect,
            np.radians(cam.view_angle),
            zoom,
            margin,
        )
    cam.position = tuple(centre + d * dist)
    pl.renderer.ResetCameraClippingRange()


def view_basis(direction: Array, up: Array = (0, 0, 1)) -> tuple[Array, Array, Array]:
    """Unit (towards-camera, right, up) vectors of a view from ``direction``."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    right = np.cross(np.asarray(up, dtype=np.float64), d)
    if np.linalg.norm(right) < 1e-9:
        right = np.cross((0.0, 1.0, 0.0), d)
    right /= np.linalg.norm(right)
    return d, right, np.cross(d, right)


def viewport_aspect(pl: pv.Plotter) -> float:
    """Width / height of the active renderer's viewport in pixels."""
    x0, y0, x1, y1 = pl.renderer.GetViewport()
    width, height = pl.window_size
    return (x1 - x0) * width / max((y1 - y0) * height, 1)


def fit_distance(
    points: Array,
    centre: Array,
    direction: Array,
    aspect: float,
    *,
    view_angle_deg: float = 30.0,
    margin: float = 0.05,
) -> float:
    """Camera distance from ``centre`` along ``direction`` at which all points are in view."""
    d, right, upv = view_basis(direction)
    rel = np.asarray(points, dtype=np.float64) - np.asarray(centre, dtype=np.float64)
    u, v = rel @ right, rel @ upv
    half_w = float(np.abs(u).max())
    half_h = float(np.abs(v).max())
    return _perspective_distance(
        rel, right, upv, d, half_w, half_h, aspect, np.radians(view_angle_deg), 1.0, margin
    )


def _perspective_distance(
    rel: Array,
    right: Array,
    upv: Array,
    d: Array,
    half_w: float,
    half_h: float,
    aspect: float,
    view_angle: float,
    zoom: float,
    margin: float,
) -> float:
    """Smallest camera distance (bisection) at which every box corner is inside the frustum."""
    u, v, w = rel @ right, rel @ upv, rel @ d
    t = np.tan(view_angle / 2) * zoom / (1 + margin)

    def fits(dist: float) -> bool:
        depth = dist - w
        if np.any(depth <= 0):
            return False
        return bool(np.all(np.abs(v) <= depth * t) and np.all(np.abs(u) <= depth * t * aspect))

    lo_d, hi_d = 1e-3, 10.0 * (max(half_w, half_h) / np.tan(view_angle / 2) + np.ptp(w) + 1.0)
    for _ in range(60):
        mid = (lo_d + hi_d) / 2
        if fits(mid):
            hi_d = mid
        else:
            lo_d = mid
    return hi_d


@dataclass(frozen=True)
class Views:
    """Camera choices that follow the motion: where the body goes decides where we look from.

    ``azimuth_deg``: the oblique camera, roughly perpendicular to the horizontal withdrawal
    (which then runs to the right) and turned a little towards the goal side so the goal is
    not hidden behind the case.
    ``side_axis``: the world axis (0 = x, 1 = y) the orthographic side view looks along;
    ``horizontal``: the other horizontal axis (the one the withdrawal mostly runs along).
    """

    azimuth_deg: float
    side_axis: int

    @property
    def horizontal(self) -> int:
        """Index of the horizontal world axis shown in the side view."""
        return 1 - self.side_axis


def choose_views(outputs: PlanOutputs) -> Views:
    """Pick the oblique azimuth and the side-view axis from the start-to-goal displacement."""
    ref = outputs.reference_point
    c = reference_point_world(outputs.trajectory, ref)
    d = (c[-1] - c[0])[:2]
    if np.linalg.norm(d) < 1e-6:
        d = np.array([-1.0, 0.0])
    d = d / np.linalg.norm(d)
    p = np.array([d[1], -d[0]])  # horizontal, perpendicular: the withdrawal runs to the right
    look = p + 0.5 * d
    az = float(np.degrees(np.arctan2(look[1], look[0])))
    axis = 0 if abs(p[0]) > abs(p[1]) else 1
    return Views(az, axis)


def oblique_direction(elevation_deg: float = 22.0, azimuth_deg: float = -62.0) -> Array:
    """Unit vector towards the camera: azimuth from +x about +z, elevation above the x-y plane."""
    el, az = np.radians(elevation_deg), np.radians(azimuth_deg)
    return np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


def new_plotter(
    size: tuple[int, int],
    shape: tuple[int, int] = (1, 1),
    *,
    depth_peeling: bool = True,
    ssaa: bool = True,
) -> pv.Plotter:
    """An off-screen plotter on a white background.

    Depth peeling orders overlapping translucent meshes (ghosts inside the case) correctly;
    with a single translucent body (the animation) plain blending looks the same and is
    about 4x faster on llvmpipe. SSAA smooths edges (FXAA is unsupported with EGL/OSMesa).
    """
    pl = pv.Plotter(off_screen=True, window_size=list(size), shape=shape, border=False)
    for r in range(shape[0]):
        for c in range(shape[1]):
            pl.subplot(r, c)
            pl.set_background("white")
            if depth_peeling:
                pl.enable_depth_peeling(number_of_peels=4, occlusion_ratio=0.0)
    pl.subplot(0, 0)
    if ssaa:
        pl.enable_anti_aliasing("ssaa")
    return pl
