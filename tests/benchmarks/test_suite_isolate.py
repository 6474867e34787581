"""A run in its own process: whatever it does (fails on bad input, runs out of memory, hangs,
is killed while certifying), the suite gets a record saying so."""

from __future__ import annotations

from pathlib import Path

from benchmarks.suite.isolate import _outcome, run_isolated
from benchmarks.suite.record import FIELDS
from benchmarks.suite.spec import RunSpec


def spec(cfg: str, planner: str = "ours", memory_mb: int = 4096, grace: float = 60.0) -> RunSpec:
    return RunSpec("X", cfg, planner, 3, 1.0, memory_mb, grace)


def test_a_failing_run_is_a_crash_record(tmp_path: Path) -> None:
    missing = tmp_path / "missing.cfg"
    record = run_isolated(spec(str(missing)).to_json())
    assert record["status"] == "Crash" and record["solved"] is False
    assert str(missing) in record["error"] and "InputError" in record["error"]
    assert set(FIELDS) <= set(record) and (record["problem"], record["seed"]) == ("X", 3)


def test_a_run_out_of_memory_is_recorded(tmp_path: Path) -> None:
    record = run_isolated(spec(str(tmp_path / "x.cfg"), memory_mb=60).to_json())
    assert record["status"] == "Out of memory" and not record["solved"]
    assert record["error"]


def test_outcomes_of_killed_and_crashed_workers() -> None:
    s = spec("/x.cfg")
    killed = _outcome(s, None, None, None, "")
    assert killed["status"] == "Killed" and "61 s" in killed["error"]
    planned = {"problem": "X", "planner": "ours", "status": "Exact solution", "solved": True}
    cut = _outcome(s, None, None, planned, "")
    assert cut["solved"] and cut.get("certified") is None and "while certifying" in cut["error"]
    oom = _outcome(s, 1, None, None, "Traceback ...\nMemoryError\n")
    assert oom["status"] == "Out of memory" and "(exit code 1): MemoryError" in oom["error"]
    segv = _outcome(s, -11, None, None, "")
    assert segv["status"] == "Crash" and "signal 11" in segv["error"]
    done = {"status": "Timeout", "solved": False, "time_s": float("inf")}
    assert _outcome(s, 0, done, planned, "")["time_s"] is None  # strict JSON: no Infinity
