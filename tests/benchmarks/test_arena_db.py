"""The Planner Arena database: schema, contents, views, and agreement with OMPL's own
``ompl_benchmark_statistics`` (the PyPI ompl package) on the same logs."""

from __future__ import annotations

import contextlib
import io
import sqlite3
from pathlib import Path

import pytest

from benchmarks.arena_db import build_database
from benchmarks.ompl_log import write_log
from tests.benchmarks.test_ompl_log import sample_log

TABLES = ("experiments", "plannerConfigs", "enums", "runs", "progress")
VIEWS = ("bestPlannerConfigsPerExperiment", "bestPlannerConfigs")


def _columns(db: sqlite3.Connection, table: str) -> list[tuple[str, str]]:
    return [(r[1], r[2]) for r in db.execute(f"PRAGMA table_info({table})")]


def _rows(db: sqlite3.Connection, table: str) -> list[tuple]:
    return db.execute(f"SELECT * FROM {table}").fetchall()


def test_schema_and_contents(tmp_path: Path) -> None:
    db_file = build_database(tmp_path / "a.db", [sample_log()])
    db = sqlite3.connect(db_file)
    kinds = dict(db.execute("SELECT name, type FROM sqlite_master WHERE name NOT LIKE 'sqlite%'"))
    assert {t: kinds[t] for t in TABLES} == dict.fromkeys(TABLES, "table")
    assert {v: kinds[v] for v in VIEWS} == dict.fromkeys(VIEWS, "view")
    exp_cols = [c for c, _ in _columns(db, "experiments")]
    assert exp_cols[:12] == ["id", "name", "totaltime", "timelimit", "memorylimit", "runcount",
                             "version", "hostname", "cpuinfo", "date", "seed", "setup"]  # fmt: skip
    assert exp_cols[12:] == ["clearance"]  # the experiment property
    (exp,) = _rows(db, "experiments")
    assert exp[1:8] == ("tiny", 3.5, 20.0, 1000.0, 2, "OMPL 1.5.2", "box")
    assert exp[11] == "line one\nline two\n" and exp[12] == 0.5
    assert [r[1] for r in _rows(db, "plannerConfigs")] == ["geometric_RRT", "geometric_PRM"]
    assert _rows(db, "plannerConfigs")[0][2] == "range = 0\n;"
    assert ("status", 6, "Exact solution") in _rows(db, "enums")
    assert _columns(db, "runs")[3:] == [("solved", "BOOLEAN"), ("status", "ENUM"), ("time", "REAL")]
    runs = db.execute("SELECT plannerid, solved, status, time FROM runs ORDER BY id").fetchall()
    assert runs == [(1, 1, 6, 0.25), (1, 0, 4, None), (2, 1, None, 1.5)]
    progress = db.execute("SELECT runid, time, best_cost FROM progress ORDER BY runid, time")
    assert progress.fetchall() == [(1, 0.1, 5.0), (1, 0.2, 4.0), (2, 0.1, None)]
    best = db.execute("SELECT plannerid, avg_solved FROM bestPlannerConfigs").fetchall()
    assert best == [(2, 1.0), (1, 0.5)]  # PRM solved all, RRT half


def test_append_adds_an_experiment(tmp_path: Path) -> None:
    build_database(tmp_path / "a.db", [sample_log()])
    build_database(tmp_path / "a.db", [sample_log()], append=True)
    db = sqlite3.connect(tmp_path / "a.db")
    assert len(_rows(db, "experiments")) == 2 and len(_rows(db, "runs")) == 6
    assert len(_rows(db, "plannerConfigs")) == 2  # same name and settings: reused


def test_matches_ompls_own_statistics_script(tmp_path: Path) -> None:
    stats = pytest.importorskip("ompl._benchmark_statistics", reason="PyPI ompl not installed")
    log_file = tmp_path / "a.log"
    write_log(log_file, sample_log())
    ours = sqlite3.connect(build_database(tmp_path / "ours.db", [log_file]))
    with contextlib.redirect_stdout(io.StringIO()):
        stats.readBenchmarkLog(str(tmp_path / "ref.db"), [str(log_file)], False)
        stats.computeViews(str(tmp_path / "ref.db"), False)
    ref = sqlite3.connect(tmp_path / "ref.db")
    for table in (*TABLES, *VIEWS):
        assert _columns(ours, table) == _columns(ref, table), table
        assert _rows(ours, table) == _rows(ref, table), table
