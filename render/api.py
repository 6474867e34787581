"""The library API of rendering: an output folder's figures, animation and report.md.

    from render.api import render_folder

    rendered = render_folder("out", duration_s=4.0, fps=10)   # Rendered: files, timings

Render reads the planner's files only (plan.json, path.csv, trajectory.csv, tree.npz and
the scene they name): nothing here imports the planner. ``offscreen_available`` says
whether this machine can render at all (EGL or OSMesa).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Rendered", "offscreen_available", "render_folder"]


@dataclass(frozen=True)
class Rendered:
    """What ``render_folder`` wrote (``files``, in order; report.md last) and the seconds
    each stage took (``timings``)."""

    files: tuple[Path, ...]
    timings: dict[str, float] = field(default_factory=dict)


def offscreen_available() -> bool:
    """True when an off-screen renderer (EGL or OSMesa) can be loaded here."""
    from render.offscreen import OffscreenUnavailable, ensure_offscreen

    try:
        ensure_offscreen()
    except OffscreenUnavailable:
        return False
    return True


def render_folder(
    out_dir: str | os.PathLike[str],
    *,
    duration_s: float = 10.0,
    fps: int = 30,
    scene: str | os.PathLike[str] | None = None,
    animation: bool = True,
    progress: bool = False,
) -> Rendered:
    """Render the plan folder ``out_dir``: figures/, animation.mp4 and .gif (unless
    ``animation`` is False) and report.md, each written atomically. ``scene`` replaces the
    scene plan.json names. InputError (naming the file or option) before anything is
    written; ``render.offscreen.OffscreenUnavailable`` without an off-screen renderer."""
    from render.pipeline import render_all

    timings: dict[str, float] = {}
    files = render_all(
        Path(out_dir),
        duration_s=duration_s,
        fps=fps,
        progress=progress,
        scene=None if scene is None else Path(scene),
        animation=animation,
        timings=timings,
    )
    return Rendered(tuple(files), timings)
