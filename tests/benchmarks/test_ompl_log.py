"""OMPL's benchmark log format: round trips (ours and OMPL's own output) and errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks.ompl_log import (
    STATUS_NAMES,
    ExperimentLog,
    PlannerLog,
    format_log,
    parse_log,
    read_log,
    write_log,
)
from geometry.errors import InputError
from tests.omplapp_data import suite_file


def sample_log() -> ExperimentLog:
    """A two-planner log with experiment properties and progress data."""
    return ExperimentLog(
        name="tiny",
        properties=[("clearance REAL", "0.5")],
        host="box",
        start_time="2026-01-02 03:04:05",
        setup="line one\nline two",
        cpu_info="cpu",
        seed="7",
        time_limit="20",
        memory_limit="1000",
        run_count="2",
        total_time="3.5",
        planners=[
            PlannerLog(
                name="geometric_RRT",
                common=[("range", "0")],
                properties=["solved BOOLEAN", "status ENUM", "time REAL"],
                runs=[["1", "6", "0.25"], ["0", "4", ""]],
                progress_properties=["time REAL", "best cost REAL"],
                progress=[[["0.1", "5"], ["0.2", "4"]], [["0.1", "inf"]]],
            ),
            PlannerLog(
                name="geometric_PRM",
                properties=["solved BOOLEAN", "time REAL"],
                runs=[["1", "1.5"]],
            ),
        ],
    )


def test_our_log_reads_back_identically(tmp_path: Path) -> None:
    log = sample_log()
    write_log(tmp_path / "a.log", log)
    back = read_log(tmp_path / "a.log")
    assert back == log
    assert format_log(back) == (tmp_path / "a.log").read_text()
    assert back.planners[0].column("time") == ["0.25", ""]
    assert back.enums == [["status", *STATUS_NAMES]]


def test_layout_matches_saveResultsToStream() -> None:
    text = format_log(sample_log())
    lines = text.splitlines()
    assert lines[:4] == ["OMPL version 1.5.2", "Experiment tiny", "1 experiment properties",
                         "clearance REAL = 0.5"]  # fmt: skip
    assert "20 seconds per run" in lines and "2 runs per planner" in lines
    assert "1 enum type" in lines and "2 planners" in lines
    assert "1; 6; 0.25; " in lines and "0; 4; ; " in lines
    assert "0.1,5,;0.2,4,;" in lines
    assert lines[-1] == "."


def test_ompls_own_log_round_trips(runner: Path, tmp_path: Path) -> None:
    """ompl::tools::Benchmark's file (through the runner) parses and writes back unchanged."""
    from benchmarks.cpp_runner import write_benchmark_log

    cfg = suite_file("Easy.cfg")
    log_file = write_benchmark_log(cfg, "RRTConnect", 3, tmp_path / "easy.log", runs=2,
                                   time_limit=5.0, binary=runner)  # fmt: skip
    text = log_file.read_text()
    log = parse_log(text, str(log_file))
    assert format_log(log) == text
    assert log.name == "Easy" and log.seed == "3" and log.memory_limit == "1000"
    (planner,) = log.planners
    assert planner.name == "geometric_RRTConnect" and len(planner.runs) == 2
    assert "time REAL" in planner.properties and "graph states INTEGER" in planner.properties
    assert planner.column("solved") == ["1", "1"]


@pytest.mark.parametrize(
    ("edit", "line", "needle"),
    [
        (("OMPL version 1.5.2", "OMPL 1.5.2"), 1, "expected '<library> version <v>'"),
        (("2 planners", "two planners"), 21, "expected '<n> planners'"),
        (("1; 6; 0.25; ", "1; 6; "), 30, "expected 3 values each followed by '; '"),
        (("20 seconds per run", "20 minutes per run"), 15, "seconds per run"),
    ],
)
def test_bad_logs_name_the_line(edit: tuple[str, str], line: int, needle: str) -> None:
    text = format_log(sample_log()).replace(*edit)
    with pytest.raises(InputError) as err:
        parse_log(text, "x.log")
    assert str(err.value).startswith(f"x.log:{line}: ") and needle in str(err.value)


def test_truncated_log_says_what_was_expected() -> None:
    text = format_log(sample_log())
    with pytest.raises(InputError, match="unexpected end of file"):
        parse_log(text[: len(text) // 2], "x.log")
