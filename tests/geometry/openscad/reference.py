"""The OpenSCAD 2021.01 binary (Debian ``openscad``), the reference of the fidelity tests;
they skip when it is absent."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

OPENSCAD = shutil.which("openscad")
NO_OPENSCAD = "the OpenSCAD binary (2021.01) is not installed (apt: openscad): no reference"
needs_openscad = pytest.mark.skipif(OPENSCAD is None, reason=NO_OPENSCAD)


def openscad_export(path: Path, suffix: str, tmp_path: Path) -> str:
    """Run the OpenSCAD binary on a file and return the exported text (.csg, .echo, .stl)."""
    out = tmp_path / f"{path.stem}{suffix}"
    subprocess.run(
        [str(OPENSCAD), "-o", str(out), str(path)],
        check=True,
        capture_output=True,
        timeout=120,
        cwd=path.parent,
    )
    return out.read_text()
