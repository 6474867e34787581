"""Before/after of one planner over two suite journals: medians, ratios, the same search."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.suite.compare import main, read_runs


def _journal(folder: Path, runs: list[tuple[str, str, int, float | None, int]]) -> Path:
    folder.mkdir()
    lines = []
    for problem, planner, seed, t, iters in runs:
        rec = {
            "problem": problem,
            "planner": planner,
            "seed": seed,
            "solved": t is not None,
            "time_s": 30.0 if t is None else t,
            "iterations": iters,
            "checks": 10 * iters,
        }
        lines.append(json.dumps({"spec": {}, "record": rec}))
    (folder / "runs.jsonl").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return folder


def test_a_faster_same_search_and_a_changed_one(tmp_path: Path) -> None:
    before = _journal(
        tmp_path / "before",
        [("Easy", "ours", s, 1.0 * s, 7) for s in (1, 2, 3)]
        + [("Home", "ours", s, 10.0, 100 + s) for s in (1, 2, 3)]
        + [("Easy", "py:RRT", 1, 0.5, 3)],
    )
    after = _journal(
        tmp_path / "after",
        [("Easy", "ours", s, 0.5 * s, 7) for s in (1, 2, 3)]
        + [
            ("Home", "ours", 1, 5.0, 50),
            ("Home", "ours", 2, None, 9),
            ("Home", "ours", 3, 5.0, 50),
        ],
    )
    assert set(read_runs(before, "ours")) == {(p, s) for p in ("Easy", "Home") for s in (1, 2, 3)}
    out = tmp_path / "ab.md"
    assert main([str(before), str(after), "--out", str(out)]) == 0
    rows = {line.split(" | ")[0].strip("| "): line for line in out.read_text().splitlines()[2:]}
    easy, home = rows["Easy"].split(" | "), rows["Home"].split(" | ")
    assert easy[2].startswith("3/3, 2 ") and easy[3].startswith("3/3, 1 ")
    assert easy[4].startswith("0.50") and easy[5].startswith("0.50")
    assert easy[6].startswith("yes")
    assert home[3].startswith("2/3, 5 ")  # one unsolved after: counted as the slowest
    assert home[6].startswith("no")  # a different search (other iterations)


def test_a_missing_journal_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([str(tmp_path / "nowhere"), str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "runs.jsonl" in err[0] and "no suite journal" in err[0]
