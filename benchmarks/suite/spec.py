"""What the suite runs: planner labels, one run's specification, and the order of the runs.

A planner label names its family and its planner: ``ours`` (our planner, to a certified
path), ``py:<Name>`` (OMPL's PyPI bindings with a python-fcl validity checker,
``benchmarks.suite.peer_py``) and ``cpp:<Name>`` (the C++ runner, ``benchmarks/ompl_cpp``).
``PLANNERS`` takes labels and the shorthands ``py`` and ``cpp`` (every planner of that
family). A ``RunSpec`` is plain data, so a run can be shipped to any Dask worker and gives
the same result there (every planner is seeded, and each run is a fresh process).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from geometry.errors import InputError

OURS = "ours"
#: the planners OMPL 2.0.1's PyPI bindings have (EST, SBL, BiTRRT, STRIDE are not in them)
PY_PLANNERS = ("RRTConnect", "RRT", "KPIECE1", "BKPIECE1", "LBKPIECE1", "PRM")
#: the C++ runner's planners (``ompl_runner --list-planners``) but its two parallel ones,
#: pRRT and pSBL: they run two threads (not one core per run) and their runs do not repeat
#: for a seed; name them explicitly (``cpp:pRRT``) to include them
CPP_PLANNERS = ("RRTConnect", "RRT", "LazyRRT", "TRRT", "BiTRRT", "KPIECE1", "BKPIECE1")
CPP_PLANNERS += ("LBKPIECE1", "EST", "BiEST", "ProjEST", "SBL", "PRM", "LazyPRM", "STRIDE")
CPP_PLANNERS += ("PDST", "RLRT", "BiRLRT")
CPP_PARALLEL = ("pRRT", "pSBL")
DEFAULT_PLANNERS = f"{OURS},py,cpp"


def family(label: str) -> str:
    """The family of a planner label: "ours", "py" or "cpp"."""
    return OURS if label == OURS else label.split(":", 1)[0]


def planner_name(label: str) -> str:
    """The planner of a label within its family ("ours" for ours)."""
    return OURS if label == OURS else label.split(":", 1)[1]


def parse_planners(text: str) -> list[str]:
    """The planner labels of a ``PLANNERS`` value, shorthands expanded, in order, once
    each; InputError naming the option and the bad item."""
    out: list[str] = []
    for item in (x.strip() for x in text.split(",")):
        if not item:
            continue
        if item == OURS:
            labels = [OURS]
        elif item in ("py", "cpp"):
            labels = [f"{item}:{n}" for n in (PY_PLANNERS if item == "py" else CPP_PLANNERS)]
        elif item.startswith("py:") and item[3:] in PY_PLANNERS:
            labels = [item]
        elif item.startswith("cpp:") and item[4:] in CPP_PLANNERS + CPP_PARALLEL:
            labels = [item]
        else:
            raise InputError(
                f"PLANNERS: unknown planner {item!r} (known: ours, py, cpp, "
                f"py:<{'|'.join(PY_PLANNERS)}>, cpp:<{'|'.join(CPP_PLANNERS + CPP_PARALLEL)}>)"
            )
        out += [x for x in labels if x not in out]
    if not out:
        raise InputError(f"PLANNERS: no planner in {text!r}")
    return out


def parse_problems(suite: Path, text: str) -> list[Path]:
    """The cfg files of ``suite`` (sorted by name), only those named in ``text`` (comma-
    separated stems) when it is not empty; InputError for a missing folder or name."""
    if not suite.is_dir():
        raise InputError(f"SUITE: {suite} is not a folder")
    cfgs = sorted(suite.glob("*.cfg"), key=lambda p: p.stem)
    if not cfgs:
        raise InputError(f"SUITE: {suite} holds no .cfg problem")
    wanted = [x.strip() for x in text.split(",") if x.strip()]
    unknown = [w for w in wanted if w not in {c.stem for c in cfgs}]
    if unknown:
        raise InputError(
            f"PROBLEMS: {', '.join(unknown)} not in {suite} "
            f"(there: {', '.join(c.stem for c in cfgs)})"
        )
    return [c for c in cfgs if not wanted or c.stem in wanted]


@dataclass(frozen=True)
class RunSpec:
    """One run: a planner on a problem with a seed, a time limit (s) and limits of its own
    process (address space in MiB, seconds past the time limit before it is killed)."""

    problem: str
    cfg: str
    planner: str
    seed: int
    time_limit: float
    memory_mb: int
    grace_s: float
    runner: str | None = None  # the C++ runner binary (cpp planners)

    @property
    def key(self) -> tuple[str, str, int]:
        """(problem, planner, seed): what identifies the run's result."""
        return (self.problem, self.planner, self.seed)

    def to_json(self) -> dict[str, Any]:
        """Plain JSON data."""
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> RunSpec:
        """The spec of ``to_json`` output."""
        return cls(**data)


def run_order(
    problems: Sequence[tuple[str, str, float]],
    planners: Sequence[str],
    seeds: Sequence[int],
    memory_mb: int,
    grace_s: float,
    runner: str | None,
) -> list[RunSpec]:
    """Every (problem, planner, seed) run: seeds outermost (so the machine's noise over the
    hours spreads over every planner), then problems, then planners, their order reversed
    every other seed. ``problems`` holds (name, cfg path, time limit in s)."""
    specs = []
    for k, seed in enumerate(seeds):
        for name, cfg, limit in problems:
            for label in planners if k % 2 == 0 else planners[::-1]:
                binary = runner if family(label) == "cpp" else None
                specs.append(RunSpec(name, cfg, label, seed, limit, memory_mb, grace_s, binary))
    return specs


__all__ = [
    "OURS",
    "PY_PLANNERS",
    "CPP_PLANNERS",
    "CPP_PARALLEL",
    "DEFAULT_PLANNERS",
    "RunSpec",
    "family",
    "planner_name",
    "parse_planners",
    "parse_problems",
    "run_order",
]
