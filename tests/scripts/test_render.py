"""scripts.render: success, and bad input -> exit 2, the file named, nothing written."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.render.conftest import _copy
from tests.render.synthetic import write_synthetic

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def pristine(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("cli_synthetic")
    write_synthetic(root, n_traj=20)
    return root


@pytest.fixture
def out(pristine: Path, tmp_path: Path) -> Path:
    return _copy(pristine, tmp_path)


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, MPLCONFIGDIR=str(REPO / ".cache" / "matplotlib"))
    return subprocess.run(
        [sys.executable, "-m", "scripts.render", *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def _main(capsys: pytest.CaptureFixture[str], *args: str) -> subprocess.CompletedProcess[str]:
    """Run scripts.render in-process (fast), as its command runs it (``entry``: cli.run's
    exits); same shape of result as ``_run``."""
    from scripts.render import entry

    try:
        code = entry(list(args))
    except SystemExit as exc:  # argparse errors
        code = int(exc.code or 0)
    cap = capsys.readouterr()
    return subprocess.CompletedProcess(list(args), code, cap.out, cap.err)


def _outputs(out: Path) -> list[Path]:
    made = [
        p
        for p in out.rglob("*")
        if p.is_file() and p.name not in ("plan.json", "path.csv", "trajectory.csv", "tree.npz")
    ]
    return sorted(made)


def test_cli_renders(out: Path) -> None:
    r = _run("--out", str(out), "--duration", "0.5", "--fps", "8", "--quiet")
    assert r.returncode == 0, r.stderr
    assert (out / "animation.mp4").is_file() and (out / "report.md").is_file()
    assert len(list((out / "figures").glob("*.png"))) == 5
    assert len(list((out / "figures").glob("*.pdf"))) == 5
    assert not list(out.rglob("*.tmp"))


def _assert_rejected(out: Path, r: subprocess.CompletedProcess[str], name: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert name in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert _outputs(out) == [], "partial outputs left behind"


def test_missing_plan_exit_2(out: Path) -> None:
    (out / "plan.json").unlink()
    _assert_rejected(out, _run("--out", str(out), "--quiet"), "plan.json")


def test_empty_tree_exit_2(out: Path, capsys: pytest.CaptureFixture[str]) -> None:
    z = dict(np.load(out / "tree.npz"))
    z["goal_tree_poses"] = np.zeros((0, 7))
    z["goal_tree_parents"] = np.zeros((0,), dtype=np.int64)
    np.savez(out / "tree.npz", **z)
    _assert_rejected(out, _main(capsys, "--out", str(out), "--quiet"), "tree.npz")


def test_trajectory_for_another_scene_exit_2(out: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    rows[:, 3] += 500.0  # z of every pose: a different start
    np.savetxt(
        out / "trajectory.csv", rows, delimiter=",", comments="", header="t,x,y,z,qw,qx,qy,qz"
    )
    _assert_rejected(out, _main(capsys, "--out", str(out), "--quiet"), "trajectory.csv")


def test_scene_missing_mesh_exit_2(out: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan = json.loads((out / "plan.json").read_text())
    mesh = Path(plan["scene"]).parent / "meshes" / "case.stl"
    mesh.unlink()
    _assert_rejected(out, _main(capsys, "--out", str(out), "--quiet"), "case.stl")


def test_bad_option_exit_2(out: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _assert_rejected(out, _main(capsys, "--out", str(out), "--fps", "0", "--quiet"), "--fps")
    _assert_rejected(
        out, _main(capsys, "--out", str(out), "--duration", "-1", "--quiet"), "--duration"
    )


def test_failure_mid_animation_leaves_no_video(out: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from render import animation
    from render.offscreen import OffscreenUnavailable, ensure_offscreen
    from render.pipeline import render_all

    try:
        ensure_offscreen()
    except OffscreenUnavailable as exc:  # pragma: no cover - machine dependent
        pytest.skip(str(exc))

    def boom(*args: object, **kwargs: object) -> None:
        raise RuntimeError("disk full")

    from render import figures

    for name in ("path_figure", "tree_figure_3d", "tree_figure_2d", "keyposes_figure"):
        monkeypatch.setattr(figures, name, lambda *a, **k: [])  # only the video matters here
    monkeypatch.setattr(animation, "save_gif", boom)
    with pytest.raises(RuntimeError):
        render_all(out, duration_s=0.3, fps=10, progress=False)
    assert not (out / "animation.gif").exists()
    assert not (out / "report.md").exists()
    assert not list(out.rglob("*.tmp")) and not list(out.rglob(".*.tmp"))


@pytest.mark.parametrize("keep", [0.0, 0.3, 0.97])
def test_truncated_tree_exit_2(out: Path, capsys: pytest.CaptureFixture[str], keep: float) -> None:
    data = (out / "tree.npz").read_bytes()
    (out / "tree.npz").write_bytes(data[: int(len(data) * keep)])
    r = _main(capsys, "--out", str(out), "--quiet")
    _assert_rejected(out, r, "tree.npz")
    assert r.stderr.strip().startswith(f"render: error: {out / 'tree.npz'}")


def test_figures_folder_in_the_way_exit_2(out: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (out / "figures").write_text("not a folder\n")
    r = _main(capsys, "--out", str(out), "--quiet")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert f"--out: {out / 'figures'} is a file, not a folder" in r.stderr
    assert (out / "figures").read_text() == "not a folder\n"


def test_usage_errors_are_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    for args, message in (
        ([], "the following arguments are required: --out"),
        (["--out", "x", "--fps", "many"], "argument --fps: invalid int value: 'many'"),
    ):
        r = _main(capsys, *args)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert r.stderr.startswith(f"render: error: {message}")
