"""Render the figures, the animation and report.md from an existing plan folder.

    python -m scripts.render --out DIR [--duration S] [--fps N] [--scene scene.json]

Exit status (``scripts.cli``): 0 on success, 2 on bad input (one line naming the file or
option; nothing written), 3 when off-screen rendering is unavailable (the message names
the packages to install), 130 on Ctrl-C and 143 on SIGTERM (no temporary file left), 70 on
an internal error (a bug).
"""

from __future__ import annotations

import sys
from pathlib import Path

from scripts import cli


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    ap = cli.ArgumentParser(
        prog="python -m scripts.render", description=(__doc__ or "").split("\n")[0]
    )
    ap.add_argument(
        "--out",
        required=True,
        type=Path,
        help="plan folder (plan.json, path.csv, trajectory.csv, tree.npz)",
    )
    ap.add_argument("--duration", type=float, default=10.0, help="animation length, s (10)")
    ap.add_argument("--fps", type=int, default=30, help="animation frame rate (30)")
    ap.add_argument(
        "--scene",
        type=Path,
        default=None,
        help="scene.json (default: the 'scene' named in plan.json)",
    )
    ap.add_argument("--no-animation", action="store_true", help="figures and report only")
    ap.add_argument("--quiet", action="store_true", help="no progress output")
    args = ap.parse_args(argv)

    from render.api import render_folder
    from render.offscreen import OffscreenUnavailable

    try:
        cli.check_output_dir(args.out / "figures", "--out")
        rendered = render_folder(
            args.out,
            duration_s=args.duration,
            fps=args.fps,
            progress=not args.quiet,
            scene=args.scene,
            animation=not args.no_animation,
        )
    except OffscreenUnavailable as exc:
        print(f"render: error: {exc}", file=sys.stderr)
        return 3
    if not args.quiet:
        for f in rendered.files:
            print(f)
    return 0


def entry(argv: list[str] | None = None) -> int:
    """The command as ``python -m scripts.render`` runs it: ``main`` with ``cli.run``'s
    one-line exits (what the fuzz harness calls too)."""
    return cli.run(main, "render", argv)


if __name__ == "__main__":
    sys.exit(entry())
