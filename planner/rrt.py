"""RRT-Connect (default) and plain RRT with goal bias over the planner's parts.

Both grow trees of poses (``planner.graph.Tree``) with exact nearest neighbours
(``planner.nn``), the local controller (``planner.steer``) and a motion validator
(``planner.motion``). Edge policy ``"lazy"``: tree edges are checked discretely at
``resolution`` while growing; when a start-to-goal path appears, each of its edges not yet
certified is certified; a failing edge is removed (its subtree dies) and planning goes on.
Edge policy ``"certified"``: every edge is certified when it is added. Either way a
returned path is certified edge by edge.

Runs are deterministic for a seed: the only clock use is the time limit.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.pose import quat_to_matrix
from planner.escape import escape_chain, escape_directions
from planner.graph import Tree
from planner.guide import WorkspaceGuide
from planner.motion import MotionValidator
from planner.nn import NearestNeighbors
from planner.passage import bridge, passage_pose, principal_axes
from planner.projection import CellGrid
from planner.se3 import SE3Space
from planner.steer import steer
from planner.validity import CertifyOptions, WorldLike

__all__ = ["PlannerOptions", "PlanResult", "Progress", "solve"]

PLANNERS = ("rrtconnect", "rrt")
EDGE_POLICIES = ("lazy", "certified")


@dataclass(frozen=True)
class PlannerOptions:
    """Planner settings (lengths are body-point displacements in mm, times in s).

    ``step_size``: longest tree edge; ``goal_step_size``: the same for RRT-Connect's goal
    tree (None: ``step_size``; the goal tree mostly grows in open space);
    ``resolution``: spacing of the discrete checks;
    ``goal_bias``: share of plain-RRT samples that are the goal; ``edge_policy``: "lazy"
    (discrete while growing, certified when on a solution) or "certified" (every edge);
    ``balance``: RRT-Connect extends the smaller tree (else it alternates);
    ``presmooth``: shorten a found path under the discrete check before certifying it;
    ``span_budget``: query budget of the certified check of such a shortened motion;
    ``edge_budget``: query budget for a tree edge (past it the edge counts as failed);
    ``gaussian_fraction``/``gaussian_sigma``: share and scale (mm) of Gaussian
    obstacle-boundary samples; ``escape``: when no path has been found after
    ``escape_after`` iterations, a root whose clearance is below ``escape_clearance`` mm
    gets straight escape chains (``planner.escape``) of ``escape_step`` mm steps, up to
    ``escape_length`` mm (None: twice the body radius); ``clearance``: every certified
    motion keeps at least this distance (mm) from every obstacle and the bench (0:
    touching-free is enough), applied by the pipeline through the certificate's margin;
    ``guide_fraction``: once ``guide_after`` iterations have passed without a path, this
    share of RRT-Connect's iterations draws a pose in the passage of the workspace route
    (``planner.guide``, ``planner.passage``: up to ``guide_tries`` perturbations when it
    collides), bridges it both ways and connects both trees to the bridge; after every
    ``guide_patience`` such iterations the route's bottleneck is blocked and another route
    is taken (``WorkspaceGuide.reroute``);
    ``explore_fraction``: share of iterations that expand a vertex drawn by KPIECE-style
    projection cells (``planner.projection``, cells of ``explore_cell`` mm, default 1/20 of
    the bounds) toward a pose within ``explore_range`` mm of it (default half the body
    radius).
    """

    planner: str = "rrtconnect"
    step_size: float = 60.0
    goal_step_size: float | None = 200.0
    resolution: float = 8.0
    goal_bias: float = 0.05
    time_limit: float = 60.0
    seed: int = 1
    max_iterations: int = 10_000_000
    edge_policy: str = "lazy"
    gaussian_sigma: float = 30.0
    gaussian_fraction: float = 0.0
    balance: bool = True
    presmooth: bool = True
    span_budget: int = 200
    edge_budget: int = 5000
    escape: bool = True
    escape_after: int = 2000
    escape_clearance: float = 2.0
    escape_step: float = 10.0
    escape_length: float | None = None
    clearance: float = 0.0
    explore_fraction: float = 0.0
    explore_range: float | None = None
    explore_cell: float | None = None
    guide_fraction: float = 0.2
    guide_after: int = 1000
    guide_tries: int = 8
    guide_patience: int = 200

    def __post_init__(self) -> None:
        if self.planner not in PLANNERS:
            raise ValueError(f"planner must be one of {PLANNERS}, got {self.planner!r}")
        if self.edge_policy not in EDGE_POLICIES:
            raise ValueError(
                f"edge_policy must be one of {EDGE_POLICIES}, got {self.edge_policy!r}"
            )
        if self.goal_step_size is not None and not float(self.goal_step_size) > 0:
            raise ValueError(f"goal_step_size must be > 0, got {self.goal_step_size!r}")
        if self.escape_length is not None and not float(self.escape_length) > 0:
            raise ValueError(f"escape_length must be > 0, got {self.escape_length!r}")
        if not float(self.clearance) >= 0:
            raise ValueError(f"clearance must be >= 0, got {self.clearance!r}")
        if not float(self.escape_clearance) >= 0:
            raise ValueError(f"escape_clearance must be >= 0, got {self.escape_clearance!r}")
        for name in ("step_size", "resolution", "time_limit", "gaussian_sigma", "escape_step"):
            if not float(getattr(self, name)) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if not 0.0 <= self.goal_bias <= 1.0:
            raise ValueError(f"goal_bias must be in [0, 1], got {self.goal_bias!r}")
        if not 0.0 <= self.guide_fraction <= 1.0:
            raise ValueError(f"guide_fraction must be in [0, 1], got {self.guide_fraction!r}")
        if self.guide_after < 0 or self.guide_tries < 0:
            raise ValueError("guide_after and guide_tries must be >= 0")
        if self.guide_patience < 1:
            raise ValueError(f"guide_patience must be >= 1, got {self.guide_patience!r}")
        if not 0.0 <= self.explore_fraction <= 1.0:
            raise ValueError(f"explore_fraction must be in [0, 1], got {self.explore_fraction!r}")
        for name in ("explore_range", "explore_cell"):
            v = getattr(self, name)
            if v is not None and not float(v) > 0:
                raise ValueError(f"{name} must be > 0, got {v!r}")
        if not 0.0 <= self.gaussian_fraction <= 1.0:
            raise ValueError(f"gaussian_fraction must be in [0, 1], got {self.gaussian_fraction!r}")
        if self.escape_after < 0:
            raise ValueError(f"escape_after must be >= 0, got {self.escape_after!r}")
        if self.max_iterations < 1:
            raise ValueError(f"max_iterations must be >= 1, got {self.max_iterations!r}")

    def to_json(self) -> dict[str, Any]:
        """Plain-data form for plan.json."""
        return asdict(self)


@dataclass(frozen=True)
class Progress:
    """A snapshot handed to the progress callback."""

    iterations: int
    start_tree: int
    goal_tree: int
    checks: int
    certify_calls: int
    elapsed_s: float


@dataclass
class PlanResult:
    """What a planner run produced. ``path`` is certified edge by edge when ``solved``."""

    solved: bool
    path: NDArray[np.float64] | None
    start_tree: Tree
    goal_tree: Tree
    iterations: int
    time_to_path_s: float | None
    time_to_certified_s: float | None
    elapsed_s: float
    counts: dict[str, int] = field(default_factory=dict)
    min_clearance_mm: float = float("inf")
    first_raw_path: NDArray[np.float64] | None = None


TRAPPED, ADVANCED, REACHED = 0, 1, 2
#: pre-shortening tries every later vertex up to this many, else a geometric thinning
SPAN_CANDIDATES = 12
#: uniform samples drawn per vectorised call (15 us one at a time, 0.25 us each in a batch)
SAMPLE_BATCH = 256


class _Search:
    """The shared machinery of both planners: trees, indices, extension, lazy certification."""

    def __init__(
        self,
        world: WorldLike,
        space: SE3Space,
        start: NDArray[np.float64],
        goal: NDArray[np.float64],
        opts: PlannerOptions,
        certify: CertifyOptions | None = None,
    ) -> None:
        self.world = world
        self.space = space
        self.opts = opts
        self.rng = np.random.default_rng(opts.seed)
        self.motion = MotionValidator(world, space, opts.resolution, certify or CertifyOptions())
        self.trees = [Tree(start, space.center(start)), Tree(goal, space.center(goal))]
        self.nns = [NearestNeighbors(space.radius), NearestNeighbors(space.radius)]
        for t, nn in zip(self.trees, self.nns, strict=True):
            nn.add(0, t.centers[0], t.poses[0][3:7])
        self.edges_removed = 0
        self.vertices_removed = 0
        self.escape_vertices = 0
        self.certified_edges = 0
        self.paths_found = 0
        self.span_rejections = 0
        gs = opts.goal_step_size if opts.goal_step_size is not None else opts.step_size
        self.steps = (opts.step_size, gs)
        # uniform samples are drawn SAMPLE_BATCH at a time (one vectorised call)
        self._samples = np.empty((0, 7))
        self._sample_centers = np.empty((0, 3))
        self._next_sample = 0
        # --- projection cells (planner.projection): KPIECE-style local expansion ---
        self.grids: list[CellGrid] | None = None
        if opts.explore_fraction > 0:
            extent = float(np.max(space.hi - space.lo))
            cell = opts.explore_cell if opts.explore_cell is not None else extent / 20.0
            self.explore_range = (
                opts.explore_range if opts.explore_range is not None else 0.5 * space.radius
            )
            self.grids = [CellGrid(cell), CellGrid(cell)]
            for t, g in zip(self.trees, self.grids, strict=True):
                g.add(0, t.centers[0])
        self.explorations = 0
        # --- workspace guide (planner.guide, planner.passage): bridges through passages ---
        self._guide: WorkspaceGuide | None | bool = None  # None: not built yet; False: none
        self._axes: NDArray[np.float64] | None = None
        self.bridges = 0
        self.bridge_vertices = 0
        self.passage_poses = 0
        self.thread_calls = 0
        self.reroutes = 0

    def guide(self) -> WorkspaceGuide | None:
        """The workspace guide, built on first use; None when the world has no triangles
        to build it from or the route has no narrow part."""
        if self._guide is None:
            tris = getattr(self.world, "obstacle_triangles", None)
            mesh = getattr(self.world, "moving_mesh", None)
            g = None
            if tris is not None and mesh is not None:
                t0, t1 = self.trees
                g = WorkspaceGuide.build(
                    tris(),
                    self.space.lo,
                    self.space.hi,
                    t0.centers[0],
                    t1.centers[0],
                    self.space.radius,
                    getattr(self.world, "bench_z", None),
                )
                self._axes = principal_axes(mesh.vertices, self.space.ref)
            self._guide = g if g is not None else False
        return self._guide or None

    def thread(self) -> list[tuple[int, int]] | None:
        """Find a free pose in the guide's passage, bridge it both ways and connect the
        trees to the bridge's ends (the start tree to the end toward the start, the goal
        tree to the other); the (tree, vertex) path when both trees joined."""
        g = self.guide()
        if g is None:
            return None
        self.thread_calls += 1
        if self.thread_calls % self.opts.guide_patience == 0:
            nxt = g.reroute()
            self.reroutes += 1
            if nxt is not None:
                self._guide = g = nxt
        assert self._axes is not None
        sp = self.space

        def free(p: NDArray[np.float64]) -> bool:
            self.motion.discrete_checks += 1
            return bool(self.world.is_free(p))

        found = passage_pose(sp, self.rng, g, self._axes, free, self.opts.guide_tries)
        if found is None:
            return None
        self.passage_poses += 1
        pose, tangent = found
        chain = bridge(sp, pose, tangent, g.pitch, 2.0 * sp.radius, self._motion_ok)
        # the route runs from the start to the goal: the start tree meets the bridge's
        # back end, the goal tree its front end
        for k, ordered in ((0, chain), (1, chain[::-1])):
            status, j = self.connect(k, ordered[0], sp.center(ordered[0]))
            if status != REACHED:
                continue
            self.bridges += 1
            for q in ordered[1:]:
                j = self._add(k, q, sp.center(q), j)
                self.bridge_vertices += 1
            status2, j2 = self.connect(1 - k, ordered[-1], sp.center(ordered[-1]))
            if status2 != REACHED:
                return None
            return self.path_indices(j, j2) if k == 0 else self.path_indices(j2, j)
        return None

    def explore(self, k: int) -> tuple[int, int]:
        """Expand tree k from a vertex drawn by its projection cells toward a random pose
        near it (``planner.projection``); the cell learns whether the expansion grew."""
        assert self.grids is not None
        tree = self.trees[k]
        sel = self.grids[k].select(self.rng, tree.alive)
        if sel is None:
            return TRAPPED, -1
        cell, i = sel
        self.explorations += 1
        target = self.space.sample_near(self.rng, tree.poses[i], self.explore_range)
        status, j = self.extend(k, target, self.space.center(target), i_near=i)
        self.grids[k].feedback(cell, j >= 0)
        return status, j

    def add_escape_chains(self, k: int) -> None:
        """Seed tree k with straight escape chains when its root is tight (see
        ``planner.escape``); the tightness test is one threshold query."""
        o = self.opts
        root = self.trees[k].poses[0]
        if self.world.is_clear_by(root, o.escape_clearance):
            return
        body = getattr(getattr(self.world, "moving_mesh", None), "vertices", None)
        length = o.escape_length if o.escape_length is not None else 2.0 * self.space.radius
        for d in escape_directions(quat_to_matrix(root[3:7]), body):
            parent = 0
            chain = escape_chain(self.space, root, d, o.escape_step, length, self._motion_ok)
            for pose in chain:
                parent = self._add(k, pose, self.space.center(pose), parent)
                self.escape_vertices += 1

    # -- sampling ---------------------------------------------------------------------

    def sample(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """A random pose and its centre: uniform, or (``gaussian_fraction``) a Gaussian
        obstacle-boundary sample."""
        o = self.opts
        if o.gaussian_fraction > 0 and self.rng.random() < o.gaussian_fraction:
            for _ in range(20):
                a = self.space.sample_uniform(self.rng)
                b = self.space.sample_near(self.rng, a, o.gaussian_sigma)
                fa = self.world.is_free(a)
                fb = self.world.is_free(b)
                self.motion.discrete_checks += 2
                if fa != fb:
                    p = a if fa else b
                    return p, self.space.center(p)
        if self._next_sample == len(self._samples):
            self._samples = self.space.sample_uniform(self.rng, SAMPLE_BATCH)
            self._sample_centers = self.space.center(self._samples)
            self._next_sample = 0
        i = self._next_sample
        self._next_sample += 1
        return self._samples[i], self._sample_centers[i]

    # -- growth -----------------------------------------------------------------------

    def _edge_ok(
        self,
        a: NDArray[np.float64],
        b: NDArray[np.float64],
        d: float,
        ca: NDArray[np.float64],
        cb: NDArray[np.float64],
    ) -> bool:
        if not self.motion.discrete(a, b, d, ca, cb):
            return False
        if self.opts.edge_policy == "certified":
            if not self.motion.certify(a, b).free:
                return False
            self.certified_edges += 1
        return True

    def _motion_ok(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
        """The edge check of the edge policy for a -> b (metric and centres computed here)."""
        sp = self.space
        ca, cb = sp.center(a), sp.center(b)
        return self._edge_ok(a, b, sp.distance(a, b, ca, cb), ca, cb)

    def _add(self, k: int, pose: NDArray[np.float64], c: NDArray[np.float64], parent: int) -> int:
        i = self.trees[k].add(pose, c, parent, certified=self.opts.edge_policy == "certified")
        self.nns[k].add(i, c, pose[3:7])
        if self.grids is not None:
            self.grids[k].add(i, c)
        return i

    def extend(
        self,
        k: int,
        target: NDArray[np.float64],
        tc: NDArray[np.float64],
        i_near: int | None = None,
    ) -> tuple[int, int]:
        """One step of tree k toward ``target`` (centre ``tc``) from its nearest vertex (or
        from ``i_near``): ``(status, new vertex or -1)``."""
        tree = self.trees[k]
        if i_near is None:
            i_near, d = self.nns[k].nearest(tc, target[3:7])
        else:
            d = self.space.distance(tree.poses[i_near], target, tree.centers[i_near], tc)
        if d < 1e-9:
            return REACHED, i_near
        near = tree.poses[i_near]
        nc = tree.centers[i_near]
        step = self.steps[k]
        new, newc, reached, dd = steer(self.space, near, target, step, d, nc, tc)
        if not self._edge_ok(near, new, dd, nc, newc):
            return TRAPPED, -1
        i = self._add(k, np.array(new), np.array(newc), i_near)
        return (REACHED if reached else ADVANCED), i

    def connect(
        self, k: int, target: NDArray[np.float64], tc: NDArray[np.float64]
    ) -> tuple[int, int]:
        """Extend tree k toward ``target`` (centre ``tc``) until it is reached or blocked."""
        status, last = ADVANCED, -1
        while status == ADVANCED:
            status, i = self.extend(k, target, tc)
            if i >= 0:
                last = i
        return status, last

    # -- paths ------------------------------------------------------------------------

    def path_indices(self, i_start: int, i_goal: int) -> list[tuple[int, int]]:
        """(tree, vertex) pairs from the start root to the goal root through the join."""
        a = [(0, i) for i in reversed(self.trees[0].path_to_root(i_start))]
        b = [(1, i) for i in self.trees[1].path_to_root(i_goal)]
        return a + b

    def poses_of(self, pairs: list[tuple[int, int]]) -> NDArray[np.float64]:
        """Poses of (tree, vertex) pairs, dropping the duplicated join pose."""
        out = [self.trees[t].poses[i] for t, i in pairs]
        keep = [out[0]]
        for p in out[1:]:
            if not np.array_equal(p, keep[-1]):
                keep.append(p)
        return np.array(keep)

    def edges_of(
        self, pairs: list[tuple[int, int]]
    ) -> tuple[NDArray[np.float64], list[tuple[int, int]]]:
        """Path poses (K+1, 7) and its K tree edges as (tree, child vertex), join skipped."""
        poses = [self.trees[pairs[0][0]].poses[pairs[0][1]]]
        edges: list[tuple[int, int]] = []
        for (t1, i1), (t2, i2) in zip(pairs, pairs[1:], strict=False):
            if t1 != t2:
                continue  # the join: both trees hold the same pose
            edges.append((t1, i2 if t1 == 0 else i1))
            poses.append(self.trees[t2].poses[i2])
        return np.array(poses), edges

    def certify_edge(self, t: int, child: int) -> bool:
        """Certify a tree edge (parent -> child); on failure remove it (its subtree dies)."""
        tree = self.trees[t]
        if tree.is_certified(child):
            return True
        res = self.motion.certify(
            tree.poses[int(tree.parents[child])], tree.poses[child], self.opts.edge_budget
        )
        if res.free:
            tree.mark_certified(child)
            self.certified_edges += 1
            return True
        self.edges_removed += 1
        self.vertices_removed += tree.remove_edge(child)
        self.nns[t].remove_where(tree.alive)
        return False

    def greedy_spans(self, poses: NDArray[np.float64]) -> list[tuple[int, int]]:
        """Cover the path by spans (i, j): from i, the farthest j whose direct motion passes
        the discrete check (j = i + 1 always qualifies: a tree edge). Past
        ``SPAN_CANDIDATES`` candidates j (i + 1 .. n, the farther first) they are thinned
        to n, then halving distances from i: a long path costs O(n log n) checks, not
        O(n^2)."""
        spans = []
        i, n = 0, len(poses) - 1
        while i < n:
            cands = list(range(n, i + 1, -1))
            if len(cands) > SPAN_CANDIDATES:
                cands = sorted(
                    {n} | {i + 1 + (n - i - 1) // 2**m for m in range(1, 16)}, reverse=True
                )
            j = next(
                (
                    j
                    for j in cands
                    if j > i + 1 and self.motion.discrete(poses[i], poses[j], end_known_free=True)
                ),
                i + 1,
            )
            spans.append((i, j))
            i = j
        return spans

    def certify_path(self, pairs: list[tuple[int, int]]) -> NDArray[np.float64] | None:
        """The certified path for a discrete start-to-goal path, or None after removing a
        failing tree edge. With ``presmooth`` the path is first shortened greedily under the
        discrete check; a direct motion that fails its certification (or its query budget:
        motions grazing an obstacle are slow to prove) is split at its middle vertex, down to
        the tree edges, which are certified without a budget."""
        poses, edges = self.edges_of(pairs)
        spans = (
            self.greedy_spans(poses)
            if self.opts.presmooth
            else [(i, i + 1) for i in range(len(edges))]
        )
        out = [poses[0]]
        for i, j in spans:
            part = self._certify_span(poses, edges, i, j, direct_checked=True)
            if part is None:
                return None
            out.extend(part)
        return np.array(out)

    def _certify_span(
        self,
        poses: NDArray[np.float64],
        edges: list[tuple[int, int]],
        i: int,
        j: int,
        direct_checked: bool = False,
    ) -> list[NDArray[np.float64]] | None:
        if j == i + 1:
            return [poses[j]] if self.certify_edge(*edges[i]) else None
        if direct_checked or self.motion.discrete(poses[i], poses[j], end_known_free=True):
            if self.motion.certify(poses[i], poses[j], self.opts.span_budget).free:
                self.certified_edges += 1
                return [poses[j]]
            self.span_rejections += 1
        m = (i + j) // 2
        left = self._certify_span(poses, edges, i, m)
        if left is None:
            return None
        right = self._certify_span(poses, edges, m, j)
        return None if right is None else left + right

    def counts(self, iterations: int) -> dict[str, int]:
        """Counters for plan.json."""
        m = self.motion
        return {
            "iterations": iterations,
            "start_tree_vertices": self.trees[0].n_alive(),
            "goal_tree_vertices": self.trees[1].n_alive(),
            "discrete_checks": m.discrete_checks,
            "certify_calls": m.certify_calls,
            "certify_failures": m.certify_failures,
            "clearance_queries": m.certify_distance_queries,
            "certified_edges": self.certified_edges,
            "edges_removed": self.edges_removed,
            "vertices_removed": self.vertices_removed,
            "paths_found": self.paths_found,
            "span_rejections": self.span_rejections,
            "escape_vertices": self.escape_vertices,
            "explorations": self.explorations,
            "passage_poses": self.passage_poses,
            "bridges": self.bridges,
            "bridge_vertices": self.bridge_vertices,
            "reroutes": self.reroutes,
            "certify_time_ms": int(round(1000 * m.certify_time_s)),
        }


def solve(
    world: WorldLike,
    space: SE3Space,
    start: ArrayLike,
    goal: ArrayLike,
    opts: PlannerOptions,
    progress: Callable[[Progress], None] | None = None,
    progress_every: int = 25,
    certify: CertifyOptions | None = None,
    *,
    certify_kwargs: Mapping[str, Any] | None = None,
) -> PlanResult:
    """Plan from ``start`` to ``goal`` (both free poses) with ``opts.planner``.

    Stops at the first certified path, at ``opts.max_iterations`` or at ``opts.time_limit``
    seconds. ``progress`` is called every ``progress_every`` iterations. ``certify`` holds
    the options of every certified check (e.g. ``CertifyOptions.after_discrete``);
    ``certify_kwargs`` is the same as a plain mapping, for callers not yet moved to it.
    """
    if certify_kwargs is not None:
        if certify is not None:
            raise TypeError("give certify or certify_kwargs, not both")
        certify = CertifyOptions(**certify_kwargs)
    start = np.asarray(start, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    t0 = time.perf_counter()
    s = _Search(world, space, start, goal, opts, certify)
    goal_c = space.center(goal)
    t_path: float | None = None
    first_raw: NDArray[np.float64] | None = None
    path: NDArray[np.float64] | None = None
    it = 0
    k = 0

    def _found(pairs: list[tuple[int, int]]) -> bool:
        nonlocal t_path, first_raw, path
        s.paths_found += 1
        if t_path is None:
            t_path = time.perf_counter() - t0
            first_raw = s.poses_of(pairs)
        certified = s.certify_path(pairs)
        if certified is not None:
            path = certified
            return True
        return False

    while it < opts.max_iterations:
        if time.perf_counter() - t0 > opts.time_limit:
            break
        it += 1
        if opts.escape and it == opts.escape_after + 1:
            # a tight start (or goal) that random sampling has not got out of yet
            for kk in (0, 1):
                s.add_escape_chains(kk)
        if progress is not None and it % progress_every == 0:
            m = s.motion
            progress(
                Progress(
                    it,
                    len(s.trees[0]),
                    len(s.trees[1]),
                    m.discrete_checks,
                    m.certify_calls,
                    time.perf_counter() - t0,
                )
            )
        if opts.planner == "rrtconnect":
            if opts.balance:
                k = 0 if len(s.trees[0]) <= len(s.trees[1]) else 1
            if (
                opts.guide_fraction > 0
                and it > opts.guide_after
                and s.guide() is not None
                and s.rng.random() < opts.guide_fraction
            ):
                pairs = s.thread()
                if pairs is not None and _found(pairs):
                    break
                continue
            if s.grids is not None and s.rng.random() < opts.explore_fraction:
                status, i_new = s.explore(k)
            else:
                target, tc = s.sample()
                status, i_new = s.extend(k, target, tc)
            if status != TRAPPED:
                q_new = s.trees[k].poses[i_new]
                status2, j = s.connect(1 - k, q_new, s.trees[k].centers[i_new])
                if status2 == REACHED:
                    i_s, i_g = (i_new, j) if k == 0 else (j, i_new)
                    if _found(s.path_indices(i_s, i_g)):
                        break
            k = 1 - k
        else:
            to_goal = s.rng.random() < opts.goal_bias
            target, tc = (goal, goal_c) if to_goal else s.sample()
            status, i_new = s.extend(0, target, tc)
            if to_goal and status == REACHED and np.array_equal(s.trees[0].poses[i_new], goal):
                if _found(s.path_indices(i_new, 0)):
                    break
    elapsed = time.perf_counter() - t0
    solved = path is not None
    return PlanResult(
        solved=solved,
        path=path,
        start_tree=s.trees[0],
        goal_tree=s.trees[1],
        iterations=it,
        time_to_path_s=t_path,
        time_to_certified_s=elapsed if solved else None,
        elapsed_s=elapsed,
        counts=s.counts(it),
        min_clearance_mm=s.motion.min_clearance,
        first_raw_path=first_raw,
    )
