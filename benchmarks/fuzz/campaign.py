"""A fuzz campaign: N seeded cases of one input kind, each run isolated, classified, and
summed up in a table (``table.md``) and a JSON document (``results.json``).

Case ``i`` of seed ``s`` is generated from ``random.Random(f"{s}:{i}")`` alone, so any
case can be regenerated from its index whatever the number of workers. Inputs that did
not end as promised are kept under ``failures/`` with their stderr.
"""

from __future__ import annotations

import json
import os
import random
import shutil
import subprocess
import threading
import time
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path

from benchmarks.fuzz.kinds import InputKind
from benchmarks.fuzz.outcome import GOOD, OUTCOMES, classify, message_kind
from benchmarks.fuzz.process import ForkServer, Limits, run_exec
from benchmarks.fuzz.registry import kinds

REPO = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class Settings:
    """A campaign: ``kind`` name, ``n`` cases from ``seed`` (case indices ``first`` to
    ``first + n - 1``), ``jobs`` worker processes, per-case ``limits``, the peak memory
    reported as too much, and whether to fork children from a resident server (fast) or
    start a fresh interpreter per case; ``env`` is added to the command's environment
    (after the kind's own)."""

    kind: str = "scad"
    n: int = 10_000
    seed: int = 1
    first: int = 0
    jobs: int = 2
    limits: Limits = field(default_factory=Limits)
    memory_report_bytes: int = 2 << 30
    fork: bool = True
    env: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Record:
    """One case: index, what was mutated, outcome, detail, wall seconds, peak MiB."""

    index: int
    description: str
    outcome: str
    detail: str
    seconds: float
    max_rss_mib: float


@dataclass
class Summary:
    """A finished campaign."""

    settings: Settings
    records: list[Record]
    seconds: float
    commit: str = "unknown"  # of the code under test, when the campaign started

    def counts(self) -> dict[str, int]:
        """Cases per outcome, every outcome listed."""
        c = Counter(r.outcome for r in self.records)
        return {name: c.get(name, 0) for name in OUTCOMES}

    def failures(self) -> list[Record]:
        """The cases that did not end as promised."""
        return [r for r in self.records if r.outcome not in GOOD]


class _Worker:
    """One worker thread's runner: its own work folder and (in fork mode) fork server."""

    def __init__(self, kind: InputKind, settings: Settings, env: dict[str, str], work: Path):
        self.kind, self.settings, self.env, self.work = kind, settings, env, work
        self.server = ForkServer(kind.module, REPO, env, kind.warm_up) if settings.fork else None

    def run(self, index: int, failures: Path) -> Record:
        rng = random.Random(f"{self.settings.seed}:{index}")
        case_dir = self.work / "case"
        shutil.rmtree(case_dir, ignore_errors=True)
        case_dir.mkdir(parents=True)
        case = self.kind.make_case(rng, case_dir)
        io_dir = self.work / "io"
        if self.server is not None:
            result = self.server.run(case.args, REPO, self.env, self.settings.limits, io_dir)
        else:
            result = run_exec(
                self.kind.module, case.args, REPO, self.env, self.settings.limits, io_dir
            )
        outcome, detail = classify(
            result,
            self.settings.memory_report_bytes,
            case.check_output,
            self.kind.ok_codes,
            case.located,
        )
        record = Record(
            index,
            case.description,
            outcome,
            detail[:300],
            round(result.seconds, 3),
            round(result.max_rss_bytes / 2**20, 1),
        )
        if outcome not in GOOD:
            failures.mkdir(parents=True, exist_ok=True)
            stem = failures / f"{index:06d}"
            shutil.copyfile(case.input_file, stem.with_suffix(case.input_file.suffix))
            stem.with_suffix(".txt").write_text(
                f"{case.description}\n{outcome}: {detail}\n\n{result.stderr[-20000:]}",
                encoding="utf-8",
            )
        return record

    def close(self) -> None:
        if self.server is not None:
            self.server.close()


def run_campaign(settings: Settings, out_dir: Path, progress: bool = True) -> Summary:
    """Run ``settings`` with scratch space and failures under ``out_dir``."""
    kind = kinds()[settings.kind]
    out_dir.mkdir(parents=True, exist_ok=True)
    failures = out_dir / "failures"
    shutil.rmtree(failures, ignore_errors=True)
    env = {
        **os.environ,
        **kind.env,
        **settings.env,
        "OPENSCAD_PARSER_CACHE_DIR": str(out_dir / "parse-cache"),
        "PYTHONDONTWRITEBYTECODE": "1",
    }
    indices = iter(range(settings.first, settings.first + settings.n))
    lock = threading.Lock()
    records: list[Record] = []
    bar = _progress(settings.n) if progress else None

    def work(k: int) -> None:
        worker = _Worker(kind, settings, env, out_dir / "work" / f"w{k}")
        try:
            while True:
                with lock:
                    index = next(indices, None)
                if index is None:
                    return
                record = worker.run(index, failures)
                with lock:
                    records.append(record)
                    if bar is not None:
                        bar.update(1)
                        bar.set_postfix_str(_brief(records), refresh=False)
        finally:
            worker.close()

    commit = _commit()
    start = time.monotonic()
    threads = [threading.Thread(target=work, args=(k,)) for k in range(settings.jobs)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if bar is not None:
        bar.close()
    shutil.rmtree(out_dir / "work", ignore_errors=True)
    records.sort(key=lambda r: r.index)
    return Summary(settings, records, time.monotonic() - start, commit)


def _progress(total: int):  # -> tqdm
    from tqdm import tqdm

    return tqdm(total=total, unit="case", smoothing=0.05)


def _brief(records: list[Record]) -> str:
    bad = sum(1 for r in records if r.outcome not in GOOD)
    return f"not as promised: {bad}"


# ---- the report ------------------------------------------------------------------------


def _commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True
        )
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=REPO,
            capture_output=True,
            text=True,
        )
        return out.stdout.strip() + ("+changes" if dirty.stdout.strip() else "")
    except OSError:
        return "unknown"


def report_json(summary: Summary) -> dict:
    """The JSON document of a campaign: settings, counts, error kinds, every record."""
    s = summary.settings
    return {
        "format": "fuzz/1",
        "kind": s.kind,
        "commit": summary.commit,
        "settings": {**asdict(s), "limits": asdict(s.limits)},
        "seconds": round(summary.seconds, 1),
        "counts": summary.counts(),
        "error_kinds": _error_kinds(summary, 1000),
        "records": [asdict(r) for r in summary.records],
    }


def _error_kinds(summary: Summary, top: int) -> list[tuple[str, int]]:
    kinds_ = Counter(message_kind(r.detail) for r in summary.records if r.outcome != "built")
    return kinds_.most_common(top)


def report_markdown(summary: Summary) -> str:
    """The table of a campaign (outcomes, frequent error kinds, the failures)."""
    s = summary.settings
    counts = summary.counts()
    total = max(len(summary.records), 1)
    mem = s.memory_report_bytes / 2**30
    lines = [
        f"Fuzz campaign `{s.kind}`: {len(summary.records):,} cases, seed {s.seed} "
        f"(cases {s.first}–{s.first + s.n - 1}), commit {summary.commit}, {s.jobs} workers, "
        f"{'forked' if s.fork else 'fresh'} processes, limits {s.limits.seconds:g} s and "
        f"{s.limits.memory_bytes / 2**30:g} GiB address space per case, memory reported "
        f"above {mem:g} GiB; {summary.seconds / 60:.1f} min.",
        "",
        "| outcome | cases | share | meaning |",
        "| --- | ---: | ---: | --- |",
    ]
    for name, meaning in OUTCOMES.items():
        n = counts[name]
        lines.append(f"| {name} | {n:,} | {100 * n / total:.1f} % | {meaning} |")
    peak = max((r.max_rss_mib for r in summary.records), default=0.0)
    slow = max((r.seconds for r in summary.records), default=0.0)
    lines += ["", f"Peak memory of any case {peak:,.0f} MiB; slowest case {slow:.1f} s.", ""]
    lines += ["Most frequent errors (numbers and names elided):", ""]
    lines += ["| cases | error |", "| ---: | --- |"]
    for text, n in _error_kinds(summary, 15):
        lines.append(f"| {n:,} | {text.replace('|', '/')} |")
    bad = summary.failures()
    if bad:
        lines += ["", f"Not as promised ({len(bad)}; inputs under `failures/`):", ""]
        for r in bad[:30]:
            lines.append(f"- case {r.index} ({r.outcome}): {r.description[:150]} — {r.detail}")
    return "\n".join(lines) + "\n"


def write_report(summary: Summary, out_dir: Path) -> tuple[Path, Path]:
    """Write ``table.md`` and ``results.json`` into ``out_dir``; their paths."""
    from geometry.formats.atomic import write_text_atomic

    md, js = out_dir / "table.md", out_dir / "results.json"
    write_text_atomic(md, report_markdown(summary))
    write_text_atomic(js, json.dumps(report_json(summary), indent=1, allow_nan=False) + "\n")
    return md, js
