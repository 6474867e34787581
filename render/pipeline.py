"""Render everything for a plan folder: figures, animation, GIF preview and report.md."""

from __future__ import annotations

import math
import time
from pathlib import Path

from geometry.errors import InputError

FIGURE_DIR = "figures"
MP4_NAME = "animation.mp4"
GIF_NAME = "animation.gif"
REPORT_NAME = "report.md"


def check_options(duration_s: float, fps: int) -> None:
    """Raise InputError naming the option for a non-positive duration or frame rate."""
    if not (isinstance(duration_s, int | float) and math.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"--duration: must be a positive number of seconds, got {duration_s!r}")
    if not (isinstance(fps, int) and 1 <= fps <= 120):
        raise InputError(f"--fps: must be an integer 1..120, got {fps!r}")
    if duration_s * fps > 20000:
        raise InputError(f"--duration/--fps: {duration_s} s at {fps} fps is too many frames")


def render_all(
    out_dir: Path,
    *,
    duration_s: float = 10.0,
    fps: int = 30,
    progress: bool = True,
    scene: Path | None = None,
    animation: bool = True,
    timings: dict[str, float] | None = None,
) -> list[Path]:
    """Render every figure, the animation and report.md for the plan outputs in ``out_dir``.

    Reads ``plan.json``, ``path.csv``, ``trajectory.csv``, ``tree.npz`` and the scene
    (``plan.json``'s ``scene`` key, or ``scene``). All inputs are validated first: bad or
    inconsistent input raises :class:`geometry.errors.InputError` naming the file before
    anything is written. Outputs go to ``out_dir/figures/*.png|pdf``, ``out_dir/animation.mp4``,
    ``out_dir/animation.gif`` and ``out_dir/report.md``, each written under a temporary
    name and renamed. Returns the written paths; ``timings`` (if given) receives seconds per
    stage. Raises :class:`render.offscreen.OffscreenUnavailable` without EGL/OSMesa.
    """
    from render.inputs import load_outputs
    from render.offscreen import ensure_offscreen

    t_all = time.perf_counter()
    stage: dict[str, float] = {} if timings is None else timings
    check_options(duration_s, fps)
    out_dir = Path(out_dir)
    t0 = time.perf_counter()
    outputs = load_outputs(out_dir, scene)
    ensure_offscreen()

    from render import figures
    from render.animation import AnimationSettings, render_animation
    from render.kinematics import kinematics_figure
    from render.report import write_report
    from render.scene3d import SceneMeshes

    meshes = SceneMeshes(outputs)
    stage["load_s"] = time.perf_counter() - t0
    fig_dir = out_dir / FIGURE_DIR
    written: list[Path] = []
    steps = [
        ("path_figure_s", figures.path_figure),
        ("trees_3d_s", figures.tree_figure_3d),
        ("trees_2d_s", figures.tree_figure_2d),
        ("keyposes_s", figures.keyposes_figure),
        ("kinematics_s", kinematics_figure),
    ]
    for name, fn in steps:
        t = time.perf_counter()
        written += fn(meshes, fig_dir)
        stage[name] = time.perf_counter() - t
        if progress:
            print(f"render: {name[:-2]} {stage[name]:.1f} s", flush=True)
    if animation:
        t = time.perf_counter()
        settings = AnimationSettings(duration_s=float(duration_s), fps=int(fps))
        written += render_animation(
            meshes, out_dir / MP4_NAME, out_dir / GIF_NAME, settings, progress=progress
        )
        stage["animation_s"] = time.perf_counter() - t
    stage["total_s"] = time.perf_counter() - t_all
    shown = {k[:-2].replace("_", " "): v for k, v in stage.items() if k != "load_s"}
    written.append(write_report(outputs, written, out_dir / REPORT_NAME, render_times=shown))
    return written
