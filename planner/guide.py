"""A workspace guide: the route the body's reference point must take, and its narrow parts.

A disassembly or puzzle passage is usually a hole, a slot or a bore in the workspace, and
the body's reference point has to pass through it. ``WorkspaceGuide.build`` finds such
places without looking at the body's orientation:

* the obstacle surfaces (and the workbench half-space) are marked in a voxel grid over the
  bounds grown by the body radius (points at most a voxel apart on every triangle);
* a Euclidean distance transform gives each voxel's distance to the nearest marked voxel;
* Dijkstra's shortest path from the start's to the goal's reference point through voxels
  at least 1.5 voxels from a marked one (else through any unmarked voxel), each step
  costing its length times ``1 + radius / distance`` (the route keeps to the middle of
  holes and gaps);
* the route's *narrow* voxels are those closer to a surface than the body radius: there
  the body cannot turn freely, which is where uniform sampling fails.

``sample`` draws a point on the narrow part of the route (the narrower, the likelier) and
the route's direction there; ``reroute`` blocks the route's bottleneck and finds another
(for a hole the body cannot pass, or one closed by something only the certificate sees).
It is only guidance for sampling: nothing here proves any pose free. Deterministic (no
randomness in ``build``).

Deadline. ``build``, ``on_grid`` and ``reroute`` take an optional ``deadline`` (a
``time.perf_counter()`` value: the planner's time limit), checked between the stages and
in the loops of each (per group of triangles marked, per axis of the distances, between
the steps of the route's graph); past it they stop and return None, as when there is no
guide. Nothing waits longer than one stage's step (about 0.1 s for OMPL.app's bugtrap, the
largest of the OMPL.app problems: its finer grid holds 1.2 million voxels). A guide built
before its deadline is the same bit for bit as one built without.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

__all__ = ["DistanceGrid", "WorkspaceGuide", "mark_surfaces"]

Array = NDArray[np.float64]

#: largest number of voxels of a guide grid (memory and build time stay bounded)
MAX_CELLS = 150_000
#: the route keeps this many voxel sides from every marked voxel (tried in turn)
MIN_CLEARANCE_FACTORS = (1.5, 1.0)
#: when the grid finds no route, one more try with this many times the voxels
FINE_FACTOR = 8
#: voxels of the coarse grid that tells whether the route is a detour (``Search.guided``)
PROBE_CELLS = MAX_CELLS // 8


class _Expired(Exception):
    """The deadline passed during a build (``build`` and ``on_grid`` return None)."""


def _check(deadline: float | None) -> None:
    """Raise ``_Expired`` once ``time.perf_counter()`` is past ``deadline`` (None: never)."""
    if deadline is not None and time.perf_counter() > deadline:
        raise _Expired


def mark_surfaces(
    triangles: Array,
    lo: Array,
    pitch: float,
    shape: tuple[int, int, int],
    deadline: float | None = None,
) -> NDArray[np.bool_]:
    """Boolean grid (``shape``) of voxels (origin ``lo``, side ``pitch`` mm) touched by
    any of the (T, 3, 3) triangles, sampled at most ``pitch`` apart (triangles of the
    same subdivision count are sampled together).

    A triangle of longest edge ``L`` is sampled at ``p0 + (i/n (p1 - p0) + j/n (p2 - p0))``
    (``i + j <= n``, ``n = ceil(L / pitch)``) and the voxel ``floor((p - lo) / pitch)`` of
    each sample is marked. Each axis is computed on its own, in place, and samples outside
    the grid land in a one-voxel border (clamped there) cut off at the end, so one flat
    write marks them all without a bounds test. Non-finite triangles mark nothing.
    ``_Expired`` once past ``deadline`` (checked per chunk of samples)."""
    nx, ny, nz = shape
    padded = np.zeros((nx + 2) * (ny + 2) * (nz + 2), dtype=bool)
    tris = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    tris = tris[np.isfinite(tris).all(axis=(1, 2))]  # a non-finite triangle marks nothing
    origin = np.asarray(lo, dtype=np.float64)
    if len(tris):
        e = np.stack([tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0], tris[:, 2] - tris[:, 1]], 1)
        counts = np.maximum(1, np.ceil(np.linalg.norm(e, axis=2).max(axis=1) / pitch))
        # flat index in the padded grid of voxel (a, b, c): a*sx + b*sy + c + border, exact
        # in float64 (the grid is far below 2**53 voxels)
        strides = (float((ny + 2) * (nz + 2)), float(nz + 2))
        border = strides[0] + strides[1] + 1.0
        order = np.argsort(counts, kind="stable")
        sizes, first = np.unique(counts[order], return_index=True)
        for n, a, b in zip(sizes.astype(int), first, [*first[1:], len(tris)], strict=True):
            group = tris[order[a:b]]
            i, j = np.divmod(np.arange((n + 1) * (n + 1)), n + 1)
            keep = i + j <= n
            u, v = i[keep] / n, j[keep] / n  # (S,) barycentric samples, i then j ascending
            step = max(1, 200_000 // len(u))
            for chunk in range(0, len(group), step):
                _check(deadline)
                g = group[chunk : chunk + step]
                flat = np.full((len(g), len(u)), border)
                for k in range(3):
                    p = u * (g[:, 1, k] - g[:, 0, k])[:, None]
                    p += v * (g[:, 2, k] - g[:, 0, k])[:, None]
                    p += g[:, 0, k, None]
                    p -= origin[k]
                    p /= pitch
                    np.floor(p, out=p)
                    np.fmin(p, float(shape[k]), out=p)
                    np.fmax(p, -1.0, out=p)
                    if k < 2:
                        p *= strides[k]
                    flat += p
                padded[flat.astype(np.intp).ravel()] = True
    return padded.reshape(nx + 2, ny + 2, nz + 2)[1:-1, 1:-1, 1:-1].copy()


@dataclass(frozen=True)
class DistanceGrid:
    """Voxel distances (mm) to the nearest marked (surface or bench) voxel, and the
    route's ends. ``blocked`` voxels are kept off routes (see ``WorkspaceGuide.reroute``)."""

    dist: Array  # (nx, ny, nz)
    lo: Array
    pitch: float
    inside: NDArray[np.bool_]  # voxels whose centre lies in the reference point's bounds
    start: tuple[int, int, int]
    goal: tuple[int, int, int]
    radius: float
    blocked: NDArray[np.bool_]


@dataclass(frozen=True)
class WorkspaceGuide:
    """The reference point's route (voxel centres, world mm) and its narrow part."""

    points: Array  # (P, 3) route from start to goal
    clearance: Array  # (P,) distance (mm) of each route voxel to the nearest surface voxel
    tangents: Array  # (P, 3) unit route directions
    narrow: NDArray[np.int64]  # indices into points of the narrow voxels
    weights: Array  # (len(narrow),) sampling probabilities
    voxels: NDArray[np.int64]  # (P, 3) grid indices of the route
    grid: DistanceGrid
    #: the deadline it was built with (``time.perf_counter()``), which ``reroute`` keeps
    deadline: float | None = field(default=None, compare=False)

    @property
    def pitch(self) -> float:
        """Voxel side (mm)."""
        return self.grid.pitch

    @classmethod
    def build(
        cls,
        triangles: ArrayLike,
        lo: ArrayLike,
        hi: ArrayLike,
        start: ArrayLike,
        goal: ArrayLike,
        radius: float,
        bench_z: float | None = None,
        max_cells: int = MAX_CELLS,
        finer: bool = True,
        deadline: float | None = None,
    ) -> WorkspaceGuide | None:
        """The guide for a body of ``radius`` mm whose reference point goes from ``start``
        to ``goal`` (world mm) inside the bounds ``lo``..``hi``, among obstacle
        ``triangles`` ((T, 3, 3) world mm) and the half-space z <= ``bench_z``. None when
        the route has no narrow part or no route exists at the grid's resolution (a grid of
        ``max_cells`` voxels, then, with ``finer``, one of ``FINE_FACTOR`` times as many),
        and when ``time.perf_counter()`` passes ``deadline`` before it is done. With
        ``max_cells = PROBE_CELLS, finer = False``: a coarse guide whose ``detour`` is
        within 8 % of the real one's on the OMPL.app problems and the SM-465, in a few ms
        where the real one takes tens."""
        box = (np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64))
        tris = np.asarray(triangles, dtype=np.float64)
        sizes = (max_cells, FINE_FACTOR * max_cells) if finer else (max_cells,)
        try:
            for cells in sizes:  # a finer grid for thin gaps
                _check(deadline)
                grid = _distance_grid(tris, box, start, goal, radius, bench_z, cells, deadline)
                guide = cls._on_grid(grid, deadline)
                if guide is not None:
                    return guide
        except _Expired:
            pass
        return None

    @classmethod
    def on_grid(cls, grid: DistanceGrid, deadline: float | None = None) -> WorkspaceGuide | None:
        """The cheapest route on ``grid`` avoiding its blocked voxels (None: no route, no
        narrow part, or ``time.perf_counter()`` past ``deadline`` before it was found)."""
        try:
            return cls._on_grid(grid, deadline)
        except _Expired:
            return None

    @classmethod
    def _on_grid(cls, grid: DistanceGrid, deadline: float | None) -> WorkspaceGuide | None:
        """``on_grid``; ``_Expired`` past ``deadline``."""
        route = None
        for factor in MIN_CLEARANCE_FACTORS:  # a voxel and a half from surfaces, else one
            _check(deadline)
            free = (grid.dist >= factor * grid.pitch) & grid.inside & ~grid.blocked
            free[grid.start] = free[grid.goal] = True
            labels, _ = ndimage.label(free)  # 6-connected components: cheaper than Dijkstra
            if labels[grid.start] != labels[grid.goal]:
                continue
            _check(deadline)
            # Dijkstra only reaches the start's component: its graph is all it needs (the
            # voxels keep their order, so the search and its ties are the same)
            reach = labels == labels[grid.start]
            route = _route(reach, grid.dist, grid.start, grid.goal, grid.radius, deadline)
            if route is not None:
                break
        if route is None:
            return None
        _check(deadline)
        points = grid.lo + (route + 0.5) * grid.pitch
        clear = grid.dist[route[:, 0], route[:, 1], route[:, 2]]
        narrow = np.flatnonzero(clear < grid.radius)
        if narrow.size == 0:
            return None
        w = 1.0 / np.maximum(clear[narrow], grid.pitch)
        return cls(points, clear, _tangents(points), narrow, w / w.sum(), route, grid, deadline)

    @property
    def detour(self) -> float:
        """The route's length over the straight distance between its ends (at least a
        voxel): about 1 when the way is straight, large in a maze."""
        length = float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())
        straight = float(np.linalg.norm(self.points[-1] - self.points[0]))
        return length / max(straight, self.pitch)

    def reroute(self) -> WorkspaceGuide | None:
        """Another route: this one's bottleneck (the ball around its narrowest voxel that
        spans the gap there: its clearance and a voxel and a half) is blocked. When no route
        is left, the blocks are lifted and the first route comes back; None only when there
        is no route at all (or ``deadline``, the build's, has passed)."""
        j = int(np.argmin(self.clearance))
        g = self.grid
        reach = float(self.clearance[j]) + 1.5 * g.pitch
        sq = [
            (np.arange(m) - int(c)) ** 2 for m, c in zip(g.dist.shape, self.voxels[j], strict=True)
        ]
        d2 = (sq[0][:, None, None] + sq[1][None, :, None] + sq[2][None, None, :]) * g.pitch**2
        blocked = g.blocked | (d2 <= reach * reach)
        blocked[g.start] = blocked[g.goal] = False
        try:
            nxt = WorkspaceGuide._on_grid(replace(g, blocked=blocked), self.deadline)
            if nxt is None:
                unblocked = replace(g, blocked=np.zeros_like(blocked))
                nxt = WorkspaceGuide._on_grid(unblocked, self.deadline)
        except _Expired:
            return None
        return nxt

    def sample(self, rng: np.random.Generator) -> tuple[Array, Array]:
        """A point (world mm) on the narrow part of the route, jittered within its voxel,
        and the unit route direction there."""
        k = int(np.searchsorted(np.cumsum(self.weights), rng.random()))
        j = int(self.narrow[min(k, len(self.narrow) - 1)])
        p = self.points[j] + (rng.random(3) - 0.5) * self.pitch
        return p, self.tangents[j]


def _distance_grid(
    tris: Array,
    bounds: tuple[Array, Array],
    start: ArrayLike,
    goal: ArrayLike,
    radius: float,
    bench_z: float | None,
    cells: int,
    deadline: float | None = None,
) -> DistanceGrid:
    """The grid over the reference point's ``bounds`` grown by the body radius (what the
    body can reach), with about ``cells`` voxels; ``_Expired`` past ``deadline``."""
    lo, hi = bounds[0] - radius, bounds[1] + radius
    if bench_z is not None:
        lo[2] = max(lo[2], float(bench_z) - 1.0)
    size = hi - lo
    pitch = float((np.prod(size) / cells) ** (1.0 / 3.0))
    shape = tuple(int(x) for x in np.maximum(np.ceil(size / pitch), 2).astype(int))
    solid = mark_surfaces(tris, lo, pitch, shape, deadline)  # type: ignore[arg-type]
    if bench_z is not None:
        kz = int(np.floor((float(bench_z) - lo[2]) / pitch))
        if kz >= 0:
            solid[:, :, : kz + 1] = True
    dist = _distance(solid, deadline) * pitch
    _check(deadline)
    centres = [lo[k] + (np.arange(shape[k]) + 0.5) * pitch for k in range(3)]
    within = [(c >= bounds[0][k]) & (c <= bounds[1][k]) for k, c in enumerate(centres)]
    inside = within[0][:, None, None] & within[1][None, :, None] & within[2][None, None, :]
    return DistanceGrid(
        dist,
        lo,
        pitch,
        inside,
        _voxel(start, lo, pitch, shape),
        _voxel(goal, lo, pitch, shape),
        float(radius),
        np.zeros(shape, dtype=bool),
    )


def _voxel(p: ArrayLike, lo: Array, pitch: float, shape: tuple[int, ...]) -> tuple[int, int, int]:
    idx = np.clip(
        np.floor((np.asarray(p, dtype=np.float64) - lo) / pitch), 0, np.array(shape) - 1
    ).astype(int)
    return int(idx[0]), int(idx[1]), int(idx[2])


def _distance(solid: NDArray[np.bool_], deadline: float | None = None) -> Array:
    """Each voxel's distance (in voxel sides) to the nearest ``solid`` voxel: scipy's
    Euclidean feature transform, its squared offsets summed in integers (the same values
    as ``ndimage.distance_transform_edt``, without its float temporaries); ``_Expired``
    past ``deadline`` (checked before the transform and per axis after it)."""
    _check(deadline)
    ft = ndimage.distance_transform_edt(~solid, return_distances=False, return_indices=True)
    d2 = np.zeros(solid.shape, dtype=np.int32 if max(solid.shape) < 20_000 else np.int64)
    for k in range(3):
        _check(deadline)
        along = [1, 1, 1]
        along[k] = solid.shape[k]
        off = ft[k] - np.arange(solid.shape[k], dtype=np.int32).reshape(along)
        d2 += np.square(off, dtype=d2.dtype)
    return np.sqrt(d2, dtype=np.float64)


def _route(
    free: NDArray[np.bool_],
    dist: Array,
    start: tuple[int, int, int],
    goal: tuple[int, int, int],
    radius: float,
    deadline: float | None = None,
) -> NDArray[np.int64] | None:
    """Voxel indices (P, 3) of the cheapest 6-connected route through ``free`` voxels.

    The free voxels are numbered in C order and the graph is built straight in CSR form:
    each voxel's neighbours in increasing number (-x, -y, -z, +z, +y, +x), each edge
    weighing the mean of its ends' costs (what a COO graph converted to CSR holds).
    ``_Expired`` past ``deadline`` (checked between the graph's steps and Dijkstra)."""
    shape = free.shape
    pad = np.zeros(tuple(s + 2 for s in shape), dtype=bool)  # no neighbour wraps around
    pad[1:-1, 1:-1, 1:-1] = free
    flat = np.flatnonzero(pad)  # the free voxels in C order (padded grid), numbered so
    n = len(flat)
    itype = np.int32 if 6 * n < 2**31 else np.int64  # indices and edge counts fit
    ids = np.full(pad.size, -1, dtype=itype)
    ids[flat] = np.arange(n)
    _check(deadline)
    sy, sx = shape[2] + 2, (shape[1] + 2) * (shape[2] + 2)
    nbr = ids[flat[:, None] + np.array([-sx, -sy, -1, 1, sy, sx])]  # (n, 6), -1: none
    edge = nbr >= 0
    _check(deadline)
    cost = np.zeros(n + 1)  # cost[-1]: a missing neighbour's (its edges are dropped)
    cost[:n] = 1.0 + radius / np.maximum(dist.ravel()[np.flatnonzero(free)], 1e-9)
    weight = 0.5 * (cost[:n, None] + cost[nbr])
    _check(deadline)
    indptr = np.zeros(n + 1, dtype=itype)
    np.cumsum(np.count_nonzero(edge, axis=1), out=indptr[1:])
    graph = csr_matrix((weight[edge], nbr[edge], indptr), shape=(n, n))
    _check(deadline)
    s, g = int(ids[_padded_index(start, pad.shape)]), int(ids[_padded_index(goal, pad.shape)])
    dd, pred = dijkstra(graph, indices=s, return_predecessors=True)
    _check(deadline)
    if not np.isfinite(dd[g]):
        return None
    out = [g]
    while out[-1] != s:
        out.append(int(pred[out[-1]]))
    route = np.stack(np.unravel_index(flat[np.array(out[::-1])], pad.shape), axis=1) - 1
    return route.astype(np.int64, copy=False)


def _padded_index(voxel: tuple[int, int, int], padded: tuple[int, ...]) -> int:
    """Flat C-order index, in a grid of shape ``padded`` (one voxel of border), of ``voxel``."""
    return int(np.ravel_multi_index(tuple(k + 1 for k in voxel), padded))


def _tangents(points: Array, span: int = 3) -> Array:
    """Unit directions along a polyline, by central differences over ``span`` points."""
    n = len(points)
    idx = np.arange(n)
    d = points[np.minimum(idx + span, n - 1)] - points[np.maximum(idx - span, 0)]
    norm = np.linalg.norm(d, axis=1, keepdims=True)
    return d / np.where(norm > 0, norm, 1.0)
