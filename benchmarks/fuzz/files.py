"""The input kinds besides ``.scad``: problem TOML (``scripts.plan``), scene.json, path
CSV, trajectory CSV and plan.json (``scripts.verify``), and plan folders given to
``scripts.render`` (plan.json and tree.npz). Every text is mutated by the one mutator
(``benchmarks.fuzz.mutator``); tree.npz by its bytes or one of its arrays.

The corpus is ``benchmarks/fuzz/corpus/`` (the seed-1 SM-465 plan: path.csv,
trajectory.csv, of which the trajectory kind takes the first 24 samples, plan.json,
tree.npz) and ``problems/*.toml``, against the
meshes of ``FUZZ_BUILD`` (default ``build/``: ``make meshes``); scene paths in the corpus
are rewritten to that folder before a case is mutated. A command's results are exit 0
and, for verify, exit 1 (not certified) and, for plan, exit 3 (no path in the time
limit); an error must be one line naming a file of the case (``located``).
"""

from __future__ import annotations

import io
import os
import random
import shutil
from pathlib import Path

import numpy as np

from benchmarks.fuzz.kinds import Case, InputKind
from benchmarks.fuzz.mutator import Syntax, mutate, mutate_bytes

REPO = Path(__file__).resolve().parents[2]
CORPUS = Path(__file__).resolve().parent / "corpus"
CSV = Syntax(",\n-.e")
JSON = Syntax('{}[],:"', ("[", "]"))
TOML = Syntax('[]=",.\n{}', ("[", "]"))
#: the trajectory kind mutates the header and the first samples of the corpus trajectory
TRAJECTORY_ROWS = 25


def build_dir() -> Path:
    """The folder of the scene.json and meshes the cases run against."""
    return Path(os.environ.get("FUZZ_BUILD", REPO / "build")).resolve()


def located(work: Path) -> object:
    """A predicate: an error line names a file of the case folder ``work`` or of the build."""
    names = (str(work), str(build_dir()), "--")

    def check(line: str) -> bool:
        return any(n in line for n in names)

    return check


def _plan_json_text() -> str:
    """The corpus plan.json with its scene paths pointing at ``build_dir()``."""
    scene = str(build_dir() / "scene.json")
    return (
        (CORPUS / "plan.json")
        .read_text(encoding="utf-8")
        .replace('"build/scene.json"', f'"{scene}"')
    )


def _verify_case(work: Path, target: Path, data: bytes, what: str, args: list[str]) -> Case:
    target.write_bytes(data)
    return Case(args, target, f"{target.name}: {what}", lambda: None, located(work))


def path_case(rng: random.Random, work: Path) -> Case:
    """A mutated path.csv beside the corpus plan.json, checked by verify."""
    (work / "plan.json").write_text(_plan_json_text(), encoding="utf-8")
    data, done = mutate(rng, (CORPUS / "path.csv").read_text(encoding="utf-8"), CSV)
    p = work / "path.csv"
    return _verify_case(work, p, data, "; ".join(done), [str(p)])


def trajectory_case(rng: random.Random, work: Path) -> Case:
    """A mutated trajectory.csv beside the corpus plan.json, checked by verify."""
    (work / "plan.json").write_text(_plan_json_text(), encoding="utf-8")
    head = (CORPUS / "trajectory.csv").read_text(encoding="utf-8").splitlines()[:TRAJECTORY_ROWS]
    data, done = mutate(rng, "\n".join(head) + "\n", CSV)
    p = work / "trajectory.csv"
    return _verify_case(work, p, data, "; ".join(done), [str(p)])


def plan_case(rng: random.Random, work: Path) -> Case:
    """A mutated plan.json beside the corpus path.csv, checked by verify."""
    shutil.copyfile(CORPUS / "path.csv", work / "path.csv")
    data, done = mutate(rng, _plan_json_text(), JSON)
    return _verify_case(work, work / "plan.json", data, "; ".join(done), [str(work / "path.csv")])


def scene_case(rng: random.Random, work: Path) -> Case:
    """A copy of the build with its scene.json mutated (or, one case in ten, an STL's
    bytes), the corpus path checked against it (no plan.json: the SM-465 defaults)."""
    build = work / "build"
    shutil.copytree(build_dir(), build, ignore=shutil.ignore_patterns("*.colors.npy"))
    shutil.copyfile(CORPUS / "path.csv", work / "path.csv")
    scene = build / "scene.json"
    args = [str(work / "path.csv"), "--scene", str(scene)]
    if rng.random() < 0.1:
        stl = rng.choice(sorted((build / "meshes").glob("*.stl")))
        data, what = mutate_bytes(rng, stl.read_bytes())
        return _verify_case(work, stl, data, what, args)
    data, done = mutate(rng, scene.read_text(encoding="utf-8"), JSON)
    return _verify_case(work, scene, data, "; ".join(done), args)


def problems() -> list[Path]:
    """The corpus problems: ``problems/*.toml`` and the small ``corpus/box`` problem (a
    cube beside a wall, mesh files); ``FUZZ_PROBLEMS=box`` keeps only the small one."""
    small = [CORPUS / "box" / "problem.toml"]
    if os.environ.get("FUZZ_PROBLEMS") == "box":
        return small
    return sorted((REPO / "problems").glob("*.toml")) + small


def problem_case(rng: random.Random, work: Path) -> Case:
    """A mutated problem TOML (its scene pointed at ``build_dir()``, or its mesh files
    copied beside it), planned with a 2 s time limit and no figures; a result must have
    written a readable plan folder."""
    source = rng.choice(problems())
    for mesh in source.parent.glob("*.stl"):
        shutil.copyfile(mesh, work / mesh.name)
    scene = build_dir() / "scene.json"
    text = source.read_text(encoding="utf-8").replace('"../build/scene.json"', f'"{scene}"')
    data, done = mutate(rng, text, TOML)
    problem = work / source.name
    problem.write_bytes(data)
    out = work / "out"
    args = ["--problem", str(problem), "--out", str(out), "--time-limit", "2"]
    args += ["--no-render", "--no-progress"]
    what = f"{source.parent.name}/{source.name}: {'; '.join(done)}"
    return Case(args, problem, what, lambda: _plan_written(out), located(work))


def _plan_written(out: Path) -> str | None:
    """None when ``out`` holds a plan.json (and a path.csv that reads, if any)."""
    from geometry.errors import InputError
    from geometry.formats.path_csv import read_path
    from geometry.formats.plan_json import read_plan

    try:
        read_plan(out / "plan.json")
        if (out / "path.csv").exists():
            read_path(out / "path.csv")
    except InputError as exc:
        return str(exc)
    return None


def mutate_npz(rng: random.Random, data: bytes) -> tuple[bytes, str]:
    """tree.npz with one array changed (a value made extreme, the array cut, reshaped or
    dropped), or its bytes corrupted."""
    if rng.random() < 0.3:
        return mutate_bytes(rng, data)
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    key = rng.choice(sorted(arrays))
    a = arrays[key]
    op = rng.choice(("value", "cut", "reshape", "drop", "dtype", "huge"))
    if op == "value" and a.size and a.dtype.kind in "fiu":
        a = a.copy().reshape(-1)
        a[rng.randrange(a.size)] = rng.choice((np.nan, np.inf, 1e300, -1, 2**31))
        arrays[key] = a.reshape(arrays[key].shape)
    elif op == "cut":
        arrays[key] = a[: rng.randrange(max(len(a), 1))] if a.ndim else a
    elif op == "reshape":
        arrays[key] = a.reshape(-1)
    elif op == "drop":
        del arrays[key]
    elif op == "dtype":
        arrays[key] = a.astype(rng.choice((np.float32, np.int8, np.complex64, "U3")))
    else:
        arrays[key] = np.zeros((rng.choice((10**6, 10**7)), *a.shape[1:]), dtype=a.dtype)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue(), f"npz {op} {key}"


def render_case(rng: random.Random, work: Path) -> Case:
    """A plan folder (the corpus) with plan.json or tree.npz mutated, rendered (figures
    and report only); a result must have written report.md."""
    for name in ("path.csv", "tree.npz"):
        shutil.copyfile(CORPUS / name, work / name)
    shutil.copyfile(CORPUS / "trajectory.csv", work / "trajectory.csv")
    (work / "plan.json").write_text(_plan_json_text(), encoding="utf-8")
    if rng.random() < 0.5:
        target = work / "tree.npz"
        data, what = mutate_npz(rng, target.read_bytes())
    else:
        target = work / "plan.json"
        data, done = mutate(rng, target.read_text(encoding="utf-8"), JSON)
        what = "; ".join(done)
    target.write_bytes(data)
    args = ["--out", str(work), "--no-animation", "--quiet"]
    check = lambda: None if (work / "report.md").is_file() else "no report.md"  # noqa: E731
    return Case(args, target, f"{target.name}: {what}", check, located(work))


def warm_up_verify() -> None:
    """Import what verify uses (the collision backends, trimesh's STL loader) once, before
    the fork server forks."""
    import trimesh

    import geometry.collision  # noqa: F401
    import geometry.scene_sources  # noqa: F401
    import planner.world_setup  # noqa: F401
    import render.inputs  # noqa: F401

    trimesh.creation.box().export(file_type="stl")


def warm_up_plan() -> None:
    """Import the planner besides what verify uses, once, before the fork server forks."""
    warm_up_verify()
    import planner.pipeline  # noqa: F401


_VERIFY = {"module": "scripts.verify", "env": {}, "warm_up": "benchmarks.fuzz.files:warm_up_verify"}
KINDS = (
    InputKind("path", make_case=path_case, ok_codes=(0, 1), **_VERIFY),
    InputKind("trajectory", make_case=trajectory_case, ok_codes=(0, 1), **_VERIFY),
    InputKind("plan", make_case=plan_case, ok_codes=(0, 1), **_VERIFY),
    InputKind("scene", make_case=scene_case, ok_codes=(0, 1), **_VERIFY),
    InputKind(
        "problem",
        module="scripts.plan",
        make_case=problem_case,
        env={},
        warm_up="benchmarks.fuzz.files:warm_up_plan",
        ok_codes=(0, 3),
    ),
    InputKind(
        "render",
        module="scripts.render",
        make_case=render_case,
        env={},
        warm_up="benchmarks.fuzz.files:warm_up_verify",
    ),
)
