"""Build the meshes of an OpenSCAD assembly: ``python -m scripts.make_meshes --scad X --out DIR``.

Writes DIR/meshes/<body>.stl, DIR/meshes/<body>.colors.npy and DIR/scene.json (see
docs/architecture.md); skips the work when the inputs have not changed. Bad input: one
line on stderr, exit code 2, nothing written (the output folder is checked first);
Ctrl-C exits 130, SIGTERM 143, leaving no temporary file (``scripts.cli``). The
interpreter's resource limits come from ``SCAD_*`` environment variables (README,
"Limits"; ``geometry/openscad/limits.py``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from scripts import cli

DEFAULT_SCAD = "scad/sm465_assembled.scad"
DEFAULT_OUT = "build"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """Command-line options."""
    parser = cli.ArgumentParser(
        prog="python -m scripts.make_meshes", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--scad", default=DEFAULT_SCAD, help=f"assembly file ({DEFAULT_SCAD})")
    parser.add_argument("--out", default=DEFAULT_OUT, help=f"output folder ({DEFAULT_OUT})")
    return parser.parse_args(argv)


def report(scene_path: Path, seconds: float) -> str:
    """Human-readable summary of a scene.json: bodies, triangles, volumes, build time."""
    data = json.loads(scene_path.read_text(encoding="utf-8"))
    lines = [f"{scene_path} ({data['source']})"]
    for b in data["bodies"]:
        pieces = b.get("pieces", 1)
        lines.append(
            f"  {b['name']:<28} {b['triangles']:>7} triangles  "
            f"{b['volume']:>14.3f} mm^3  {b['mesh']}"
            + (f"  ({pieces} pieces)" if pieces > 1 else "")
        )
    lines.append(f"done in {seconds:.3f} s")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    args = parse_args(argv)
    from geometry.openscad import update_scene

    start = time.perf_counter()
    try:
        cli.check_output_dir(args.out)
        cli.check_output_dir(Path(args.out) / "meshes", "--out")
        update = update_scene(args.scad, args.out)
    except MemoryError:  # the limits should prevent it: one line, nothing written
        print(
            f"make_meshes: error: {args.scad}: out of memory while building (lower the "
            "SCAD_MAX_* limits; see the README's Limits)",
            file=sys.stderr,
        )
        return cli.EXIT_INPUT
    if update.up_to_date:
        print(f"{update.path}: up to date")
    print(report(update.path, time.perf_counter() - start))
    return 0


def entry(argv: list[str] | None = None) -> int:
    """The command as ``python -m scripts.make_meshes`` runs it: ``main`` with ``cli.run``'s
    one-line exits (what the fuzz harness calls too)."""
    return cli.run(main, "make_meshes", argv)


if __name__ == "__main__":
    sys.exit(entry())
