"""The Planner Arena SQLite database, built from OMPL benchmark logs.

Follows the schema of OMPL's ``ompl_benchmark_statistics.py`` (what ``plannerarena``
reads): tables ``experiments`` (one row per log: name, totaltime, timelimit,
memorylimit, runcount, version "OMPL 1.5.2", hostname, cpuinfo, date, seed, setup,
plus a column per experiment property), ``plannerConfigs`` (name, settings: the common
properties as "name = value\\n;" items), ``enums`` (name, value, description),
``runs`` (experimentid, plannerid, a column per run property: spaces become
underscores, the declared type is the column type) and ``progress`` (runid, time, a
column per progress property); views ``bestPlannerConfigsPerExperiment`` and
``bestPlannerConfigs`` (highest mean solved rate, then lowest mean total time).
Values are stored as the log's strings ("", "nan" and "inf" as NULL) so SQLite's
column affinity converts them exactly as the reference script's inserts do.
"""

from __future__ import annotations

import os
import sqlite3
from collections.abc import Iterable
from pathlib import Path

from benchmarks.ompl_log import ExperimentLog, PlannerLog, read_log
from geometry.formats.atomic import atomic_path

SCHEMA = """
CREATE TABLE IF NOT EXISTS experiments
    (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512), totaltime REAL,
     timelimit REAL, memorylimit REAL, runcount INTEGER, version VARCHAR(128),
     hostname VARCHAR(1024), cpuinfo TEXT, date DATETIME, seed VARCHAR(24), setup TEXT);
CREATE TABLE IF NOT EXISTS plannerConfigs
    (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512) NOT NULL, settings TEXT);
CREATE TABLE IF NOT EXISTS enums
    (name VARCHAR(512), value INTEGER, description TEXT, PRIMARY KEY (name, value));
CREATE TABLE IF NOT EXISTS runs
    (id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER, plannerid INTEGER,
     FOREIGN KEY (experimentid) REFERENCES experiments(id) ON DELETE CASCADE,
     FOREIGN KEY (plannerid) REFERENCES plannerConfigs(id) ON DELETE CASCADE);
CREATE TABLE IF NOT EXISTS progress
    (runid INTEGER, time REAL, PRIMARY KEY (runid, time),
     FOREIGN KEY (runid) REFERENCES runs(id) ON DELETE CASCADE);
"""

_MEAN_PER_CONFIG = """
SELECT plannerid, plannerConfigs.name AS plannerName, experimentid, solved, {total}
FROM plannerConfigs INNER JOIN experiments INNER JOIN runs
ON plannerConfigs.id = runs.plannerid AND experiments.id = runs.experimentid
"""


def _null(value: str) -> str | None:
    return None if value in ("", "nan", "inf", "-inf") else value


def _block(text: str) -> str:
    """A <<<| ... |>>> block's text as stored: every line newline-terminated."""
    return "".join(line + "\n" for line in text.split("\n")) if text else ""


def _columns(c: sqlite3.Cursor, table: str) -> set[str]:
    return {row[1] for row in c.execute(f"PRAGMA table_info({table})")}


def _add_column(c: sqlite3.Cursor, table: str, name: str, sql_type: str) -> None:
    if name not in _columns(c, table):
        c.execute(f'ALTER TABLE {table} ADD "{name}" {sql_type}')


def _split_property(prop: str) -> tuple[str, str]:
    """("name TYPE") -> (column name with underscores, TYPE)."""
    words = prop.split()
    if len(words) < 2:
        raise ValueError(f"run property {prop!r} has no type")
    return "_".join(words[:-1]), words[-1]


def add_log(conn: sqlite3.Connection, log: ExperimentLog) -> int:
    """Insert one experiment (all its planners and runs); return its experiment id."""
    c = conn.cursor()
    c.executescript(SCHEMA)
    props: dict[str, tuple[str, str]] = {}
    for key, value in log.properties:
        words = key.split()
        props["".join(words[:-1]).replace("-", "_")] = (value, words[-1])
    for name in sorted(props):
        _add_column(c, "experiments", name, props[name][1])
    for enum in log.enums:
        if c.execute("SELECT 1 FROM enums WHERE name = ?", (enum[0],)).fetchone() is None:
            c.executemany(
                "INSERT INTO enums VALUES (?, ?, ?)",
                [(enum[0], i, d) for i, d in enumerate(enum[1:])],
            )
    names = ["name", "totaltime", "timelimit", "memorylimit", "runcount", "version"]
    names += ["hostname", "cpuinfo", "date", "seed", "setup", *props]
    values = [
        log.name,
        float(log.total_time),
        float(log.time_limit),
        float(log.memory_limit),
        int(log.run_count) if log.run_count is not None else -1,
        f"{log.library} {log.version or '0.0.0'}",
        log.host,
        _block(log.cpu_info) if log.cpu_info else None,
        log.start_time,
        log.seed,
        _block(log.setup),
        *(v for v, _ in props.values()),
    ]
    quoted = ", ".join(f'"{n}"' for n in names)
    c.execute(f"INSERT INTO experiments ({quoted}) VALUES ({', '.join('?' * len(names))})", values)
    experiment_id = int(c.lastrowid or 0)
    for planner in log.planners:
        _add_planner(c, experiment_id, planner)
    return experiment_id


def _add_planner(c: sqlite3.Cursor, experiment_id: int, p: PlannerLog) -> None:
    settings = "".join(f"{k} = {v}\n;" for k, v in p.common)
    row = c.execute(
        "SELECT id FROM plannerConfigs WHERE name = ? AND settings = ?", (p.name, settings)
    ).fetchone()
    if row is None:
        c.execute("INSERT INTO plannerConfigs VALUES (?, ?, ?)", (None, p.name, settings))
        planner_id = int(c.lastrowid or 0)
    else:
        planner_id = int(row[0])
    columns = []
    for prop in p.properties:
        name, sql_type = _split_property(prop)
        _add_column(c, "runs", name, sql_type)
        columns.append(name)
    quoted = ", ".join(f'"{n}"' for n in ["experimentid", "plannerid", *columns])
    insert = f"INSERT INTO runs ({quoted}) VALUES ({', '.join('?' * (len(columns) + 2))})"
    run_ids = []
    for run in p.runs:
        c.execute(insert, [experiment_id, planner_id, *map(_null, run)])
        run_ids.append(int(c.lastrowid or 0))
    if not p.progress_properties:
        return
    pcols = []
    for prop in p.progress_properties:
        name, sql_type = _split_property(prop)
        _add_column(c, "progress", name, sql_type)
        pcols.append(name)
    quoted = ", ".join(f'"{n}"' for n in ["runid", *pcols])
    marks = ", ".join("?" * (len(pcols) + 1))
    insert = f"INSERT OR IGNORE INTO progress ({quoted}) VALUES ({marks})"
    for run_id, points in zip(run_ids, p.progress, strict=False):
        c.executemany(insert, [[run_id, *map(_null, pt)] for pt in points])


def create_views(conn: sqlite3.Connection) -> None:
    """(Re)create the best-planner views (mean solved rate desc, mean total time asc;
    total time includes simplification time when runs record it)."""
    c = conn.cursor()
    has_simplify = "simplification_time" in _columns(c, "runs")
    total = "time + simplification_time AS total_time" if has_simplify else "time AS total_time"
    base = _MEAN_PER_CONFIG.format(total=total)
    per_exp = (
        "SELECT plannerid, experimentid, MIN(avg_solved) AS avg_solved, avg_total_time FROM "
        "(SELECT plannerid, plannerName, experimentid, AVG(solved) AS avg_solved, "
        f"AVG(total_time) AS avg_total_time FROM ({base}) GROUP BY plannerid, experimentid) "
        "GROUP BY plannerName, experimentid ORDER BY avg_solved DESC, avg_total_time ASC"
    )
    overall = (
        "SELECT plannerid, MIN(avg_solved) AS avg_solved, avg_total_time FROM "
        "(SELECT plannerid, plannerName, AVG(solved) AS avg_solved, "
        f"AVG(total_time) AS avg_total_time FROM ({base}) GROUP BY plannerid) "
        "GROUP BY plannerName ORDER BY avg_solved DESC, avg_total_time ASC"
    )
    views = (("bestPlannerConfigsPerExperiment", per_exp), ("bestPlannerConfigs", overall))
    for name, sql in views:
        c.execute(f"DROP VIEW IF EXISTS {name}")
        c.execute(f"CREATE VIEW {name} AS {sql}")


def build_database(
    db_path: str | os.PathLike[str],
    logs: Iterable[ExperimentLog | str | os.PathLike[str]],
    append: bool = False,
) -> Path:
    """Write the Planner Arena database of ``logs`` (parsed logs or log files) to
    ``db_path`` (replaced atomically unless ``append``) and return its path."""
    parsed = [x if isinstance(x, ExperimentLog) else read_log(x) for x in logs]
    dest = Path(db_path)
    if append and dest.exists():
        with sqlite3.connect(dest) as conn:
            _fill(conn, parsed)
        return dest
    with atomic_path(dest) as tmp:
        tmp.unlink()  # sqlite wants to create the file itself
        conn = sqlite3.connect(tmp)
        try:
            _fill(conn, parsed)
        finally:
            conn.close()
    return dest


def _fill(conn: sqlite3.Connection, logs: list[ExperimentLog]) -> None:
    conn.execute("PRAGMA foreign_keys = ON")
    conn.executescript(SCHEMA)
    for log in logs:
        add_log(conn, log)
    create_views(conn)
    conn.commit()


__all__ = ["SCHEMA", "add_log", "create_views", "build_database"]
