"""A tiny suite (Easy, 2 seeds, short limits, ours and one or two cheap peers) run serially
and on a 2-worker Dask LocalCluster gives the same results; a second call resumes from the
journal; the Python and C++ peers, seeded alike, find the same path."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from benchmarks.suite.cli import main
from benchmarks.suite.record import REPRODUCIBLE
from tests.omplapp_data import SUITE, suite_file


def _planners() -> str:
    """ours and the Python peer, and the C++ peer where the runner builds."""
    from benchmarks.ompl_build import RunnerUnavailable, build_runner

    try:
        build_runner()
    except RunnerUnavailable:
        return "ours,py:RRTConnect"
    return "ours,py:RRTConnect,cpp:RRTConnect"


def _suite(out: Path, scheduler: list[str]) -> dict[str, Any]:
    args = ["--suite", str(SUITE), "--problems", "Easy", "--seeds", "1,2", "--max-time", "5"]
    args += ["--planners", _planners(), "--out", str(out), *scheduler]
    assert main(args) == 0
    return json.loads((out / "results.json").read_text())


@pytest.fixture(scope="module")
def serial_and_dask(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict, Path]:
    suite_file("Easy.cfg")
    serial_out = tmp_path_factory.mktemp("serial")
    serial = _suite(serial_out, ["--scheduler", "serial"])
    dask = _suite(tmp_path_factory.mktemp("dask"), ["--workers", "2"])
    return serial, dask, serial_out


def _reproducible(run: dict[str, Any]) -> dict[str, Any]:
    return {k: run.get(k) for k in REPRODUCIBLE}


def test_dask_and_serial_runs_agree(serial_and_dask: tuple[dict, dict, Path]) -> None:
    serial, dask, _ = serial_and_dask
    assert serial["ran"].startswith("serially")
    assert dask["ran"].startswith("2 Dask workers, 2 threads")
    assert [_reproducible(r) for r in dask["runs"]] == [_reproducible(r) for r in serial["runs"]]
    assert len(serial["runs"]) == 2 * len(serial["planners"].split(", "))
    for run in serial["runs"]:
        assert run["solved"] and run["path"] and run["time_s"] < 5
        assert run["certified"] is not None  # every path went through our certificate
        if run["planner"] == "ours":
            assert run["certified"] is True


def test_a_second_call_resumes(
    serial_and_dask: tuple[dict, dict, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    serial, _, out = serial_and_dask
    again = _suite(out, ["--scheduler", "serial"])
    assert "(" + str(len(serial["runs"])) + " already done), 0 to go" in capsys.readouterr().err
    assert again["runs"] == serial["runs"]


def test_python_and_cpp_peers_find_the_same_path(serial_and_dask: tuple[dict, dict, Path]) -> None:
    runs = {(r["planner"], r["seed"]): r for r in serial_and_dask[0]["runs"]}
    if ("cpp:RRTConnect", 1) not in runs:
        pytest.skip("the C++ runner cannot be built here")
    for seed in (1, 2):
        py, cpp = runs[("py:RRTConnect", seed)], runs[("cpp:RRTConnect", seed)]
        # same OMPL set-up, same seed: only the checker's language differs
        assert py["checks"] == cpp["checks"] and py["length"] == pytest.approx(cpp["length"])
        np.testing.assert_allclose(py["path"], cpp["path"], rtol=0, atol=1e-9)
