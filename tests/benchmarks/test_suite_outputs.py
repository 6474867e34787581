"""The suite's numbers and files from hand-made records: medians with unsolved runs, the
best peer, our ratios, strict JSON, OMPL logs, the Planner Arena database, the plot."""

from __future__ import annotations

import json
import math
import sqlite3
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from benchmarks.certify import ompl_length
from benchmarks.ompl_log import read_log
from benchmarks.suite.outputs import log_name, write_outputs
from benchmarks.suite.record import base_record
from benchmarks.suite.spec import RunSpec
from benchmarks.suite.stats import best, our_ratios, ratio, rows_of
from benchmarks.suite.summary import fmt_ratio, summary_text


def record(planner: str, seed: int, time_s: float | None, certified: bool | None = True,
           problem: str = "P", real: int = 0) -> dict[str, Any]:  # fmt: skip
    """A finished run: solved in ``time_s`` seconds, or unsolved (None) at the 10 s limit."""
    r = base_record(RunSpec(problem, "/p.cfg", planner, seed, 10.0, 0, 1.0))
    r.update(status="Timeout", time_s=10.0, checks=100 * seed, wall_s=11.0)
    if time_s is not None:
        r.update(status="Exact solution", solved=True, time_s=time_s, certified=certified,
                 length=2.0 * seed, path_states=3, real_collision_motions=real,
                 path=[[0.0, 0, 0, 1, 0, 0, 0], [1.0, 0, 0, 1, 0, 0, 0]])  # fmt: skip
    return r


def suite_records() -> list[dict[str, Any]]:
    recs = []
    for seed in (1, 2, 3, 4):
        recs.append(record("ours", seed, 0.1 * seed))
        recs.append(record("py:RRT", seed, 1.0 * seed if seed < 4 else None))  # 3/4
        recs.append(record("py:PRM", seed, 2.0 * seed))  # 4/4, slower
        recs.append(record("cpp:BiTRRT", seed, 0.05 * seed, certified=seed != 2, real=1))
    recs.append(record("ours", 1, None, problem="Q"))
    recs.append(record("cpp:BiTRRT", 1, None, problem="Q"))
    return recs


def test_rows_best_and_ratios() -> None:
    rows = rows_of(suite_records())
    p = {r.planner: r for r in rows if r.problem == "P"}
    assert (p["py:RRT"].solved, p["py:RRT"].runs) == (3, 4)
    assert math.isinf(p["py:RRT"].times[-1])
    assert p["py:RRT"].median_s == pytest.approx(2.5)  # (2 + 3) / 2
    assert p["ours"].median_s == pytest.approx(0.25)
    assert (p["cpp:BiTRRT"].certified, p["cpp:BiTRRT"].rejected) == (3, 1)
    assert p["cpp:BiTRRT"].real_collisions == 1
    lo, hi = p["ours"].interval
    assert 0.1 <= lo <= 0.25 <= hi <= 0.4
    # most solved first: PRM 4/4 beats RRT 3/4 although RRT is faster where it solves
    best_py = best(rows, "P", "py")
    assert best_py is not None and best_py.planner == "py:PRM"
    ratios = our_ratios(rows, "P")
    assert ratios["py"] is not None and ratios["cpp"] is not None
    assert ratios["py"][1].value == pytest.approx(0.25 / 5.0)
    assert ratios["cpp"][1].value == pytest.approx(0.25 / 0.125)
    assert ratios["py"][1].low <= 0.05 <= ratios["py"][1].high
    unsolved = [record("py:RRT", seed, None, problem="Q") for seed in (1, 2)]
    solved_ours = [record("ours", seed, 2.0, problem="Q") for seed in (1, 2)]
    r = ratio(rows_of(solved_ours)[0], rows_of(unsolved)[0])
    assert (r.bound, r.value) == ("<", pytest.approx(0.2))  # 2 s against > 10 s
    assert fmt_ratio(r) == "< 0.20"
    r = ratio(rows_of(unsolved)[0], rows_of(solved_ours)[0])
    assert (r.bound, fmt_ratio(r)) == (">", "> 5.00")
    both_unsolved = our_ratios(rows, "Q")["cpp"]
    assert both_unsolved is not None and math.isnan(both_unsolved[1].value)
    assert our_ratios(rows, "Q")["py"] is None  # no Python peer ran on Q


def test_summary_text() -> None:
    text = summary_text(rows_of(suite_records()), {"date": "today", "code": "abc"})
    assert "- date: today" in text and "- code: abc" in text
    assert "| P (10) | 4/4, 0.250 [" in text
    assert "PRM 4/4, 5.000 [" in text and "| 0.05 [" in text
    assert "| Q (10) | 0/1, > 10 [> 10, > 10] |" in text
    assert "| py:RRT | 3/4 | 2.500 [" in text
    assert "| cpp:BiTRRT | 4 | 1 | 1 |" in text  # rejections per planner


def test_records_are_written_as_strict_json() -> None:
    from geometry.formats.jsonio import json_text

    text = json_text({"a": math.inf, "b": [np.float64("nan"), np.int64(3)], "c": np.ones(2)})
    assert json.loads(text) == {"a": None, "b": [None, 3], "c": [1.0, 1.0]}


def test_ompl_length_matches_ompls_metric() -> None:
    half_turn_z = [0.0, 0, 0, np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]  # 90 deg about z
    path = [[0.0, 0, 0, 1, 0, 0, 0], [3.0, 4, 0, 1, 0, 0, 0], [3.0, 4, 0, *half_turn_z[3:]]]
    assert ompl_length(path) == pytest.approx(5.0 + np.pi / 4)  # acos|q.q'| = half the angle
    assert ompl_length(path[:1]) == 0.0


def _strict(text: str) -> Any:
    def refuse(token: str) -> None:
        raise ValueError(f"non-strict JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def test_write_outputs(tmp_path: Path) -> None:
    recs = suite_records()
    write_outputs(tmp_path, recs, {"date": "today"})
    doc = _strict((tmp_path / "results.json").read_text())
    assert doc["date"] == "today" and len(doc["runs"]) == len(recs)
    assert list(doc["runs"][0])[:3] == ["problem", "planner", "family"]
    assert list(doc["runs"][0])[-1] == "path"
    log = read_log(tmp_path / "P.log")
    names = [p.name for p in log.planners]
    assert names == ["ours", "pyompl_RRT", "pyompl_PRM", "geometric_BiTRRT"]
    assert log.run_count == "4"
    assert log.planners[1].column("solved") == ["1", "1", "1", "0"]
    assert log.planners[3].column("certified") == ["1", "0", "1", "1"]
    assert log.planners[1].column("certified")[-1] == ""  # no path, no verdict
    db = sqlite3.connect(tmp_path / "arena.db")
    assert db.execute("SELECT COUNT(*) FROM runs").fetchone() == (len(recs),)
    assert db.execute("SELECT COUNT(*) FROM experiments").fetchone() == (2,)
    assert (tmp_path / "times.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "summary.md").read_text().startswith("# Suite benchmark")


def test_log_names() -> None:
    assert [log_name(x) for x in ("ours", "py:KPIECE1", "cpp:PDST")] == [
        "ours",
        "pyompl_KPIECE1",
        "geometric_PDST",
    ]
