"""scripts.plan as a command: bad input is one line and exit 2 before any work, Ctrl-C is
one line and exit 130, SIGTERM 143, and neither leaves a temporary or partial output."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from scripts import cli
from scripts import plan as plan_cli
from tests.planner.scenes import box, box_in_closed_box, write_scene

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def closed_box(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A problem with no solution (a box inside a closed hollow box) and an hour of time
    limit: the planner runs until it is stopped."""
    folder = tmp_path_factory.mktemp("closed")
    scene = box_in_closed_box(folder)
    problem = folder / "problem.toml"
    problem.write_text(
        f'scene = "{scene}"\nmoving = "inner"\n[start]\nposition = [0.0, 0.0, 0.0]\n'
        "[goal]\nposition = [150.0, 0.0, 0.0]\n"
        "[bounds]\nlo = [-200.0, -200.0, -40.0]\nhi = [200.0, 200.0, 200.0]\n"
        "[planner]\ntime_limit_s = 3600.0\nresolution_mm = 1.0\n"
    )
    return problem


def _plan(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "scripts.plan", "--no-render", "--no-progress", *args],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
    )


def _plan_here(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str]:
    """``python -m scripts.plan ARGS`` in this process: (exit code, stderr)."""
    capsys.readouterr()
    try:
        code = cli.run(plan_cli.main, "plan", ["--no-render", "--no-progress", *args])
    except SystemExit as exc:  # argparse
        code = int(exc.code or 0)
    return code, capsys.readouterr().err


def _last_line(stderr: str) -> str:
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert "Traceback" not in stderr, stderr
    return lines[-1]


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--bogus"], "plan: error: unrecognized arguments: --bogus"),
        (["--seed"], "plan: error: argument --seed: expected one argument"),
        (["--seed", "-1"], "plan: error: --seed must be an integer >= 0 and < 2**63, got '-1'"),
        (["--seed", "1e32"], "--seed must be an integer >= 0 and < 2**63, got '1e32'"),
        (["--seed", str(2**70)], f"--seed must be an integer >= 0 and < 2**63, got '{2**70}'"),
        (["--set", "planner.resolution_mm=1e300"], "planner.resolution_mm must be a number"),
        (["--time-limit", "0"], "--time-limit must be a number > 0"),
    ],
)
def test_bad_options_are_one_line_exit_2(
    closed_box: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    args: list[str],
    expected: str,
) -> None:
    out = tmp_path / "out"
    code, err = _plan_here(capsys, "--problem", str(closed_box), "--out", str(out), *args)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert expected in err
    assert not out.exists()


@pytest.mark.parametrize("key", ["seed = -1", "seed = 1e32", f"seed = {2**70}"])
def test_a_bad_seed_in_the_problem_file_names_file_and_key(
    closed_box: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], key: str
) -> None:
    problem = tmp_path / "p.toml"
    problem.write_text(closed_box.read_text().replace("[planner]\n", f"[planner]\n{key}\n"))
    code, err = _plan_here(capsys, "--problem", str(problem), "--out", str(tmp_path / "out"))
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert f"{problem}: planner.seed must be an integer >= 0 and < 2**63" in err


def test_out_naming_a_file_is_refused_before_planning(closed_box: Path, tmp_path: Path) -> None:
    """The output folder is checked before the problem is even loaded: a one-line error
    naming --out, exit 2, the file untouched (with an hour of time limit the planner would
    otherwise run until killed)."""
    in_the_way = tmp_path / "out"
    in_the_way.write_text("keep me\n")
    r = _plan("--problem", str(closed_box), "--out", str(in_the_way / "sub"))
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip() == (
        f"plan: error: --out: {in_the_way / 'sub'}: {in_the_way} is a file, not a folder"
    )
    assert in_the_way.read_text() == "keep me\n"


def _start_and_signal(problem: Path, out: Path, sig: int) -> subprocess.CompletedProcess[str]:
    """Start a plan, wait until it plans, send ``sig``; the finished process."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "scripts.plan", "--no-render", "--problem", str(problem)]
        + ["--out", str(out)],
        cwd=REPO,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stderr is not None
    seen = []
    for line in proc.stderr:  # the line printed just before planning starts
        seen.append(line)
        if line.startswith("plan: inner in "):
            break
    time.sleep(0.5)
    assert proc.poll() is None, "".join(seen)
    os.kill(proc.pid, sig)
    rest = proc.stderr.read()
    code = proc.wait(timeout=60)
    return subprocess.CompletedProcess(proc.args, code, "", "".join(seen) + rest)


@pytest.mark.parametrize(
    ("sig", "code", "word"),
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")],
)
def test_a_signal_mid_plan_is_one_line_and_leaves_nothing(
    closed_box: Path, tmp_path: Path, sig: int, code: int, word: str
) -> None:
    """Stopped while planning: one line (after the progress bar), the conventional exit
    code, no temporary file, and the previous run's outputs untouched."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "path.csv").write_text("earlier run\n")
    r = _start_and_signal(closed_box, out, sig)
    assert r.returncode == code, r.stderr
    assert _last_line(r.stderr) == f"plan: {word}"
    assert sorted(p.name for p in out.iterdir()) == ["path.csv"]
    assert (out / "path.csv").read_text() == "earlier run\n"


@pytest.fixture(scope="module")
def open_field(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A problem solved at once: a cube moved 200 mm past a block far off its line."""
    folder = tmp_path_factory.mktemp("field")
    block = box((20.0, 20.0, 20.0))
    block.apply_translation((0.0, 150.0, 0.0))
    scene = write_scene(
        folder, {"cube": (box((10.0, 10.0, 10.0)), np.eye(4)), "block": (block, np.eye(4))}
    )
    problem = folder / "problem.toml"
    problem.write_text(
        f'scene = "{scene}"\nmoving = "cube"\n[world]\nworkbench = false\n'
        "[start]\nposition = [-100.0, 0.0, 0.0]\n[goal]\nposition = [100.0, 0.0, 0.0]\n"
        "[bounds]\nlo = [-200.0, -200.0, -200.0]\nhi = [200.0, 200.0, 200.0]\n"
        "[trajectory]\nmax_velocity_mm_s = 1e9\n"
    )
    return problem


@pytest.mark.parametrize("from_file", [True, False])
def test_too_many_trajectory_samples_is_one_line_exit_2_and_nothing_written(
    open_field: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], from_file: bool
) -> None:
    """The sample limit is met after the path is found: the command (``entry``, as
    ``python -m`` and the fuzz harness's server call it) returns 2 with one error line,
    which names the problem file when the limit came from it, the option alone after
    --set."""
    problem = open_field
    extra = []
    if not from_file:
        problem = tmp_path / "p.toml"
        problem.write_text(open_field.read_text().replace("max_velocity_mm_s = 1e9\n", ""))
        extra = ["--set", "trajectory.max_velocity_mm_s=1e9"]
    out = tmp_path / "out"
    capsys.readouterr()
    code = plan_cli.entry(
        ["--no-render", "--no-progress", "--problem", str(problem), "--out", str(out), *extra]
    )
    err = capsys.readouterr().err
    assert code == 2, err
    line = _last_line(err)
    prefix = f"plan: error: {problem}: trajectory: " if from_file else "plan: error: trajectory: "
    assert line.startswith(prefix) and "more than trajectory.max_samples = 100,000" in line, line
    assert not (out / "trajectory.csv").exists() and not (out / "plan.json").exists()
