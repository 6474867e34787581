"""The animation: the mainshaft moving along trajectory.csv, rendered into an H.264 MP4 and a GIF.

One plotter for all frames; each frame only changes the moving actor's ``user_matrix``,
the camera and the time label. Frames stream into ffmpeg (imageio-ffmpeg's own binary),
which encodes on the other core while the next frame renders.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyvista as pv
from numpy.typing import NDArray
from PIL import Image

from geometry.pose import pose_to_matrix, reference_point_world
from render.output import atomic_path
from render.scene3d import SceneMeshes, add_body, fit_distance, new_plotter, oblique_direction

Array = NDArray[np.float64]
VIEW_ANGLE_DEG = 30.0


@dataclass(frozen=True)
class AnimationSettings:
    """Video parameters; ``gif_width`` and ``gif_fps`` set the preview."""

    duration_s: float = 10.0
    fps: int = 30
    size: tuple[int, int] = (1280, 720)
    gif_width: int = 480
    gif_fps: int = 10
    crf: int = 23

    @property
    def frames(self) -> int:
        """Number of video frames (at least 2)."""
        return max(2, int(round(self.duration_s * self.fps)))


def _smoothstep(x: Array) -> Array:
    return x * x * (3.0 - 2.0 * x)


def camera_track(n: int, azimuth_deg: float = -62.0) -> tuple[Array, Array]:
    """Per-frame camera azimuth and elevation (degrees): a slow eased 30° orbit around
    ``azimuth_deg``."""
    s = _smoothstep(np.linspace(0.0, 1.0, n))
    return azimuth_deg - 15.0 + 30.0 * s, 18.0 + 8.0 * np.sin(np.pi * s)


def _even(v: int) -> int:
    return v - (v % 2)


@dataclass(frozen=True)
class FramePlan:
    """Per-frame trajectory times, poses and camera angles, plus the points the view fits."""

    times: Array
    poses: Array
    azimuth_deg: Array
    elevation_deg: Array
    fit: Array
    size: tuple[int, int]
    centre: Array
    distance: Array

    def camera(self, pl: pv.Plotter, i: int) -> None:
        """Set frame i's camera (smoothed focal point and distance, slow orbit)."""
        d = oblique_direction(self.elevation_deg[i], self.azimuth_deg[i])
        cam = pl.camera
        cam.focal_point = tuple(self.centre[i])
        cam.position = tuple(self.centre[i] + d * self.distance[i])
        cam.up = (0.0, 0.0, 1.0)
        cam.view_angle = VIEW_ANGLE_DEG
        pl.renderer.ResetCameraClippingRange()


def frame_plan(meshes: SceneMeshes, settings: AnimationSettings) -> FramePlan:
    """The frames of the animation: time maps linearly onto the trajectory's time range."""
    out = meshes.outputs
    n = settings.frames
    ts = np.linspace(out.times[0], out.times[-1], n)
    poses = out.poses_at(ts)
    az, el = camera_track(n, meshes.views.azimuth_deg)
    size = (_even(settings.size[0]), _even(settings.size[1]))
    fit = meshes.content_points(poses)
    centre, dist = _follow(meshes, poses, az, el, size[0] / size[1], settings.fps)
    return FramePlan(ts, poses, az, el, fit, size, centre, dist)


def _follow(
    meshes: SceneMeshes, poses: Array, az: Array, el: Array, aspect: float, fps: int
) -> tuple[Array, Array]:
    """Per-frame focal point and distance that keep the case and the moving body in view.

    Raw per-frame fits are smoothed over about a second (the distance after a running
    maximum, so smoothing never pulls the camera in too close), which gives a gliding camera.
    """
    from scipy.ndimage import gaussian_filter1d, maximum_filter1d

    static = meshes.content_points(None)
    hull = np.asarray(meshes.moving_hull)
    n = len(poses)
    centres = np.empty((n, 3))
    dists = np.empty(n)
    for i, p in enumerate(poses):
        m = pose_to_matrix(p)
        pts = np.vstack([static, hull @ m[:3, :3].T + m[:3, 3]])
        centres[i] = (pts.min(axis=0) + pts.max(axis=0)) / 2.0
        dists[i] = fit_distance(
            pts,
            centres[i],
            oblique_direction(el[i], az[i]),
            aspect,
            view_angle_deg=VIEW_ANGLE_DEG,
            margin=0.12,
        )
    if n > 3:
        sigma = max(1.0, 0.8 * fps)
        centres = gaussian_filter1d(centres, sigma, axis=0, mode="nearest")
        dists = maximum_filter1d(dists, size=max(1, int(2 * fps)) | 1, mode="nearest")
        dists = gaussian_filter1d(dists, sigma, mode="nearest")
    return centres, dists


def _title(meshes: SceneMeshes) -> str:
    from render.report import planner_name

    plan = meshes.outputs.plan
    planner = planner_name(plan)
    state = "certified" if plan.certified else "uncertified"
    return f"Removing {meshes.outputs.moving.replace('_', ' ')} ({planner}, {state} path)"


def animation_plotter(meshes: SceneMeshes, plan: FramePlan) -> tuple[pv.Plotter, pv.Actor, object]:
    """The one plotter of the animation: static bodies, bench, the moving actor, labels."""
    w, h = plan.size
    pl = new_plotter((w, h), depth_peeling=False, ssaa=False)
    pl.set_background("white", top=(0.80, 0.86, 0.95))
    meshes.add_static(pl)
    trail = reference_point_world(plan.poses, meshes.outputs.reference_point)
    pl.add_mesh(
        pv.lines_from_points(trail),
        color=(0.25, 0.25, 0.3),
        line_width=2,
        opacity=0.6,
        name="trail",
    )
    actor = add_body(pl, meshes.moving, pose_to_matrix(plan.poses[0]))
    pl.add_text(_title(meshes), position="upper_left", font_size=11, color="black")
    label = pl.add_text("t = 0.00 s", position=(w - 150, 12), font_size=11, color="black")
    plan.camera(pl, 0)
    return pl, actor, label


def render_animation(
    meshes: SceneMeshes,
    mp4: Path,
    gif: Path | None,
    settings: AnimationSettings = AnimationSettings(),
    *,
    progress: bool = True,
) -> list[Path]:
    """Render the trajectory to ``mp4`` (H.264, yuv420p) and a small ``gif``; returns the paths.

    Animation time maps linearly onto the trajectory's time range. Both files are written
    under temporary names and renamed only when complete.
    """
    import imageio_ffmpeg
    from tqdm import tqdm

    plan = frame_plan(meshes, settings)
    n = settings.frames
    w, h = plan.size
    ts, poses = plan.times, plan.poses

    pl, actor, label = animation_plotter(meshes, plan)

    gif_every = max(1, int(round(settings.fps / max(settings.gif_fps, 1))))
    gif_h = _even(max(2, int(round(settings.gif_width * h / w))))
    gif_frames: list[Image.Image] = []
    written: list[Path] = []
    with atomic_path(mp4) as tmp_mp4:
        writer = imageio_ffmpeg.write_frames(
            str(tmp_mp4),
            (w, h),
            fps=settings.fps,
            codec="libx264",
            quality=None,
            macro_block_size=2,
            ffmpeg_log_level="error",
            output_params=[
                "-crf",
                str(settings.crf),
                "-preset",
                "veryfast",
                "-threads",
                "1",
                "-movflags",
                "+faststart",
                "-f",
                "mp4",
            ],
        )
        writer.send(None)
        try:
            for i in tqdm(range(n), desc="animation", unit="frame", disable=not progress):
                actor.user_matrix = pose_to_matrix(poses[i])
                plan.camera(pl, i)
                label.SetInput(f"t = {ts[i] - ts[0]:5.2f} s")
                pl.render()
                frame = np.asarray(pl.screenshot(return_img=True), dtype=np.uint8)
                if frame.shape[:2] != (h, w):
                    raise RuntimeError(f"rendered frame {frame.shape} is not {w}x{h}")
                writer.send(np.ascontiguousarray(frame[:, :, :3]))
                if gif is not None and i % gif_every == 0:
                    gif_frames.append(
                        Image.fromarray(frame[:, :, :3]).resize(
                            (settings.gif_width, gif_h), Image.BOX
                        )
                    )
        finally:
            writer.close()
            pl.close()
    written.append(mp4)
    if gif is not None and gif_frames:
        save_gif(gif_frames, gif, fps=settings.fps / gif_every)
        written.append(gif)
    return written


def save_gif(frames: list[Image.Image], dest: Path, *, fps: float) -> Path:
    """Write frames as a looping GIF (one shared adaptive palette) atomically."""
    palette_src = frames[len(frames) // 2].quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    pal = [f.quantize(palette=palette_src, dither=Image.Dither.NONE) for f in frames]
    with atomic_path(dest) as tmp:
        pal[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=pal[1:],
            duration=int(round(1000.0 / fps)),
            loop=0,
            optimize=False,
            disposal=1,
        )
    return dest
