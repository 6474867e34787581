"""benchmarks.narrow: a small run end to end, the summary's medians and ratios, bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from benchmarks import narrow as bn


def test_a_small_run_writes_results_and_summary(tmp_path: Path) -> None:
    out = tmp_path / "b"
    argv = ["--seeds", "1", "--peg-radii", "20", "--problems", "", "--sm465", ""]
    assert bn.main([*argv, "--peg-time", "20", "--out", str(out)]) == 0
    runs = json.loads((out / "results.json").read_text())["runs"]
    assert [r["variant"] for r in runs] == ["before", "after"]  # seed 1: the given order
    for r in runs:
        assert r["problem"] == "peg r=20"
        if r["solved"]:
            assert r["recertified"] is True
    summary = (out / "summary.md").read_text()
    assert "| peg r=20 | before |" in summary and "| peg r=20 | after |" in summary


def test_median_counts_unsolved_runs_as_slowest_and_ratios() -> None:
    assert bn.median([3.0, math.inf, 1.0]) == 3.0
    assert bn.median([1.0, 2.0, math.inf, math.inf]) == math.inf
    lo, hi = bn.bootstrap_median([1.0, 2.0, 3.0, 4.0, 5.0])
    assert 1.0 <= lo <= 3.0 <= hi <= 5.0

    def run(v: str, seed: int, t: float | None) -> dict:
        return {
            "problem": "p",
            "variant": v,
            "seed": seed,
            "solved": t is not None,
            "recertified": True if t is not None else None,
            "time_to_certified_s": t,
            "counts": {"iterations": 10, "discrete_checks": 5},
        }

    runs = [run("before", s, None if s < 3 else 4.0) for s in range(4)]
    runs += [run("after", s, 1.0) for s in range(4)]
    text = bn.summarize(runs, ["before", "after"])
    assert "| p | before | 1/4 | 1/1 | > limit" in text
    assert "| p | after | 4/4 | 4/4 | 1.00" in text
    assert "0.00 [" in text  # after / before: 1 s against runs that never solved


@pytest.mark.parametrize("argv", [["--variants", "nope"], ["--seeds", "x"]])
def test_bad_options_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert bn.main([*argv, "--peg-radii", "", "--problems", "", "--sm465", ""]) == 2
    assert "error" in capsys.readouterr().err
