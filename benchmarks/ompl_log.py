"""OMPL's benchmark log format: reader and writer.

The format is the one ``ompl::tools::Benchmark::saveResultsToStream`` writes and
``ompl_benchmark_statistics.py`` reads::

    OMPL version 1.5.2
    Experiment <name>
    <n> experiment properties          (then n lines "name TYPE = value")
    Running on <host>
    Starting at <date>
    <<<|                               (setup text, several lines)
    |>>>
    <<<|                               (CPU information)
    |>>>
    <seed> is the random seed
    <t> seconds per run
    <m> MB per run
    <k> runs per planner
    <s> seconds spent to collect the data
    <e> enum type                      (then e lines "name|value0|value1|...")
    <p> planners                       (then per planner:)
    <planner name>
    <c> common properties              (c lines "name = value")
    <r> properties for each run        (r lines "name TYPE", TYPE REAL/INTEGER/BOOLEAN/ENUM)
    <n> runs                           (n lines "v1; v2; ...; vr; ", empty for missing)
    [<q> progress properties for each run, q names, <n> runs, n lines "v,v,;v,v,;"]
    .

Values are kept as the strings of the file so a log reads and writes back unchanged.
Parse errors are ``InputError`` naming the file and line.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic
from geometry.text_input import read_text_file

#: PlannerStatus::asString of OMPL 1.5 in enum order (1.5 prints ABORT as "Unknown status")
STATUS_NAMES = (
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Timeout",
    "Approximate solution",
    "Exact solution",
    "Crash",
    "Abort",
)
PROPERTY_TYPES = ("REAL", "INTEGER", "BOOLEAN", "ENUM", "VARCHAR(128)", "TEXT")


@dataclass
class PlannerLog:
    """One planner's block: name, common settings, run properties and values."""

    name: str
    common: list[tuple[str, str]] = field(default_factory=list)
    properties: list[str] = field(default_factory=list)  # "name TYPE"
    runs: list[list[str]] = field(default_factory=list)  # one string per property
    progress_properties: list[str] = field(default_factory=list)
    progress: list[list[list[str]]] = field(default_factory=list)  # run -> time point

    def column(self, prop: str) -> list[str]:
        """The values of property ``prop`` ("name TYPE" or bare name) over the runs."""
        names = [p.rsplit(" ", 1)[0] for p in self.properties]
        i = self.properties.index(prop) if prop in self.properties else names.index(prop)
        return [run[i] for run in self.runs]


@dataclass
class ExperimentLog:
    """A whole log file: the experiment's facts and its planners."""

    name: str
    version: str = "1.5.2"
    library: str = "OMPL"
    properties: list[tuple[str, str]] = field(default_factory=list)  # ("name TYPE", value)
    host: str = "UNKNOWN"
    start_time: str = ""
    setup: str = ""
    cpu_info: str = ""
    seed: str = "0"
    time_limit: str = "0"
    memory_limit: str = "0"
    run_count: str | None = None
    total_time: str = "0"
    enums: list[list[str]] = field(default_factory=lambda: [["status", *STATUS_NAMES]])
    planners: list[PlannerLog] = field(default_factory=list)


# ---------------------------------------------------------------------------------------
# writer


def format_log(log: ExperimentLog) -> str:
    """Return the log text of ``log`` (see the module docstring for the layout)."""
    out = [f"{log.library} version {log.version}"]
    out += [f"Experiment {log.name}", f"{len(log.properties)} experiment properties"]
    out += [f"{k} = {v}" for k, v in log.properties]
    out += [f"Running on {log.host}", f"Starting at {log.start_time}"]
    out += ["<<<|", log.setup.rstrip("\n"), "|>>>", "<<<|", log.cpu_info.rstrip("\n"), "|>>>"]
    out += [
        f"{log.seed} is the random seed",
        f"{log.time_limit} seconds per run",
        f"{log.memory_limit} MB per run",
    ]
    if log.run_count is not None:
        out.append(f"{log.run_count} runs per planner")
    out.append(f"{log.total_time} seconds spent to collect the data")
    out.append(f"{len(log.enums)} enum type" + ("" if len(log.enums) == 1 else "s"))
    out += ["|".join(e) for e in log.enums]
    out.append(f"{len(log.planners)} planners")
    for p in log.planners:
        out += [p.name, f"{len(p.common)} common properties"]
        out += [f"{k} = {v}" for k, v in p.common]
        out.append(f"{len(p.properties)} properties for each run")
        out += p.properties
        out.append(f"{len(p.runs)} runs")
        for run in p.runs:
            if len(run) != len(p.properties):
                raise ValueError(f"{p.name}: a run has {len(run)} values for {len(p.properties)}")
            out.append("".join(f"{v}; " for v in run))
        if p.progress_properties:
            out.append(f"{len(p.progress_properties)} progress properties for each run")
            out += p.progress_properties
            out.append(f"{len(p.progress)} runs")
            out += ["".join("".join(f"{v}," for v in pt) + ";" for pt in run) for run in p.progress]
        out.append(".")
    return "\n".join(out) + "\n"


def write_log(path: str | os.PathLike[str], log: ExperimentLog) -> None:
    """Write ``log`` to ``path`` atomically."""
    write_text_atomic(path, format_log(log))


# ---------------------------------------------------------------------------------------
# reader


class _Lines:
    """A cursor over the log's lines with located errors."""

    def __init__(self, text: str, name: str) -> None:
        self.lines = text.splitlines()
        self.name = name
        self.i = 0

    def error(self, message: str) -> InputError:
        return InputError(f"{self.name}:{min(self.i, len(self.lines))}: {message}")

    def next(self, what: str) -> str:
        if self.i >= len(self.lines):
            self.i += 1
            raise self.error(f"unexpected end of file (expected {what})")
        self.i += 1
        return self.lines[self.i - 1]

    def peek(self) -> str | None:
        return self.lines[self.i] if self.i < len(self.lines) else None

    def count(self, suffix: str) -> int:
        line = self.next(f"'<n> {suffix}'")
        head, _, rest = line.partition(" ")
        if rest.strip() != suffix or not head.isdigit():
            raise self.error(f"expected '<n> {suffix}', got {line!r}")
        return int(head)

    def value(self, prefix: str = "", suffix: str = "") -> str:
        line = self.next(f"'{prefix}...{suffix}'")
        if not (line.startswith(prefix) and line.endswith(suffix)):
            raise self.error(f"expected '{prefix}<value>{suffix}', got {line!r}")
        return line[len(prefix) : len(line) - len(suffix)]

    def block(self) -> str:
        if self.next("'<<<|'") != "<<<|":
            raise self.error("expected '<<<|'")
        body = []
        while (line := self.next("'|>>>'")) != "|>>>":
            body.append(line)
        return "\n".join(body)


def parse_log(text: str, name: str = "<log>") -> ExperimentLog:
    """Parse log text (see the module docstring); InputError ``name:line: reason``."""
    c = _Lines(text, name)
    first = c.next("'<library> version <v>'").split(" ", 2)
    if len(first) < 2 or first[1] != "version":
        raise c.error(f"expected '<library> version <v>', got {' '.join(first)!r}")
    log = ExperimentLog(name="", library=first[0], version=first[2] if len(first) > 2 else "")
    log.name = c.value("Experiment ")
    for _ in range(c.count("experiment properties")):
        key, sep, value = c.next("an experiment property").partition(" = ")
        if not sep:
            raise c.error("expected 'name TYPE = value'")
        log.properties.append((key, value))
    log.host = c.value("Running on ")
    log.start_time = c.value("Starting at ")
    log.setup = c.block()
    log.cpu_info = c.block() if c.peek() == "<<<|" else ""
    log.seed = c.value(suffix=" is the random seed")
    log.time_limit = c.value(suffix=" seconds per run")
    log.memory_limit = c.value(suffix=" MB per run")
    nxt = c.peek() or ""
    log.run_count = c.value(suffix=" runs per planner") if nxt.endswith(" per planner") else None
    log.total_time = c.value(suffix=" seconds spent to collect the data")
    line = c.peek() or ""
    n_enums = int(c.next("enum count").split()[0]) if " enum type" in line else 0
    log.enums = [c.next("an enum").split("|") for _ in range(n_enums)]
    for _ in range(c.count("planners")):
        log.planners.append(_parse_planner(c))
    return log


def _parse_planner(c: _Lines) -> PlannerLog:
    p = PlannerLog(name=c.next("a planner name"))
    for _ in range(c.count("common properties")):
        key, _, value = c.next("a common property").partition(" = ")
        p.common.append((key, value))
    p.properties = [c.next("a property name") for _ in range(c.count("properties for each run"))]
    for _ in range(c.count("runs")):
        line = c.next("a run")
        values = line.split("; ")
        if values[-1] != "" or len(values) - 1 != len(p.properties):
            raise c.error(f"expected {len(p.properties)} values each followed by '; '")
        p.runs.append(values[:-1])
    line = c.next("'.' or progress properties")
    if line != ".":
        head, _, rest = line.partition(" ")
        if rest != "progress properties for each run" or not head.isdigit():
            raise c.error(f"expected '.' or '<n> progress properties for each run', got {line!r}")
        p.progress_properties = [c.next("a progress property") for _ in range(int(head))]
        for _ in range(c.count("runs")):
            points = c.next("a progress run").split(";")[:-1]
            p.progress.append([pt.split(",")[:-1] for pt in points])
        if c.next("'.'") != ".":
            raise c.error("expected '.' after the planner's progress data")
    return p


def read_log(path: str | os.PathLike[str]) -> ExperimentLog:
    """Read a log file (see ``parse_log``)."""
    return parse_log(read_text_file(path, "benchmark log"), str(path))


__all__ = [
    "ExperimentLog",
    "PlannerLog",
    "STATUS_NAMES",
    "format_log",
    "write_log",
    "parse_log",
    "read_log",
]
