"""The README's library example, run as written on a small scene (a peg through a plate).

The block under "## As a library" is extracted from README.md and executed with its two
input files swapped for a peg-in-a-plate assembly and its problem, so the documented API
cannot drift from the code.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SCAD_IN_README = "scad/sm465_assembled.scad"
PROBLEM_IN_README = "problems/sm465.toml"

PEG_SCAD = """module plate() difference() {
    cube([10, 200, 200], center = true);
    rotate([0, 90, 0]) cylinder(r = 20, h = 40, center = true, $fn = 48);
}
module peg() cylinder(r = 8, h = 80, center = true, $fn = 32);
plate();
translate([-70, 0, 0]) rotate([0, 90, 0]) peg();
"""

PEG_PROBLEM = """scene = "build/scene.json"
moving = "peg"
[goal]
position = [70.0, 0.0, 0.0]
rotation_deg = [0.0, 90.0, 0.0]
[bounds]
lo = [-120.0, -100.0, -100.0]
hi = [120.0, 100.0, 100.0]
[planner]
time_limit_s = 600.0
max_iterations = 20000
[shortcut]
iterations = 20
"""


def readme_example() -> str:
    """The first python block of the README's "As a library" section."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## As a library\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert blocks, "README: no python block under '## As a library'"
    return blocks[0]


def test_the_readme_example_is_ten_lines_or_so() -> None:
    code = [line for line in readme_example().splitlines() if line.strip()]
    assert len(code) <= 12
    assert SCAD_IN_README in readme_example() and PROBLEM_IN_README in readme_example()


def test_the_readme_example_runs_on_a_small_scene(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from render.api import offscreen_available

    if not offscreen_available():  # pragma: no cover - depends on the machine
        pytest.skip("no off-screen renderer (EGL or OSMesa) for the example's render step")
    (tmp_path / "peg.scad").write_text(PEG_SCAD)
    (tmp_path / "peg.toml").write_text(PEG_PROBLEM)
    code = readme_example().replace(SCAD_IN_README, "peg.scad")
    code = code.replace(PROBLEM_IN_README, "peg.toml")
    monkeypatch.chdir(tmp_path)
    names: dict[str, object] = {}
    exec(compile(code, "README.md", "exec"), names)  # noqa: S102 - the documented example
    assert names["scene"].bodies == ("plate", "peg")  # type: ignore[attr-defined]
    assert names["result"].solved and names["check"].ok  # type: ignore[attr-defined]
    for name in ("path.csv", "trajectory.csv", "tree.npz", "plan.json", "report.md"):
        assert (tmp_path / "out" / name).is_file(), name
    written = names["rendered"].files  # type: ignore[attr-defined]
    assert written[-1].name == "report.md" and any(f.suffix == ".gif" for f in written)
