"""The fast guide build against plain reference implementations, bit for bit.

``mark_surfaces``, the distance grid, the route (its CSR graph over the start's component
only) and ``reroute``'s block are vectorised; each is compared here with the
straightforward version it replaced (a loop over the barycentric samples, scipy's EDT, a
COO graph over every free voxel, ``np.indices``) on small random inputs, so the planner's
seeded behaviour cannot drift with them.
"""

from __future__ import annotations

import heapq

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from planner.guide import DistanceGrid, WorkspaceGuide, _distance, _route, mark_surfaces
from tests.planner.scenes import plate_with_holes

SEEDS = st.integers(0, 2**32 - 1)


def reference_marks(tris: np.ndarray, lo: np.ndarray, pitch: float, shape: tuple) -> np.ndarray:
    """One triangle and one sample at a time: i/n, j/n (i + j <= n, n = the longest edge
    over the pitch, rounded up) and the voxel holding each sample."""
    want = np.zeros(shape, dtype=bool)
    for t in tris:
        edges = [t[1] - t[0], t[2] - t[0], t[2] - t[1]]
        n = max(1, int(np.ceil(max(np.linalg.norm(e) for e in edges) / pitch)))
        for i in range(n + 1):
            for j in range(n + 1 - i):
                p = t[0] + ((i / n) * (t[1] - t[0]) + (j / n) * (t[2] - t[0]))
                k = np.floor((p - lo) / pitch)
                if np.all((k >= 0) & (k < shape)):
                    want[tuple(k.astype(int))] = True
    return want


def reference_route(free, dist, start, goal, radius):
    """The route as first written: a COO graph over every free voxel, to CSR, Dijkstra."""
    shape = free.shape
    ids = -np.ones(shape, dtype=np.int64)
    cells = np.argwhere(free)
    ids[free] = np.arange(len(cells))
    cost = 1.0 + radius / np.maximum(dist, 1e-9)
    rows, cols, vals = [], [], []
    for axis in range(3):
        a, b = [slice(None)] * 3, [slice(None)] * 3
        a[axis], b[axis] = slice(0, shape[axis] - 1), slice(1, shape[axis])
        both = free[tuple(a)] & free[tuple(b)]
        ia, ib = ids[tuple(a)][both], ids[tuple(b)][both]
        w = 0.5 * (cost[tuple(a)][both] + cost[tuple(b)][both])
        rows += [ia, ib]
        cols += [ib, ia]
        vals += [w, w]
    n = len(cells)
    graph = coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    ).tocsr()
    s, g = int(ids[start]), int(ids[goal])
    d, pred = dijkstra(graph, indices=s, return_predecessors=True)
    if not np.isfinite(d[g]):
        return None
    out = [g]
    while out[-1] != s:
        out.append(int(pred[out[-1]]))
    return cells[np.array(out[::-1])]


def heap_cost(free, dist, start, goal, radius) -> float:
    """The cheapest route's cost by a textbook heap Dijkstra (inf: none)."""
    cost = 1.0 + radius / np.maximum(dist, 1e-9)
    best = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, v = heapq.heappop(heap)
        if v == goal:
            return d
        if d > best[v]:
            continue
        for axis in range(3):
            for step in (-1, 1):
                u = list(v)
                u[axis] += step
                u = tuple(u)
                if 0 <= u[axis] < free.shape[axis] and free[u]:
                    du = d + 0.5 * (cost[v] + cost[u])
                    if du < best.get(u, np.inf):
                        best[u] = du
                        heapq.heappush(heap, (du, u))
    return np.inf


def route_cost(route, dist, radius) -> float:
    """Summed edge costs along ``route`` (P, 3)."""
    c = 1.0 + radius / np.maximum(dist[tuple(route.T)], 1e-9)
    return float(np.sum(0.5 * (c[:-1] + c[1:])))


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.integers(1, 12), st.sampled_from([0.05, 0.3, 1.0, 3.0]))
def test_marks_the_same_voxels_as_a_sample_by_sample_loop(seed: int, count: int, scale: float):
    """Random triangles of every size, some crossing or outside the grid, some degenerate
    (repeated vertices), marked exactly as the loop marks them."""
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-3.0, 3.0, 3)
    pitch = float(rng.uniform(0.3, 1.5))
    shape = tuple(int(x) for x in rng.integers(2, 14, 3))
    tris = lo + rng.uniform(-0.3, 1.3, (count, 3, 3)) * np.array(shape) * pitch * scale
    if count > 1:
        tris[0, 2] = tris[0, 1]  # a degenerate one
    got = mark_surfaces(tris, lo, pitch, shape)
    assert got.shape == shape and got.dtype == bool
    assert np.array_equal(got, reference_marks(tris, lo, pitch, shape))


def test_triangles_outside_the_grid_or_not_finite_mark_nothing() -> None:
    lo, shape = np.zeros(3), (4, 5, 6)
    far = np.array([[[-50.0, 2.0, 2.0], [-40.0, 2.0, 2.0], [-45.0, 3.0, 2.0]]])
    nan = np.array([[[np.nan, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 2.0, 1.0]]])
    inf = np.array([[[np.inf, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 2.0, 1.0]]])
    ok = np.array([[[0.5, 0.5, 0.5], [3.5, 0.5, 0.5], [0.5, 4.5, 5.5]]])
    assert not mark_surfaces(far, lo, 1.0, shape).any()
    assert not mark_surfaces(np.concatenate([nan, inf]), lo, 1.0, shape).any()
    got = mark_surfaces(np.concatenate([nan, ok, inf]), lo, 1.0, shape)
    assert got.any() and np.array_equal(got, reference_marks(ok, lo, 1.0, shape))
    assert not mark_surfaces(np.empty((0, 3, 3)), lo, 1.0, shape).any()


@settings(max_examples=60, deadline=None)
@given(SEEDS, st.floats(0.02, 0.5))
def test_distances_are_scipys_edt(seed: int, density: float):
    rng = np.random.default_rng(seed)
    solid = rng.random(tuple(int(x) for x in rng.integers(2, 16, 3))) < density
    solid.flat[rng.integers(solid.size)] = True
    want = ndimage.distance_transform_edt(~solid)
    got = _distance(solid)
    assert got.dtype == want.dtype and np.array_equal(got, want)


def _random_grid(rng: np.random.Generator) -> DistanceGrid:
    """A small grid: random solid voxels (few or many, so many equal distances and equal
    route costs), its EDT, and two free ends."""
    shape = tuple(int(x) for x in rng.integers(3, 13, 3))
    solid = rng.random(shape) < rng.uniform(0.02, 0.3)
    dist = ndimage.distance_transform_edt(~solid) * 0.5
    free = np.argwhere(~solid)
    if len(free) < 2:
        free = np.argwhere(np.ones(shape, dtype=bool))
    a, b = rng.choice(len(free), 2, replace=False)
    inside = rng.random(shape) < 0.97
    return DistanceGrid(
        dist,
        np.zeros(3),
        0.5,
        inside,
        tuple(int(x) for x in free[a]),
        tuple(int(x) for x in free[b]),
        float(rng.uniform(0.5, 4.0)),
        np.zeros(shape, dtype=bool),
    )


@settings(max_examples=80, deadline=None)
@given(SEEDS)
def test_route_is_the_coo_graphs_route_and_the_cheapest(seed: int):
    """The direct CSR graph gives scipy's Dijkstra the same graph as the COO one (so the
    same predecessors, ties included), and its cost is a textbook Dijkstra's."""
    rng = np.random.default_rng(seed)
    g = _random_grid(rng)
    free = (g.dist > 0) & g.inside
    free[g.start] = free[g.goal] = True
    got = _route(free, g.dist, g.start, g.goal, g.radius)
    want = reference_route(free, g.dist, g.start, g.goal, g.radius)
    best = heap_cost(free, g.dist, g.start, g.goal, g.radius)
    if want is None:
        assert got is None and best == np.inf
        return
    assert got is not None and got.dtype == want.dtype
    assert np.array_equal(got, want)
    np.testing.assert_allclose(route_cost(got, g.dist, g.radius), best, rtol=1e-12)


@settings(max_examples=40, deadline=None)
@given(SEEDS)
def test_route_breaks_ties_as_the_coo_graph_does(seed: int):
    """Equal distances everywhere: every monotone staircase between the ends costs the
    same, and which one comes out is Dijkstra's tie-break: it must be the COO graph's."""
    rng = np.random.default_rng(seed)
    shape = tuple(int(x) for x in rng.integers(3, 9, 3))
    free = rng.random(shape) < 0.9
    dist = np.full(shape, float(rng.choice([0.5, 1.0, 2.0])))
    ends = np.argwhere(free)
    if len(ends) < 2:
        return
    a, b = (tuple(int(x) for x in ends[k]) for k in rng.choice(len(ends), 2, replace=False))
    got = _route(free, dist, a, b, 1.0)
    want = reference_route(free, dist, a, b, 1.0)
    assert (got is None) == (want is None)
    if want is not None:
        assert np.array_equal(got, want)


@settings(max_examples=80, deadline=None)
@given(SEEDS)
def test_on_grid_routes_over_the_start_component_as_over_all_free_voxels(seed: int):
    """``on_grid`` hands Dijkstra the start's component only: the guide is the one the
    whole free set gives (same voxels, points, clearance, narrow part and weights)."""
    rng = np.random.default_rng(seed)
    g = _random_grid(rng)
    got = WorkspaceGuide.on_grid(g)
    want = None
    for factor in (1.5, 1.0):
        free = (g.dist >= factor * g.pitch) & g.inside & ~g.blocked
        free[g.start] = free[g.goal] = True
        want = reference_route(free, g.dist, g.start, g.goal, g.radius)
        if want is not None:
            break
    if want is None:
        assert got is None
        return
    clear = g.dist[tuple(want.T)]
    if not np.any(clear < g.radius):
        assert got is None
        return
    assert got is not None
    assert np.array_equal(got.voxels, want)
    np.testing.assert_array_equal(got.points, g.lo + (want + 0.5) * g.pitch)
    np.testing.assert_array_equal(got.clearance, clear)
    np.testing.assert_array_equal(got.narrow, np.flatnonzero(clear < g.radius))


def test_reroute_blocks_the_ball_np_indices_gives() -> None:
    """The first reroute's block is the ball around the narrowest route voxel, as the
    squared offsets from ``np.indices`` give it."""
    lo, hi = np.array([-120.0, -100.0, -100.0]), np.array([120.0, 100.0, 100.0])
    plate = plate_with_holes([(50.0, 0.0, 14.0), (-50.0, 0.0, 11.0)])
    g = WorkspaceGuide.build(plate.triangles, lo, hi, [-70.0, 0, 0], [70.0, 0, 0], 41.0)
    assert g is not None
    nxt = g.reroute()
    assert nxt is not None
    j = int(np.argmin(g.clearance))
    reach = float(g.clearance[j]) + 1.5 * g.pitch
    offset = np.indices(g.grid.dist.shape) - g.voxels[j][:, None, None, None]
    want = np.einsum("kxyz,kxyz->xyz", offset, offset) * g.pitch**2 <= reach * reach
    want[g.grid.start] = want[g.grid.goal] = False
    assert want.sum() > 10
    assert np.array_equal(nxt.grid.blocked, want)
