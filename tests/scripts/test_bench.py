"""The benchmark harness (``scripts.bench``): a smoke run on a small problem, plus its parts.

The smoke run uses a peg in an open box (a few hundred triangles) instead of the SM-465 so
that one seed per planner takes seconds; the harness is the same one ``make bench`` runs.
"""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import trimesh

from scripts import bench
from scripts.bench_common import RUN_FIELDS, body_to_ref_frame, path_lengths, ref_frame_to_body

REPO = Path(__file__).resolve().parents[2]
HAVE_OMPL = importlib.util.find_spec("ompl") is not None
NO_OMPL = "ompl is not installed (the optional 'bench' extra): OMPL rows skipped"
HAVE_PARALLEL = importlib.util.find_spec("planner.parallel") is not None


def _write_peg_problem(root: Path) -> Path:
    """A peg standing in an open box; the goal: standing beside the box on the bench."""
    from geometry.collision.meshes import to_manifold

    outer = trimesh.creation.box(extents=(100, 100, 60))
    outer.apply_translation((0, 0, 30))
    inner = trimesh.creation.box(extents=(80, 80, 60))
    inner.apply_translation((0, 0, 40))

    diff = (
        to_manifold(outer.vertices, outer.faces) - to_manifold(inner.vertices, inner.faces)
    ).to_mesh()
    box = trimesh.Trimesh(np.asarray(diff.vert_properties)[:, :3], np.asarray(diff.tri_verts))
    peg = trimesh.creation.box(extents=(20, 20, 40))
    peg.apply_translation((0, 0, 20))
    meshes = root / "meshes"
    meshes.mkdir(parents=True)
    box.export(meshes / "box.stl")
    peg.export(meshes / "peg.stl")
    place = np.eye(4)
    place[:3, 3] = (0, 0, 12)
    scene = {
        "format": "scene/1",
        "bodies": [
            {"name": "peg", "mesh": "meshes/peg.stl", "placement": place.tolist()},
            {"name": "box", "mesh": "meshes/box.stl", "placement": np.eye(4).tolist()},
        ],
    }
    (root / "scene.json").write_text(json.dumps(scene), encoding="utf-8")
    problem = root / "peg.toml"
    problem.write_text(
        textwrap.dedent("""\
        scene = "scene.json"
        moving = "peg"

        [goal]
        pose = [0.0, 120.0, 0.5, 1.0, 0.0, 0.0, 0.0]

        [bounds]
        lo = [-150.0, -150.0, 0.0]
        hi = [150.0, 200.0, 200.0]

        [planner]
        step_size_mm = 40.0
        resolution_mm = 2.0
        """),
        encoding="utf-8",
    )
    return problem


@pytest.fixture(scope="module")
def smoke(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, str]:
    """One seed per planner on the peg problem, 20 s limit; returns (out, results, stdout)."""
    root = tmp_path_factory.mktemp("bench_smoke")
    problem = _write_peg_problem(root / "problem")
    planners = ["ours", "ours-parallel"] + (list(bench.THEIRS) if HAVE_OMPL else [])
    out = root / "out"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "scripts.bench",
            "--n",
            "1",
            "--time-limit",
            "20",
            "--out",
            str(out),
            "--problem",
            str(problem),
            "--planners",
            ",".join(planners),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    return out, results, proc.stdout


def test_smoke_results_have_every_field(smoke: tuple[Path, dict, str]) -> None:
    out, results, _ = smoke
    assert set(results) >= {"machine", "date", "config", "runs"}
    planners = {r["planner"] for r in results["runs"]}
    assert {"ours", "ours-parallel"} <= planners
    for run in results["runs"]:
        missing = [f for f in RUN_FIELDS if f not in run]
        assert not missing, (run["planner"], missing)
        assert run["seed"] == 1


def test_smoke_ours_solves_and_certifies(smoke: tuple[Path, dict, str]) -> None:
    _, results, _ = smoke
    for run in results["runs"]:
        if run["planner"] == "ours-parallel" and not HAVE_PARALLEL:
            continue
        if run["planner"].startswith("ours"):
            assert run["error"] is None, run["error"]
            assert run["solved"] and run["certified"] and run["shortened_certified"]
            assert run["time_to_certified_s"] >= run["time_to_path_s"] > 0
            assert run["length_mm"] >= run["shortened_length_mm"] > 0


@pytest.mark.skipif(not HAVE_OMPL, reason=NO_OMPL)
def test_smoke_ompl_rows(smoke: tuple[Path, dict, str]) -> None:
    _, results, _ = smoke
    rows = [r for r in results["runs"] if r["planner"].startswith("ompl-")]
    assert {r["planner"] for r in rows} == set(bench.THEIRS)
    for run in rows:
        assert run["error"] is None, run["error"]
        assert run["solved"]
        assert run["checks"] > 0 and run["vertices"] >= 2
        assert run["ompl_so3_weight"] == pytest.approx(2 * results["config"]["problem"]["radius"])
        assert run["ompl_resolution_mm"] == pytest.approx(0.005 * run["ompl_max_extent"])
        assert isinstance(run["certified"], bool)
        if run["certified"]:
            assert run["time_to_certified_s"] > run["time_to_path_s"]
        else:
            assert run["time_to_certified_s"] is None and run["grazing"]


def test_smoke_outputs(smoke: tuple[Path, dict, str]) -> None:
    out, results, stdout = smoke
    summary = (out / "summary.md").read_text(encoding="utf-8")
    assert "| metric |" in summary and "## Targets" in summary
    assert (out / "times.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "[  1/" in stdout  # progress lines
    for run in results["runs"]:
        for rel in run["path_files"].values():
            assert (out / rel).read_text().startswith("x,y,z,qw,qx,qy,qz")
    side = json.loads((out / "paths" / "plan.json").read_text(encoding="utf-8"))
    assert (
        side["interpolation"]["reference_point"] == results["config"]["problem"]["reference_point"]
    )


def test_smoke_paths_pass_verify(smoke: tuple[Path, dict, str]) -> None:
    """Our benchmarked paths re-check on their own with scripts.verify (exit 0)."""
    out, results, _ = smoke
    run = next(r for r in results["runs"] if r["planner"] == "ours")
    scene = results["config"]["problem"]["scene"]
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "scripts.verify",
            str(out / run["path_files"]["shortened"]),
            "--scene",
            scene,
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_run_order_alternates() -> None:
    order = bench.run_order(list(bench.PLANNERS), 2, 5)
    assert [p for p, s in order if s == 5] == [
        "ours",
        "ompl-rrtconnect",
        "ours-parallel",
        "ompl-rrt",
    ]
    assert [p for p, s in order if s == 6] == [
        "ompl-rrt",
        "ours-parallel",
        "ompl-rrtconnect",
        "ours",
    ]


@pytest.mark.parametrize(
    "argv", [["--n", "0"], ["--time-limit", "-1"], ["--planners", "foo"], ["--seed-base", "0"]]
)
def test_bad_options_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert bench.main(argv) == 2
    assert "error:" in capsys.readouterr().err


def test_reference_frame_round_trip_and_lengths() -> None:
    rng = np.random.default_rng(0)
    ref = np.array([1.0, -2.0, 165.0])
    q = rng.normal(size=(5, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    poses = np.hstack([rng.uniform(-100, 100, (5, 3)), q])
    back = ref_frame_to_body(body_to_ref_frame(poses, ref), ref)
    assert np.allclose(back, poses, atol=1e-9)
    trans, rot = path_lengths(np.array([[0, 0, 0, 1, 0, 0, 0], [3, 4, 0, 1, 0, 0, 0.0]]), ref)
    assert trans == pytest.approx(5.0) and rot == pytest.approx(0.0)


@pytest.mark.skipif(not HAVE_OMPL, reason=NO_OMPL)
def test_ompl_interpolation_is_ours_in_the_reference_frame() -> None:
    """OMPL's SE(3) interpolation of reference-frame states equals our interpolation."""
    code = textwrap.dedent("""
        import os, numpy as np
        from ompl import base as ob
        from geometry.pose import interpolate
        from scripts.bench_common import body_to_ref_frame, ref_frame_to_body
        rng = np.random.default_rng(1)
        ref = np.array([0.5, -3.0, 165.0])
        space = ob.SE3StateSpace()
        b = ob.RealVectorBounds(3); b.setLow(-1e4); b.setHigh(1e4); space.setBounds(b)
        space.setSubspaceWeight(1, 2 * 166.0)
        def st(p):
            s = space.allocState(); c = body_to_ref_frame(p, ref)
            s.setXYZ(*map(float, c[:3])); r = s.rotation()
            r.w, r.x, r.y, r.z = map(float, c[3:])
            return s
        err = 0.0; derr = 0.0
        for _ in range(50):
            q = rng.normal(size=(2, 4)); q /= np.linalg.norm(q, axis=1, keepdims=True)
            a, b2 = (np.concatenate([rng.uniform(-200, 200, 3), qq]) for qq in q)
            sa, sb, out = st(a), st(b2), space.allocState()
            for t in (0.1, 0.37, 0.5, 0.9):
                space.interpolate(sa, sb, t, out)
                r = out.rotation()
                got = ref_frame_to_body([out.getX(), out.getY(), out.getZ(),
                                         r.w, r.x, r.y, r.z], ref)
                want = interpolate(a, b2, t, ref)
                if np.dot(got[3:], want[3:]) < 0: got[3:] *= -1
                err = max(err, float(np.abs(got - want).max()))
            ca, cb = body_to_ref_frame(a, ref), body_to_ref_frame(b2, ref)
            ang = 2 * np.arccos(min(1.0, abs(float(np.dot(a[3:], b2[3:])))))
            mine = np.linalg.norm(ca[:3] - cb[:3]) + 166.0 * ang
            derr = max(derr, abs(space.distance(sa, sb) - mine))
        print(err, derr, flush=True)
        os._exit(0)
    """)
    proc = subprocess.run(
        [sys.executable, "-c", code],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    err, derr = map(float, proc.stdout.split())
    assert err < 1e-9  # same poses along every motion
    assert derr < 1e-6  # OMPL's distance with weight 2r is our displacement bound


def test_summary_counts_unsolved_as_slow() -> None:
    def run(p: str, seed: int, t: float | None, length: float = 800.0) -> dict:
        r = {f: None for f in RUN_FIELDS}
        r.update(
            planner=p,
            seed=seed,
            solved=t is not None,
            certified=t is not None,
            shortened_certified=t is not None,
            time_to_path_s=t,
            time_to_certified_s=t,
            shortened_length_mm=length if t else None,
            grazing=[],
            shortened_grazing=[],
        )
        return r

    runs = [
        run("ours", 1, 0.2),
        run("ours", 2, 0.3),
        run("ours", 3, None),
        run("ompl-rrt", 1, 1.0),
        run("ompl-rrt", 2, 2.0, 900.0),
        run("ompl-rrt", 3, 3.0),
    ]
    cfg = {"n": 3, "time_limit_s": 5.0, "seed_base": 1, "problem_file": "x", "moving": "m"}
    text, data = bench.summarize(runs, cfg, {"cpu": "c", "cores": 2}, "today")
    assert "0.30 (0.20–> 5)" in text  # the unsolved run counts as beyond the limit
    targets = {t["target"]: t for t in data["targets"]}
    t_time = next(v for k, v in targets.items() if k.startswith("median time"))
    assert t_time["met"] is True  # 0.3 <= 0.5 * 2.0
    solved = next(v for k, v in targets.items() if "solved within" in k)
    assert solved["met"] is False and solved["result"] == "2/3"
    length = next(v for k, v in targets.items() if k.startswith("shortened length"))
    assert length["met"] is True
    # 0.3 / 2.0 = 0.15, with its bootstrap interval in the target's text
    assert "ratio 0.15×" in t_time["result"] and "bootstrap interval" in t_time["result"]


def test_ratio_interval_brackets_the_ratio_and_narrows_with_more_runs() -> None:
    rng = np.random.default_rng(7)
    ours_small, theirs_small = rng.lognormal(-2.0, 0.3, 10), rng.lognormal(-1.0, 0.3, 10)
    ours_big, theirs_big = rng.lognormal(-2.0, 0.3, 400), rng.lognormal(-1.0, 0.3, 400)
    lo, hi = bench.ratio_interval(list(ours_small), list(theirs_small))
    point = np.median(ours_small) / np.median(theirs_small)
    assert lo < point < hi
    assert (lo, hi) == bench.ratio_interval(list(ours_small), list(theirs_small))  # seeded
    blo, bhi = bench.ratio_interval(list(ours_big), list(theirs_big))
    assert bhi - blo < 0.5 * (hi - lo)
    assert blo < np.exp(-1.0) < bhi  # the true ratio of medians, e^-2 / e^-1
    # unsolved runs (+inf) count as slow: a sample mostly unsolved has an infinite bound
    _, inf_hi = bench.ratio_interval([0.1, math.inf, math.inf], [1.0, 1.0, 1.0])
    assert math.isinf(inf_hi)
    with pytest.raises(ValueError):
        bench.ratio_interval([], [1.0])
