"""The input kinds besides ``.scad``: problem TOML (``scripts.plan``), scene.json, path
CSV, trajectory CSV and plan.json (``scripts.verify``), and plan folders given to
``scripts.render`` (plan.json and tree.npz). Every text is mutated by the one mutator
(``benchmarks.fuzz.mutator``); tree.npz by its bytes or one of its arrays.

Two corpora (``CORPORA``), one drawn per case (``FUZZ_CORPUS=sm465`` or ``box`` keeps
one):

- ``sm465``: the seed-1 SM-465 plan in ``benchmarks/fuzz/corpus/`` (path.csv,
  trajectory.csv, of which the trajectory kind takes the header and first 24 samples,
  plan.json, tree.npz), ``problems/*.toml``, and the scene and meshes of ``FUZZ_BUILD``
  (default ``build/``: ``make meshes``);
- ``box``: ``corpus/box/``, a 10 mm cube beside a wall (mesh files, a problem TOML, a
  scene.json of them, its seed-1 plan in ``plan/``): every command on it takes well under
  a second, so the test suite's samples use it.

Scene paths in the corpus are made absolute before a case is mutated. A command's
results are exit 0 and, for verify, exit 1 (not certified) and, for plan, exit 3 (no path
in the time limit); an error must be one line naming a file of the case (``located``),
or, for plan, the key it is about.
"""

from __future__ import annotations

import io
import os
import random
import re
import shutil
from collections.abc import Callable
from dataclasses import dataclass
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
_KEY_FIRST = re.compile(r"(?:^|: )error: [A-Za-z_][\w.\[\]]*: ")


def build_dir() -> Path:
    """The folder of the SM-465 scene.json and meshes (``FUZZ_BUILD``, default build/)."""
    return Path(os.environ.get("FUZZ_BUILD", REPO / "build")).resolve()


@dataclass(frozen=True)
class Corpus:
    """One corpus: a plan folder, the folder of its scene.json and meshes, verify's extra
    arguments for that scene, the problem files, and the relative scene paths in its
    plan.json and problems (made absolute in a case)."""

    name: str
    plan_dir: Path
    scene_dir: Callable[[], Path]
    scene_args: tuple[str, ...]
    problems: Callable[[], list[Path]]
    plan_scene: str
    problem_scene: str

    def plan_json_text(self) -> str:
        """plan.json with its scene path absolute."""
        text = (self.plan_dir / "plan.json").read_text(encoding="utf-8")
        return text.replace(f'"{self.plan_scene}"', f'"{self.absolute(self.plan_scene)}"')

    def absolute(self, scene: str) -> Path:
        """The absolute path of a scene path of the corpus."""
        return build_dir() / "scene.json" if scene.startswith("build/") else REPO / scene


CORPORA = (
    Corpus(
        "sm465",
        CORPUS,
        build_dir,
        (),
        lambda: sorted((REPO / "problems").glob("*.toml")),
        "build/scene.json",
        "../build/scene.json",
    ),
    Corpus(
        "box",
        CORPUS / "box" / "plan",
        lambda: CORPUS / "box",
        ("--moving", "cube"),
        lambda: [CORPUS / "box" / "problem.toml"],
        "benchmarks/fuzz/corpus/box/problem.toml",
        "",
    ),
)


def corpus(rng: random.Random) -> Corpus:
    """The corpus of a case: drawn from ``CORPORA``, or the one ``FUZZ_CORPUS`` names."""
    chosen = [c for c in CORPORA if os.environ.get("FUZZ_CORPUS", c.name) == c.name]
    return rng.choice(chosen or list(CORPORA))


def located(work: Path, keys: bool = False) -> Callable[[str], bool]:
    """A predicate: an error line names a file of the case folder ``work`` or of a corpus
    scene, or an option; with ``keys``, also one that starts with the key it is about
    (``start: pose ...``, ``bounds.hi must ...``)."""
    names = (str(work), str(build_dir()), str(CORPUS), "--")

    def check(line: str) -> bool:
        return any(n in line for n in names) or (keys and bool(_KEY_FIRST.search(line)))

    return check


def _verify_case(work: Path, target: Path, data: bytes, what: str, args: list[str]) -> Case:
    target.write_bytes(data)
    return Case(args, target, f"{target.name}: {what}", lambda: None, located(work))


def path_case(rng: random.Random, work: Path) -> Case:
    """A mutated path.csv beside its corpus plan.json, checked by verify."""
    return _csv_case(rng, work, "path.csv")


def trajectory_case(rng: random.Random, work: Path) -> Case:
    """A mutated trajectory.csv (its first samples) beside its plan.json, checked by verify."""
    return _csv_case(rng, work, "trajectory.csv", TRAJECTORY_ROWS)


def _csv_case(rng: random.Random, work: Path, name: str, rows: int | None = None) -> Case:
    """The corpus plan's ``name`` (its first ``rows`` lines when given), mutated, beside
    the plan's plan.json, checked by verify."""
    c = corpus(rng)
    (work / "plan.json").write_text(c.plan_json_text(), encoding="utf-8")
    text = (c.plan_dir / name).read_text(encoding="utf-8")
    if rows is not None:
        text = "\n".join(text.splitlines()[:rows]) + "\n"
    data, done = mutate(rng, text, CSV)
    p = work / name
    return _verify_case(work, p, data, f"{c.name}: {'; '.join(done)}", [str(p)])


def plan_case(rng: random.Random, work: Path) -> Case:
    """A mutated plan.json beside its corpus path.csv, checked by verify."""
    c = corpus(rng)
    shutil.copyfile(c.plan_dir / "path.csv", work / "path.csv")
    data, done = mutate(rng, c.plan_json_text(), JSON)
    what = f"{c.name}: {'; '.join(done)}"
    return _verify_case(work, work / "plan.json", data, what, [str(work / "path.csv")])


def scene_case(rng: random.Random, work: Path) -> Case:
    """A copy of a corpus scene (scene.json and STL meshes) with its scene.json mutated
    (or, one case in ten, an STL's bytes), the corpus path checked against it (no
    plan.json: the scene's default world)."""
    c = corpus(rng)
    build = work / "build"
    (build / "meshes").mkdir(parents=True)
    src = c.scene_dir()
    shutil.copyfile(src / "scene.json", build / "scene.json")
    for stl in [*src.glob("*.stl"), *src.glob("meshes/*.stl")]:
        shutil.copyfile(stl, build / stl.relative_to(src))
    shutil.copyfile(c.plan_dir / "path.csv", work / "path.csv")
    scene = build / "scene.json"
    args = [str(work / "path.csv"), "--scene", str(scene), *c.scene_args]
    if rng.random() < 0.1:
        stl = rng.choice(sorted(build.rglob("*.stl")))
        data, what = mutate_bytes(rng, stl.read_bytes())
        return _verify_case(work, stl, data, f"{c.name}: {what}", args)
    data, done = mutate(rng, scene.read_text(encoding="utf-8"), JSON)
    return _verify_case(work, scene, data, f"{c.name}: {'; '.join(done)}", args)


def problem_case(rng: random.Random, work: Path) -> Case:
    """A mutated corpus problem TOML (its scene made absolute, or its mesh files copied
    beside it), planned with a 2 s time limit and no figures; a result must have written
    a readable plan folder."""
    c = corpus(rng)
    source = rng.choice(c.problems())
    for mesh in source.parent.glob("*.stl"):
        shutil.copyfile(mesh, work / mesh.name)
    text = source.read_text(encoding="utf-8")
    if c.problem_scene:
        text = text.replace(f'"{c.problem_scene}"', f'"{build_dir() / "scene.json"}"')
    data, done = mutate(rng, text, TOML)
    problem = work / source.name
    problem.write_bytes(data)
    out = work / "out"
    args = ["--problem", str(problem), "--out", str(out), "--time-limit", "2"]
    args += ["--no-render", "--no-progress"]
    what = f"{c.name}: {'; '.join(done)}"
    return Case(args, problem, what, lambda: _plan_written(out), located(work, keys=True))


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
    """A corpus plan folder with plan.json or tree.npz mutated, rendered (figures and
    report only); a result must have written report.md."""
    c = corpus(rng)
    for name in ("path.csv", "tree.npz", "trajectory.csv"):
        shutil.copyfile(c.plan_dir / name, work / name)
    (work / "plan.json").write_text(c.plan_json_text(), encoding="utf-8")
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
    return Case(args, target, f"{c.name}: {target.name}: {what}", check, located(work))


def warm_up_verify() -> None:
    """Import what verify and render use (the collision backends, trimesh's STL loader,
    planner.verification, render's readers) once, before the fork server forks."""
    import trimesh

    import geometry.collision  # noqa: F401
    import geometry.scene_sources  # noqa: F401
    import planner.verification  # noqa: F401
    import planner.world_setup  # noqa: F401
    import render.inputs  # noqa: F401 - the render kind's warm-up too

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
        seconds=60.0,
    ),
    InputKind(
        "render",
        module="scripts.render",
        make_case=render_case,
        env={},
        warm_up="benchmarks.fuzz.files:warm_up_verify",
        seconds=180.0,
    ),
)
