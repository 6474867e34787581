"""Regenerate the README's options table and its small copies under docs/ from a plan
folder's renders.

    python -m scripts.make_docs [--plan out] [--docs docs] [--options]

Rewrites the README's options table from the option declarations
(``planner.problem.options_table``), then writes ``docs/path.png``, ``docs/trees.png``
(the 2D tree projections), ``docs/trees_3d.png`` and ``docs/animation.gif`` (downscaled
from the MP4); ``--options``: the table only. Renders first when the plan folder has no
figures yet. Exit 2 when the plan outputs are missing or bad (message names the file).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from PIL import Image

REPO = Path(__file__).resolve().parents[1]

#: (source relative to the plan folder, destination name, width in pixels)
COPIES = (
    ("figures/path.png", "path.png", 900),
    ("figures/trees_2d.png", "trees.png", 900),
    ("figures/trees_3d.png", "trees_3d.png", 900),
)
GIF_WIDTH = 400
GIF_FPS = 8
README = REPO / "README.md"
#: the README's options table sits between these lines
OPTIONS_BEGIN = "<!-- options table: written by python -m scripts.make_docs --options -->"
OPTIONS_END = "<!-- end of the options table -->"


def with_options_table(text: str, rows: list[str]) -> str:
    """``text`` (the README) with the lines between the options-table markers replaced by
    ``rows`` (a blank line either side); ValueError when the markers are missing."""
    head, begin, rest = text.partition(OPTIONS_BEGIN + "\n")
    _, end, tail = rest.partition(OPTIONS_END)
    if not begin or not end:
        raise ValueError(f"the README has no {OPTIONS_BEGIN!r} ... {OPTIONS_END!r} block")
    return head + begin + "\n" + "\n".join(rows) + "\n\n" + end + tail


def update_options_table(readme: Path = README) -> bool:
    """Rewrite the README's options table from the declarations; True when it changed."""
    from geometry.formats.atomic import write_text_atomic
    from planner.problem import options_table

    text = readme.read_text(encoding="utf-8")
    new = with_options_table(text, options_table())
    if new != text:
        write_text_atomic(readme, new)
    return new != text


def shrink_png(src: Path, dest: Path, width: int) -> Path:
    """Write a downscaled (Lanczos) copy of a PNG, atomically."""
    from render.output import save_png

    with Image.open(src) as im:
        im = im.convert("RGB")
        h = max(1, round(im.height * width / im.width))
        small = im.resize((width, h), Image.LANCZOS) if im.width > width else im.copy()
    return save_png(np.asarray(small), dest)


def gif_from_mp4(mp4: Path, dest: Path, *, width: int = GIF_WIDTH, fps: int = GIF_FPS) -> Path:
    """A small looping GIF from the MP4: every n-th frame, downscaled, one palette."""
    import imageio_ffmpeg

    from render.animation import save_gif

    gen = imageio_ffmpeg.read_frames(str(mp4))
    meta = next(gen)
    w, h = meta["size"]
    every = max(1, round(float(meta.get("fps") or 30) / fps))
    height = max(2, round(h * width / w) // 2 * 2)
    frames = []
    for i, raw in enumerate(gen):
        if i % every == 0:
            img = Image.fromarray(np.frombuffer(raw, np.uint8).reshape(h, w, 3))
            frames.append(img.resize((width, height), Image.LANCZOS))
    if not frames:
        from geometry.errors import InputError

        raise InputError(f"{mp4}: no frames")
    return save_gif(frames, dest, fps=float(meta.get("fps") or 30) / every)


def make_docs(plan_dir: Path, docs: Path) -> list[Path]:
    """Write the docs copies; render the plan folder first if its figures are missing."""
    from geometry.errors import InputError

    needed = [plan_dir / s for s, _, _ in COPIES] + [plan_dir / "animation.mp4"]
    if not all(p.is_file() for p in needed):
        from render.pipeline import render_all

        render_all(plan_dir)
    for p in needed:
        if not p.is_file():
            raise InputError(f"{p}: not rendered")
    written = [shrink_png(plan_dir / s, docs / d, w) for s, d, w in COPIES]
    written.append(gif_from_mp4(plan_dir / "animation.mp4", docs / "animation.gif"))
    return written


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    ap = argparse.ArgumentParser(
        prog="python -m scripts.make_docs", description=(__doc__ or "").split("\n")[0]
    )
    ap.add_argument("--plan", type=Path, default=REPO / "out", help="plan folder (out)")
    ap.add_argument("--docs", type=Path, default=REPO / "docs", help="destination (docs)")
    ap.add_argument("--options", action="store_true", help="the README's options table only")
    args = ap.parse_args(argv)
    from geometry.errors import InputError
    from render.offscreen import OffscreenUnavailable

    changed = update_options_table()
    print(f"{README}: options table {'rewritten' if changed else 'up to date'}")
    if args.options:
        return 0
    try:
        files = make_docs(args.plan, args.docs)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OffscreenUnavailable as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    for f in files:
        print(f"{f} ({f.stat().st_size // 1024} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
