"""Resource limits of the OpenSCAD interpreter and mesh builder, and the budget one build
spends against them.

Every limit has a default and an environment variable that changes it (one mechanism for
every entry point: ``make meshes``, ``make plan``, the library, the tests)::

    SCAD_MAX_FRAGMENTS=20000 make meshes

``Budget`` is what one build (parse, evaluation, meshing) may still use: it carries the
limits, the deadline and the running counts of CSG nodes and triangles, and raises a
located ``ScadError`` that names the limit and the variable that raises it.
``run_deep`` runs work that recurses as deeply as the nesting limit allows on a thread
whose C stack and Python recursion limit are sized for it (the main thread's 8 MiB stack
is not enough for a few thousand levels of the PEG parser).

Numbers that reach geometry must also lie in a fixed range, ``MAX_COORDINATE``: beyond
it Clipper2 (2D) refuses coordinates and manifold3d loses small features silently. That
range is the kernels', not a resource, so it is not configurable.
"""

from __future__ import annotations

import math
import os
import re
import sys
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import Any, TypeVar

from geometry.errors import InputError, ScadError

MAX_COORDINATE = 1e9  # mm: every coordinate, length and translation, local and world
MAX_STACK_BYTES = 1 << 30  # address space reserved for the deep thread's stack, at most

Where = tuple[str | None, int | None, int | None]
NOWHERE: Where = (None, None, None)
T = TypeVar("T")


@dataclass(frozen=True)
class Limits:
    """The resource limits (defaults in the field list; ``ENV`` names the variables).

    ``fragments``: fragments of one circle, sphere, cylinder or rotate_extrude, and slices
    of one linear_extrude. ``body_triangles``: triangles of one body (its primitives
    before booleans, and its result). ``triangles``: triangles of every body together.
    ``nodes``: CSG nodes one evaluation makes. ``elements``: elements of one vector, range
    or loop, characters of one string. ``depth``: nesting of the source (brackets and
    nested module instances). ``calls``: nested module and function calls.
    ``seconds``: parse, evaluation and meshing together.
    """

    fragments: int = 10_000
    body_triangles: int = 1_000_000
    triangles: int = 4_000_000
    nodes: int = 1_000_000
    elements: int = 1_000_000
    depth: int = 1_000
    calls: int = 1_000
    seconds: float = 60.0


ENV: dict[str, str] = {
    "fragments": "SCAD_MAX_FRAGMENTS",
    "body_triangles": "SCAD_MAX_BODY_TRIANGLES",
    "triangles": "SCAD_MAX_TRIANGLES",
    "nodes": "SCAD_MAX_NODES",
    "elements": "SCAD_MAX_ELEMENTS",
    "depth": "SCAD_MAX_DEPTH",
    "calls": "SCAD_MAX_CALLS",
    "seconds": "SCAD_TIME_LIMIT",
}


def limits_from_env(environ: Mapping[str, str] | None = None) -> Limits:
    """The limits, each default replaced by its environment variable when set.

    Raises InputError naming the variable when a value is not a positive number (an
    integer for the counts).
    """
    environ = os.environ if environ is None else environ
    values: dict[str, Any] = {}
    for f in fields(Limits):
        name = ENV[f.name]
        text = environ.get(name, "").strip()
        if not text:
            continue
        try:
            value = float(text) if f.type == "float" else int(text.replace("_", ""))
        except ValueError:
            value = None
        if value is None or not math.isfinite(value) or value <= 0:
            kind = "a positive number" if f.type == "float" else "a positive integer"
            raise InputError(f"environment variable {name}={text!r}: expected {kind}")
        values[f.name] = value
    return Limits(**values)


def number_text(x: float) -> str:
    """A number for a message: 6 significant digits, ``1e9`` rather than ``1e+09``."""
    return re.sub(r"e\+?(-?)0*(\d)", r"e\1\2", f"{x:g}")


COORDINATE_RANGE = f"±{number_text(MAX_COORDINATE)} mm"


def count_text(n: int) -> str:
    """A count for a message: ``12,345`` (or ``1.2e40`` when huge)."""
    return f"{n:,}" if n < 10**15 else number_text(float(n))


def limit_text(what: str, limit: str, value: float, unit: str = "") -> str:
    """``what`` followed by the limit it exceeded and the variable that raises it."""
    shown = f"{value:g}" if isinstance(value, float) else f"{value:,}"
    return f"{what} (limit {shown}{unit}; set {ENV[limit]} to raise it)"


class Budget:
    """What one build may still spend: time, CSG nodes, triangles (per body and in all).

    Methods raise ScadError at ``where`` (file, line, column) when a limit is exceeded.
    ``clock`` is injectable so tests can run out of time without waiting.
    """

    def __init__(
        self, limits: Limits | None = None, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self.limits = limits_from_env() if limits is None else limits
        self.clock = clock
        self.deadline = clock() + self.limits.seconds
        self.nodes = 0
        self.triangles = 0
        self._ticks = 0

    def error(self, what: str, limit: str, where: Where, unit: str = "") -> ScadError:
        """A ScadError at ``where``: ``what`` exceeded the limit named ``limit``."""
        return ScadError(limit_text(what, limit, getattr(self.limits, limit), unit), *where)

    def out_of_time(self, doing: str, where: Where) -> ScadError:
        """The ScadError of a build that ran out of time while ``doing`` (at ``where``)."""
        return self.error(f"out of time while {doing}", "seconds", where, " s")

    def check_time(self, doing: str, where: Where) -> None:
        """Raise ``out_of_time`` once the deadline has passed."""
        if self.clock() > self.deadline:
            raise self.out_of_time(doing, where)

    def due(self) -> bool:
        """Count a unit of work; True every 256th, when the caller should ``check_time``."""
        self._ticks += 1
        return self._ticks & 255 == 0

    def add_nodes(self, count: int, node: Any, where: Callable[[Any], Where]) -> None:
        """``count`` more CSG nodes, made by ``node`` (located by ``where(node)``, called
        only for the error)."""
        self.nodes += count
        if self.nodes > self.limits.nodes:
            raise self.error("too many CSG nodes", "nodes", where(node))

    def add_triangles(self, count: int, where: Where) -> None:
        """``count`` more triangles in the build (all bodies together)."""
        self.triangles += count
        if self.triangles > self.limits.triangles:
            raise self.error(
                f"the bodies have {self.triangles:,} triangles or more", "triangles", where
            )

    def stack_bytes(self) -> int:
        """C stack for work nested as deeply as the limits allow (see ``run_deep``): 16 KiB
        a level (the parser needs under 6), at most ``MAX_STACK_BYTES``."""
        wanted = (64 << 20) + (self.limits.depth + self.limits.calls) * (16 << 10)
        return min(wanted, MAX_STACK_BYTES)

    def recursion_limit(self) -> int:
        """Python frames for work nested as deeply as the limits allow."""
        return max(100_000, 120 * (self.limits.depth + self.limits.calls))


_deep = threading.local()


def run_deep(budget: Budget, work: Callable[[], T]) -> T:
    """``work()`` on a thread with a C stack and Python recursion limit sized by ``budget``.

    Runs ``work`` directly when already on such a thread. Returns its result or re-raises
    its exception; the recursion limit is restored afterwards.
    """
    if getattr(_deep, "active", False):
        return work()
    outcome: dict[str, Any] = {}

    def target() -> None:
        _deep.active = True
        try:
            outcome["value"] = work()
        except BaseException as exc:  # noqa: BLE001 - handed to the calling thread
            outcome["error"] = exc

    old_limit = sys.getrecursionlimit()
    old_stack = threading.stack_size()
    sys.setrecursionlimit(max(old_limit, budget.recursion_limit()))
    try:
        threading.stack_size(budget.stack_bytes())
        thread = threading.Thread(target=target, name="scad-deep", daemon=True)
        thread.start()
    except (RuntimeError, ValueError, MemoryError) as exc:
        sys.setrecursionlimit(old_limit)
        mib = budget.stack_bytes() >> 20
        raise InputError(
            f"cannot start the interpreter's thread with a {mib:,} MiB stack ({exc}); "
            f"lower {ENV['depth']} or {ENV['calls']}"
        ) from None
    finally:
        threading.stack_size(old_stack)
    try:
        thread.join()
    finally:
        sys.setrecursionlimit(old_limit)
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]
