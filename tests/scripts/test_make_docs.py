"""scripts.make_docs: the README's options table is the one the declarations give."""

from __future__ import annotations

from pathlib import Path

import pytest

from planner.problem import options_table
from scripts import make_docs


def test_the_readme_options_table_is_up_to_date() -> None:
    """Regenerate with ``python -m scripts.make_docs --options`` when this fails."""
    text = make_docs.README.read_text(encoding="utf-8")
    assert make_docs.with_options_table(text, options_table()) == text
    rows = options_table()
    for key in ("planner.seed", "planner.resolution_mm", "trajectory.dt_s", "bounds.lo"):
        assert any(r.startswith(f"| `{key}` |") for r in rows)


def test_the_table_is_rewritten_between_the_markers(tmp_path: Path) -> None:
    readme = tmp_path / "README.md"
    readme.write_text(
        f"# x\n\nbefore\n\n{make_docs.OPTIONS_BEGIN}\n| stale |\n{make_docs.OPTIONS_END}\n\nafter\n"
    )
    assert make_docs.update_options_table(readme) is True
    text = readme.read_text()
    assert "| stale |" not in text and text.startswith("# x\n\nbefore\n\n")
    assert text.endswith(f"{make_docs.OPTIONS_END}\n\nafter\n")
    assert "\n".join(options_table()) in text
    assert make_docs.update_options_table(readme) is False  # already up to date
    with pytest.raises(ValueError, match="options table"):
        make_docs.with_options_table("no markers", ["| x |"])
