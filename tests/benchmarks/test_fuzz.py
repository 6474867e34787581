"""Our fuzz harness: isolated runs and their classification, deterministic cases, and a
short seeded sample of mutated ``.scad`` files that must all end as promised (``make fuzz``
runs the long campaign)."""

from __future__ import annotations

import ast
import os
import random
from pathlib import Path

import pytest

from benchmarks.fuzz import files, mutator, scad
from benchmarks.fuzz.campaign import Settings, report_markdown, run_campaign
from benchmarks.fuzz.mutator import splice
from benchmarks.fuzz.outcome import OUTCOMES, classify, error_lines, message_kind
from benchmarks.fuzz.process import ForkServer, Limits, run_exec
from benchmarks.fuzz.registry import kinds
from tests.conftest import REPO

MODULE = "tests.benchmarks.misbehave"
EXPECTED = {
    "ok": "built",
    "located": "located error",
    "echo": "located error",
    "unlocated": "error without location",
    "two-lines": "multi-line error",
    "traceback": "traceback",
    "segfault": "crash",
    "abort": "crash",
    "hang": "timeout",
    "memory": "memory",
    "rss": "memory",
    "exit3": "other exit",
}
LIMITS = Limits(seconds=1.5, memory_bytes=1 << 30)
#: the cases that do real work get time to do it on a loaded machine (load 10 on 2 cores
#: took touching 300 MiB past 1.5 s); the hang case keeps the short limit it is killed at
ROOMY = Limits(seconds=20.0, memory_bytes=1 << 30)


def limits_for(what: str) -> Limits:
    """The limits a misbehave case runs under."""
    return LIMITS if what == "hang" else ROOMY


REPORT_BYTES = 200 << 20


@pytest.fixture(scope="module")
def server():
    with ForkServer(MODULE, REPO, dict(os.environ)) as s:
        yield s


@pytest.mark.parametrize("what", sorted(EXPECTED))
def test_forked_runs_are_isolated_and_classified(server: ForkServer, tmp_path: Path, what: str):
    result = server.run([what], tmp_path, dict(os.environ), limits_for(what), tmp_path / "io")
    outcome, detail = classify(result, REPORT_BYTES)
    assert outcome == EXPECTED[what], (outcome, detail, result.stderr[-500:])
    if what == "hang":
        assert result.seconds < LIMITS.seconds + 2
    if what == "segfault":
        assert detail == "signal SIGSEGV"


@pytest.mark.parametrize("what", ["ok", "located", "segfault", "hang"])
def test_fresh_process_runs_match(tmp_path: Path, what: str):
    result = run_exec(MODULE, [what], REPO, dict(os.environ), limits_for(what), tmp_path / "io")
    assert classify(result, REPORT_BYTES)[0] == EXPECTED[what]


def test_progress_lines_are_not_error_lines() -> None:
    """plan's progress lines before an error only planning meets (trajectory.max_samples)
    are deliberate output, like ECHO:; error lines and anything else still count."""
    err = (
        "plan: cube in s.json: rrtconnect, seed 1\nECHO: 1\n"
        "plan: error: p.toml: trajectory: 9 samples\n"
    )
    assert error_lines(err) == ["plan: error: p.toml: trajectory: 9 samples"]
    twice = "plan: error: a\nplan: error: b\n"
    assert len(error_lines(twice)) == 2
    warned = "x.py:3: RuntimeWarning: overflow\n  y = a * b\nplan: error: c\n"
    assert len(error_lines(warned)) == 3
    assert len(error_lines("planner: x\nplan: error: c\n")) == 2


def test_bad_output_is_its_own_outcome(server: ForkServer, tmp_path: Path):
    result = server.run(["ok"], tmp_path, dict(os.environ), ROOMY, tmp_path / "io")
    assert classify(result, REPORT_BYTES, lambda: "scene.json: NaN") == (
        "bad output",
        "scene.json: NaN",
    )


def test_scene_check_refuses_nan(tmp_path: Path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "a.stl").write_bytes(b"x")
    scene = tmp_path / "scene.json"
    scene.write_text('{"bodies": [{"name": "a", "mesh": "meshes/a.stl", "volume": 1.0}]}')
    assert scad.check_scene(scene) is None
    scene.write_text('{"bodies": [{"name": "a", "mesh": "meshes/a.stl", "volume": NaN}]}')
    assert "NaN" in scad.check_scene(scene)


def test_message_kinds_group_errors():
    a = message_kind("error: /x/a.scad:3:4: cube(): 1e300 in its size is beyond the ±1e9 mm")
    b = message_kind("error: /y/b.scad:10:1: cube(): -5 in its size is beyond the ±1e9 mm")
    c = message_kind("make_meshes: error: /z.scad:1:1: cube(): 7 in its size is beyond the ±1e9 mm")
    assert a == b == c == "cube(): N in its size is beyond the ±N mm"


def test_cases_are_a_function_of_seed_and_index(tmp_path: Path):
    made = []
    for attempt in range(2):
        work = tmp_path / f"w{attempt}"
        work.mkdir()
        case = scad.make_case(random.Random("5:17"), work)
        made.append((case.input_file.read_bytes(), case.description))
    assert made[0] == made[1]


@pytest.mark.parametrize("name", sorted(scad.MUTATIONS))
def test_every_mutation_runs_on_every_corpus_file(name: str):
    rng = random.Random(name)
    for root, entry in scad.corpus():
        text = (root / entry).read_text(encoding="utf-8")
        fn = scad.MUTATIONS[name][1]
        if fn is None:
            data, what = mutator.mutate_bytes(rng, text.encode())
            assert isinstance(data, bytes) and what.startswith("bytes")
        else:
            mutated, what = fn(rng, text)
            assert isinstance(mutated, str) and what


def test_token_mutations_do_what_they_say() -> None:
    """literal: one number becomes an edge literal; chain: a bracket-free chain or a run
    of brackets thousands long; repeat: one token many times; replace: one token another."""
    text = "x = 2;\ncube([1, 2, 3]);\n"
    for seed in range(40):
        rng = random.Random(seed)
        out, what = scad.mutate_literal(rng, text)
        assert any(v in out for v in scad.EDGE_LITERALS) and what.startswith("literal")
        assert len(scad._NUMBER.findall(text)) - 1 <= len(scad._NUMBER.findall(out))
        out, what = scad.mutate_chain(rng, text)
        assert len(out) >= len(text) + 1000 and what.startswith("chain"), what
        out, what = scad.mutate_repeat(rng, text)
        n = int(what.split(" x")[1].split()[0])
        assert n in scad.REPEAT_COUNTS and len(out) >= len(text) + n - 1
        out, what = scad.mutate_replace(rng, text)
        pair, where = what.removeprefix("replace ").split(" @")
        old, new = (ast.literal_eval(t) for t in pair.split("->"))
        line, col = (int(k) for k in where.split(":"))
        at = sum(len(t) + 1 for t in text.split("\n")[: line - 1]) + col - 1
        assert text[at : at + len(old)] == old and out == splice(text, at, at + len(old), new)
    rng = random.Random(3)
    assert scad.mutate_literal(rng, "cube(a);")[1] == "literal: none"


def test_seeded_sample_ends_as_promised(tmp_path: Path):
    settings = Settings(
        kind="scad",
        n=180,
        seed=20260101,
        jobs=2,
        limits=Limits(seconds=10.0, memory_bytes=4 << 30),
        env={"SCAD_TIME_LIMIT": "1"},
    )
    summary = run_campaign(settings, tmp_path, progress=False)
    counts = summary.counts()
    assert sum(counts.values()) == settings.n and set(counts) == set(OUTCOMES)
    assert counts["built"] > 10 and counts["located error"] > 100, counts
    assert not summary.failures(), report_markdown(summary)


def test_fresh_process_peak_memory_is_the_commands_own(tmp_path: Path):
    """ru_maxrss survives exec: without the wrapper's fork a fresh run reported the peak of
    the process that spawned it (pytest's, hundreds of MiB) and was classified 'memory'."""
    ballast = bytearray(300 << 20)  # this process's resident peak now exceeds the threshold
    ballast[::4096] = b"\1" * len(ballast[::4096])
    result = run_exec(MODULE, ["ok"], REPO, dict(os.environ), ROOMY, tmp_path / "io")
    assert classify(result, REPORT_BYTES)[0] == "built"
    assert result.max_rss_bytes < REPORT_BYTES
    del ballast


# ---- the other input kinds (benchmarks.fuzz.files) on the one mutator ------------------

#: a short seeded sample per kind on the box corpus: (cases, time limit per case); the
#: long campaigns are ``make fuzz KIND=...``; render draws figures (about 10 s of CPU per
#: valid case), so it gets one
SAMPLES = {
    "path": (12, 60.0),
    "trajectory": (12, 60.0),
    "plan": (12, 60.0),
    "scene": (12, 60.0),
    "problem": (16, 60.0),
    "render": (1, 180.0),
}
#: what the sample still finds, in files this harness does not own (strict: the mark
#: must go when the reader is fixed)
OPEN: dict[str, str] = {}


def test_every_kind_has_a_sample() -> None:
    assert set(SAMPLES) | {"scad"} == set(kinds())


@pytest.mark.parametrize("name", sorted(mutator.MUTATIONS))
def test_every_text_mutation_runs_on_every_corpus_text(name: str) -> None:
    rng = random.Random(name)
    texts = [p.read_text(encoding="utf-8") for p in sorted(files.CORPUS.rglob("*.*"))
             if p.suffix in (".csv", ".json", ".toml")]  # fmt: skip
    for text in texts:
        fn = mutator.MUTATIONS[name][1]
        if fn is None:
            data, what = mutator.mutate_bytes(rng, text.encode())
            assert isinstance(data, bytes) and what.startswith("bytes")
        else:
            mutated, what = fn(rng, text, files.CSV)
            assert isinstance(mutated, str) and what


def test_npz_mutations_give_loadable_archives_or_bytes() -> None:
    data = (files.CORPUS / "tree.npz").read_bytes()
    seen = set()
    for i in range(40):
        out, what = files.mutate_npz(random.Random(i), data)
        seen.add(what.split()[1] if what.startswith("npz") else "bytes")
        assert isinstance(out, bytes)
    assert {"value", "cut", "drop", "bytes"} <= seen


def test_file_cases_are_a_function_of_seed_and_index(tmp_path: Path) -> None:
    for kind in ("path", "plan", "scene", "problem"):
        made = []
        for attempt in range(2):
            work = tmp_path / f"{kind}{attempt}"
            work.mkdir()
            case = kinds()[kind].make_case(random.Random("3:11"), work)
            made.append((case.input_file.read_bytes(), case.description))
        assert made[0] == made[1], kind


@pytest.mark.parametrize(
    "kind",
    [
        pytest.param(k, marks=pytest.mark.xfail(strict=True, reason=OPEN[k])) if k in OPEN else k
        for k in sorted(SAMPLES)
    ],
)
def test_file_kind_sample_ends_as_promised(
    kind: str, tmp_path: Path, sm465_scene: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A short seeded sample of each kind ends in results or located one-line errors."""
    monkeypatch.setenv("FUZZ_BUILD", str(sm465_scene.parent))
    monkeypatch.setenv("FUZZ_CORPUS", "box")  # the small corpus: every command < 1 s
    n, seconds = SAMPLES[kind]
    settings = Settings(
        kind=kind, n=n, seed=20260102, jobs=2, limits=Limits(seconds=seconds, memory_bytes=4 << 30)
    )
    summary = run_campaign(settings, tmp_path, progress=False)
    counts = summary.counts()
    assert sum(counts.values()) == n
    assert not summary.failures(), report_markdown(summary)
    if n >= 12:  # the mutations reach the checks
        assert counts["located error"] >= n // 3, counts
