"""The planner variants: one function each over the shared search core, one table.

A variant is one iteration of a search loop: ``step(core, iteration)`` grows the trees
once (through the core's ``sample``, ``extend``, ``connect``, ...) and returns True when
the core has accepted a certified path (``core.found``). ``planner.rrt.solve`` runs the
loop (time limit, iteration limit, escape chains, progress) and calls the step of
``VARIANTS[opts.planner]``; the ``planner`` option's check reads this table, so a new
variant is one function and one entry in ``VARIANTS``.

This module sits below the options and the core (``planner.options`` reads the table,
``planner.search.Search`` implements :class:`Core`), so it imports neither.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from planner.graph import Tree

__all__ = ["TRAPPED", "ADVANCED", "REACHED", "Core", "Variant", "VARIANTS", "variant_names"]

Array = NDArray[np.float64]
#: what an extension did: blocked at once, moved toward the target, reached it
TRAPPED, ADVANCED, REACHED = 0, 1, 2


class Settings(Protocol):
    """The planner options a variant reads (``planner.options.PlannerOptions``)."""

    @property
    def balance(self) -> bool: ...
    @property
    def goal_bias(self) -> float: ...
    @property
    def guide_fraction(self) -> float: ...
    @property
    def guide_after(self) -> int: ...
    @property
    def explore_fraction(self) -> float: ...


class Core(Protocol):
    """The shared search core a variant drives (``planner.search.Search``).

    Tree 0 grows from the start, tree 1 from the goal; vertices are indices into a tree.
    """

    opts: Settings
    rng: np.random.Generator
    trees: list[Tree]
    #: the goal pose and its reference point
    goal: Array
    goal_center: Array
    #: the tree RRT-Connect extends next
    active: int

    def sample(self) -> tuple[Array, Array]:
        """A random pose and its reference point."""
        ...

    def extend(self, k: int, target: Array, tc: Array) -> tuple[int, int]:
        """One step of tree k toward ``target``: (TRAPPED/ADVANCED/REACHED, vertex or -1)."""
        ...

    def connect(self, k: int, target: Array, tc: Array) -> tuple[int, int]:
        """Extend tree k toward ``target`` until reached or blocked: (status, last vertex)."""
        ...

    def can_explore(self) -> bool:
        """True when projection cells are kept (``explore_fraction`` > 0)."""
        ...

    def explore(self, k: int) -> tuple[int, int]:
        """Expand tree k from a vertex its projection cells pick: (status, vertex or -1)."""
        ...

    def guided(self, it: int) -> bool:
        """True when guided iterations are on at iteration ``it`` and a guide exists: past
        ``guide_after``, or past ``guide_early_after`` when its route is a detour of at
        least ``guide_detour`` (read on a coarse grid on the first call past that)."""
        ...

    def thread(self) -> list[tuple[int, int]] | None:
        """Bridge a pose in the guide's passage and join both trees to it: the path's
        (tree, vertex) pairs, or None."""
        ...

    def path_indices(self, i_start: int, i_goal: int) -> list[tuple[int, int]]:
        """(tree, vertex) pairs from the start root through the join to the goal root."""
        ...

    def found(self, pairs: list[tuple[int, int]]) -> bool:
        """Certify a start-to-goal path; True when it is accepted (the search ends)."""
        ...


def rrt_connect(s: Core, it: int) -> bool:
    """RRT-Connect (Kuffner and LaValle): extend one tree toward a sample (or, when the
    guide is on, thread a passage pose; or expand a projection cell), then connect the other
    tree to the new vertex; the trees take turns (``balance``: the smaller one grows)."""
    o = s.opts
    if o.balance:
        s.active = 0 if len(s.trees[0]) <= len(s.trees[1]) else 1
    k = s.active
    if o.guide_fraction > 0 and s.guided(it) and s.rng.random() < o.guide_fraction:
        pairs = s.thread()
        return pairs is not None and s.found(pairs)
    if s.can_explore() and s.rng.random() < o.explore_fraction:
        status, i_new = s.explore(k)
    else:
        target, tc = s.sample()
        status, i_new = s.extend(k, target, tc)
    if status != TRAPPED:
        q_new = s.trees[k].poses[i_new]
        status2, j = s.connect(1 - k, q_new, s.trees[k].centers[i_new])
        if status2 == REACHED:
            i_s, i_g = (i_new, j) if k == 0 else (j, i_new)
            if s.found(s.path_indices(i_s, i_g)):
                return True
    s.active = 1 - k
    return False


def rrt(s: Core, it: int) -> bool:
    """Plain RRT with goal bias: the start tree grows toward a sample, or (``goal_bias``)
    toward the goal, which it must reach exactly."""
    to_goal = s.rng.random() < s.opts.goal_bias
    target, tc = (s.goal, s.goal_center) if to_goal else s.sample()
    status, i_new = s.extend(0, target, tc)
    if to_goal and status == REACHED and np.array_equal(s.trees[0].poses[i_new], s.goal):
        return s.found(s.path_indices(i_new, 0))
    return False


@dataclass(frozen=True)
class Variant:
    """A planner variant: its step function and a one-line description."""

    step: Callable[[Core, int], bool]
    summary: str


#: every planner variant by its ``planner.planner`` name (the first is the default)
VARIANTS: dict[str, Variant] = {
    "rrtconnect": Variant(rrt_connect, "RRT-Connect, two trees (default)"),
    "rrt": Variant(rrt, "plain RRT with goal bias, one tree"),
}


def variant_names() -> tuple[str, ...]:
    """The registered variant names, in table order."""
    return tuple(VARIANTS)
