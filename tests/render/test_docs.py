"""scripts.make_docs: small copies of the path figure, the tree figure and a GIF."""

from __future__ import annotations

from pathlib import Path

from PIL import Image

from scripts.make_docs import main


def test_make_docs_from_rendered(rendered: dict, tmp_path: Path) -> None:
    docs = tmp_path / "docs"
    assert main(["--plan", str(rendered["out"]), "--docs", str(docs)]) == 0
    for name in ("path.png", "trees.png", "trees_3d.png"):
        with Image.open(docs / name) as im:
            assert im.format == "PNG" and im.width <= 900
    with Image.open(docs / "animation.gif") as im:
        assert im.format == "GIF" and im.n_frames >= 3 and im.width == 400


def test_make_docs_without_plan(tmp_path: Path, capsys) -> None:
    assert main(["--plan", str(tmp_path / "nothing"), "--docs", str(tmp_path / "docs")]) == 2
    assert "plan.json" in capsys.readouterr().err
    assert not (tmp_path / "docs").exists()
