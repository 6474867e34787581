"""benchmarks.native: the side-by-side race of the native and Python checks, its paired
ratio and the check that both made the same search."""

from __future__ import annotations

import numpy as np

from benchmarks import native as bench


def test_race_alternates_and_summary_reports_the_same_search() -> None:
    order = []

    def make(tag: str, path: str = "ab") -> bench.Runner:
        def run(seed: int) -> dict[str, object]:
            order.append((seed, tag))
            return {"solved": True, "iterations": seed, "checks": 5, "queries": 3, "path": path}

        return run

    runs = bench.race({"on": make("on"), "off": make("off")}, [1, 2, 3])
    assert order == [(1, "on"), (1, "off"), (2, "off"), (2, "on"), (3, "on"), (3, "off")]
    text, differing = bench.summarize({"toy": runs}, ["# t"])
    assert differing == 0 and "| toy | 3 |" in text and "3/3" in text
    runs = bench.race({"on": make("on"), "off": make("off", path="cd")}, [1, 2])
    text, differing = bench.summarize({"toy": runs}, ["# t"])
    assert differing == 2 and "toy seed 1: path differ" in text


def test_paired_ratio_is_the_geometric_mean_of_per_seed_ratios() -> None:
    on, off = [1.0, 2.0, 4.0, 8.0], [2.0, 4.0, 8.0, 16.0]
    g, lo, hi = bench.paired_ratio(on, off)
    assert g == lo == hi == 0.5
    g, lo, hi = bench.paired_ratio([1.0, 3.0, 1.0, 3.0], [2.0, 2.0, 2.0, 2.0])
    assert lo < g < hi and np.isclose(g, np.sqrt(0.75))


def test_bad_input_is_one_line_exit_2(capsys, tmp_path) -> None:
    assert bench.main(["--seeds", "3-x", "--out", str(tmp_path)]) == 2
    assert "--seeds" in capsys.readouterr().err
    assert bench.main(["--max-time", "-1", "--out", str(tmp_path)]) == 2
    assert not list(tmp_path.iterdir())
