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


def _suite(out: Path, scheduler: list[str], planners: str = "") -> dict[str, Any]:
    args = ["--suite", str(SUITE), "--problems", "Easy", "--seeds", "1,2", "--max-time", "5"]
    args += ["--planners", planners or _planners(), "--out", str(out), *scheduler]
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


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_for_port(port: int, timeout_s: float) -> None:
    """Until something listens on 127.0.0.1:port (the scheduler is up), at most timeout_s."""
    import socket
    import time

    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    pytest.fail(f"dask scheduler did not listen on port {port} within {timeout_s:g} s")


def test_a_cluster_started_by_hand(
    serial_and_dask: tuple[dict, dict, Path], tmp_path: Path
) -> None:
    """`dask scheduler` and `dask worker` as the README starts them (on loopback), then the
    suite with its address: the same results as the serial run."""
    import subprocess
    import sys

    dask_cli = Path(sys.executable).with_name("dask")
    if not dask_cli.exists():
        pytest.skip(f"no dask command beside {sys.executable}")
    address = f"tcp://127.0.0.1:{_free_port()}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    scheduler = subprocess.Popen(
        [str(dask_cli), "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
         "--no-dashboard"], **quiet)  # fmt: skip
    worker = subprocess.Popen(
        [str(dask_cli), "worker", address, "--nworkers", "1", "--nthreads", "1",
         "--host", "127.0.0.1", "--no-dashboard"], **quiet)  # fmt: skip
    try:
        _wait_for_port(int(address.rsplit(":", 1)[1]), timeout_s=60.0)
        got = _suite(tmp_path, ["--scheduler", address], planners="ours")  # 2 runs: short
    finally:
        for proc in (worker, scheduler):
            proc.terminate()
            proc.wait(timeout=30)
    assert got["ran"].startswith("1 Dask workers, 1 threads, scheduler " + address)
    ours = [r for r in serial_and_dask[0]["runs"] if r["planner"] == "ours"]
    assert [_reproducible(r) for r in got["runs"]] == [_reproducible(r) for r in ours]


def test_an_unreachable_scheduler_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    suite_file("Easy.cfg")
    address = f"tcp://127.0.0.1:{_free_port()}"  # nothing listens there
    args = ["--suite", str(SUITE), "--problems", "Easy", "--seeds", "1", "--planners", "ours"]
    assert main([*args, "--scheduler", address, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith(f"error: SCHEDULER: cannot reach {address}")
