"""The shared search core of every planner variant: two trees, extension, lazy certification.

``Search`` holds the start tree (0) and the goal tree (1), their nearest-neighbour
indices, the motion validator and the optional parts (projection cells, the workspace
guide, escape chains); a variant (``planner.variants``) drives it one iteration at a time
and ``planner.rrt.solve`` runs the loop. Edge policy ``"lazy"``: tree edges are checked
discretely at ``resolution`` while growing; when a start-to-goal path appears
(``found``), each of its edges not yet certified is certified; a failing edge is removed
(its subtree dies) and planning goes on. Edge policy ``"certified"``: every edge is
certified when it is added. Either way an accepted path is certified edge by edge.

The time limit (``opts.time_limit``, from ``started``) covers the certification too: once
it has passed, ``connect`` stops extending, a certified check in progress stops (its
``deadline``) and a found path's certification stops: the path is not accepted and no
edge is removed for it. A run ends within one extension (or one stage of the workspace
guide's construction, which stops at the deadline: ``WorkspaceGuide.build``) of its limit.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from geometry.pose import quat_to_matrix
from planner.escape import escape_chain, escape_directions
from planner.graph import Tree
from planner.guide import PROBE_CELLS, WorkspaceGuide
from planner.motion import MotionValidator
from planner.nn import NearestNeighbors
from planner.options import PlannerOptions
from planner.passage import bridge, passage_pose, principal_axes
from planner.projection import CellGrid
from planner.se3 import SE3Space
from planner.steer import steer
from planner.validity import CertifyOptions, WorldLike
from planner.variants import ADVANCED, REACHED, TRAPPED

__all__ = ["Search", "SPAN_CANDIDATES", "SAMPLE_BATCH"]

#: pre-shortening tries every later vertex up to this many, else a geometric thinning
SPAN_CANDIDATES = 12
#: uniform samples drawn per vectorised call (15 us one at a time, 0.25 us each in a batch)
SAMPLE_BATCH = 256


class Search:
    """The shared machinery of every variant: trees, indices, extension, lazy certification
    (it implements ``planner.variants.Core``).

    ``certify`` options go to every certified check (``world.motion_is_free``); the clock
    starts at construction (``started``), for the time to the first path.
    """

    def __init__(
        self,
        world: WorldLike,
        space: SE3Space,
        start: NDArray[np.float64],
        goal: NDArray[np.float64],
        opts: PlannerOptions,
        certify: CertifyOptions | None = None,
        started: float | None = None,
    ) -> None:
        self.world = world
        self.space = space
        self.opts = opts
        self.rng = np.random.default_rng(opts.seed)
        self.started = time.perf_counter() if started is None else started
        #: the time limit's end (``time.perf_counter`` seconds); certified checks stop there
        self.deadline = self.started + opts.time_limit
        certify = replace(certify or CertifyOptions(), deadline=self.deadline)
        self.motion = MotionValidator(world, space, opts.resolution, certify)
        self.trees = [Tree(start, space.center(start)), Tree(goal, space.center(goal))]
        self.goal = goal
        self.goal_center = space.center(goal)
        self.active = 0
        #: seconds to the first start-to-goal path, its poses, and the accepted path
        self.time_to_path: float | None = None
        self.first_raw_path: NDArray[np.float64] | None = None
        self.path: NDArray[np.float64] | None = None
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
        self._early: bool | None = None  # guided iterations before guide_after (a detour)
        self.guided_from = 0  # the first iteration with guided iterations on (0: none)

    def out_of_time(self) -> bool:
        """True once the time limit has passed (``deadline``)."""
        return time.perf_counter() > self.deadline

    def guide(self) -> WorkspaceGuide | None:
        """The workspace guide, built on first use; None when the world has no triangles
        to build it from or the route has no narrow part."""
        if self._guide is None:
            args = self._guide_inputs()
            g = None
            if args is not None:
                # past the deadline: no guide (the run is over)
                g = WorkspaceGuide.build(*args, deadline=self.deadline)
                self._axes = principal_axes(self.world.moving_mesh.vertices, self.space.ref)
            self._guide = g if g is not None else False
        return self._guide or None

    def _guide_inputs(self) -> tuple[Any, ...] | None:
        """``WorkspaceGuide.build``'s arguments (obstacle triangles, bounds, the roots'
        reference points, body radius, bench height), or None when the world has no
        triangles or no moving mesh."""
        tris = getattr(self.world, "obstacle_triangles", None)
        if tris is None or getattr(self.world, "moving_mesh", None) is None:
            return None
        t0, t1 = self.trees
        sp = self.space
        bench_z = getattr(self.world, "bench_z", None)
        return (tris(), sp.lo, sp.hi, t0.centers[0], t1.centers[0], sp.radius, bench_z)

    def has_guide(self) -> bool:
        """True when the workspace guide exists (built on first call)."""
        return self.guide() is not None

    def guided(self, it: int) -> bool:
        """True when guided iterations are on at iteration ``it``: past ``guide_after``, or
        past ``guide_early_after`` when the route is a detour of at least ``guide_detour``
        (a maze, where uniform sampling rarely finds the way); False without a guide.

        Past ``guide_early_after`` the detour is first read on a coarse grid (a few ms:
        ``PROBE_CELLS`` voxels), so a straight problem that needs no guide does
        not pay for one; when that grid sees no route (a passage narrower than its
        voxels), the guide is built and its own route decides. The first iteration it is
        True at is kept as ``guided_from`` (plan.json's counts)."""
        on = self._guided(it)
        if on and not self.guided_from:
            self.guided_from = it
        return on

    def _guided(self, it: int) -> bool:
        """``guided`` without the bookkeeping."""
        o = self.opts
        if it <= min(o.guide_after, o.guide_early_after):
            return False
        if it > o.guide_after:
            return self.has_guide()
        if self._early is None:
            args = self._guide_inputs()
            coarse = None
            if args is not None:
                coarse = WorkspaceGuide.build(
                    *args, max_cells=PROBE_CELLS, finer=False, deadline=self.deadline
                )
            detour = None if coarse is None else coarse.detour
            if detour is None:
                g = self.guide()
                detour = 0.0 if g is None else g.detour
            self._early = detour >= o.guide_detour
        return self._early and self.has_guide()

    def can_explore(self) -> bool:
        """True when projection cells are kept (``explore_fraction`` > 0)."""
        return self.grids is not None

    def found(self, pairs: list[tuple[int, int]]) -> bool:
        """A start-to-goal path of (tree, vertex) pairs: certify it (``certify_path``);
        True when it is accepted as ``path``. The first one found is kept as
        ``first_raw_path`` with its time ``time_to_path``. A path whose certification ends
        after the time limit is not accepted."""
        self.paths_found += 1
        if self.time_to_path is None:
            self.time_to_path = time.perf_counter() - self.started
            self.first_raw_path = self.poses_of(pairs)
        certified = self.certify_path(pairs)
        if certified is None or self.out_of_time():
            return False
        self.path = certified
        return True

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
        i = self._add(k, new, newc, i_near)  # fresh arrays from steer, copied into the tree
        return (REACHED if reached else ADVANCED), i

    def connect(
        self, k: int, target: NDArray[np.float64], tc: NDArray[np.float64]
    ) -> tuple[int, int]:
        """Extend tree k toward ``target`` (centre ``tc``) until it is reached or blocked, or
        the time limit has passed (then ADVANCED)."""
        status, last = ADVANCED, -1
        while status == ADVANCED and not self.out_of_time():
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
        """Certify a tree edge (parent -> child); on failure remove it (its subtree dies),
        unless the check stopped at the time limit."""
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
        if self.out_of_time():  # stopped by the time limit, not refuted: the edge stays
            return False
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
        the tree edges, which are certified without a budget. None, with no edge removed,
        when the time limit passes before the path is certified."""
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
        if self.out_of_time():
            return None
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
            "guided_from": self.guided_from,
            "certify_time_ms": int(round(1000 * m.certify_time_s)),
        }
