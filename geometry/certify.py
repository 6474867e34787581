"""Certified (tunnelling-free) motion checks behind a small distance-backend interface.

The certificate: if the body's distance to every obstacle at the pose with motion
parameter s is at least d, and no body point moves more than B per unit of motion
parameter (B = ``geometry.pose.displacement_bound``, linear in s), then every pose in
[s - d/B, s + d/B] is free. ``certify_motion`` covers [0, 1] with such intervals:

* method ``"advance"`` (conservative advancement from both ends) uses a backend's
  distance lower bound ``clearance_lb(pose)``;
* method ``"margin"`` uses a backend's threshold test ``clear_by(pose, delta)`` (is the
  distance at least delta?), covering the motion with balls of radius delta / B,
  delta growing after a passed test and shrinking after a failed one.

A cheap discrete pre-check (plain collide calls at a coarse body-point spacing) runs
first so colliding motions are rejected early. A pose in contact (distance 0) can never
certify anything, so a motion that starts or ends touching is reported not free with
``s_collision`` at that end. The workbench (half-space z <= bench_z) is exact in every
backend (lowest placed convex-hull vertex).

Backends: ``FclBackend`` (python-fcl ``distance``, exact) and ``CoalBackend`` (coal
collision with ``security_margin`` for threshold tests, coal distance for lower bounds),
the latter only when ``coal`` is importable.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.pose import displacement_bound, interpolate, quat_to_matrix

if TYPE_CHECKING:
    from geometry.collision import CollisionWorld

Array = NDArray[np.float64]

#: distances below this (mm) count as contact: nothing can be certified from such a pose
CONTACT_TOL_MM = 1e-9
#: relative safety factor applied to every certified step (guards float rounding)
STEP_SAFETY = 1.0 - 1e-9
#: default body-point spacing (mm) of the discrete pre-check inside ``certify_motion``
PRECHECK_RESOLUTION_MM = 2.0
#: give up (report not certified) after this many distance/threshold queries
MAX_QUERIES = 200_000
#: distance error (mm) allowed for coal's threshold tests: a pass at delta certifies
#: distance >= delta - SLACK_MM only
SLACK_MM = 1e-6
#: preferred default backend. Measured by scripts/bench_collision.py on the SM-465
#: (2 shared CPUs, load ~4.5): coal's security-margin test costs 30-320 µs against
#: 6,500-6,700 µs for a python-fcl distance; certified motions with coal/margin took
#: 3.1-6.4 ms where python-fcl/advance took 9.2-39 ms (3-6x faster), colliding motions
#: ~0.8-1 ms either way (rejected by the discrete pre-check). python-fcl stays the
#: world's everyday discrete checker and the fallback when coal is not installed.
DEFAULT_BACKEND = "coal"


@dataclass(frozen=True)
class MotionCheck:
    """Result of a motion check.

    ``free``: every pose of the motion was certified free (or, for the discrete check,
    every checked pose was free). ``s_collision``: motion parameter of the first colliding
    (or uncertifiable) pose found, else None; ``pose_collision`` that pose. ``min_clearance``:
    smallest certified distance lower bound (mm) seen at the checked poses (0.0 when
    colliding; NaN for discrete checks, which measure no distances). ``checks``: poses
    checked; ``distance_queries``: distance / threshold queries made.
    """

    free: bool
    s_collision: float | None
    pose_collision: Array | None
    min_clearance: float
    checks: int
    distance_queries: int
    certified_margin: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """Return a JSON-ready dict."""
        return {
            "free": self.free,
            "s_collision": self.s_collision,
            "pose_collision": None
            if self.pose_collision is None
            else np.asarray(self.pose_collision).tolist(),
            "min_clearance": self.min_clearance,
            "checks": self.checks,
            "distance_queries": self.distance_queries,
            "certified_margin": self.certified_margin,
        }


# ---------------------------------------------------------------------------------------
# backends


class CertifyBackend(Protocol):
    """What a certification needs from a collision library (distances in mm)."""

    name: str
    methods: tuple[str, ...]
    slack_mm: float

    def clearance_lb(self, pose: Array) -> float:
        """A lower bound on the distance to every obstacle (0.0 when in contact)."""
        ...

    def clear_by(self, pose: Array, delta: float) -> tuple[bool, float]:
        """(ok, lb): ok only if the distance to every obstacle is at least ``delta``;
        when ok, lb >= delta is a lower bound on that distance (a bonus radius)."""
        ...


class FclBackend:
    """python-fcl: exact mesh distances via the world's own objects."""

    name = "fcl"
    methods = ("advance", "margin")
    slack_mm = 0.0

    def __init__(self, world: CollisionWorld) -> None:
        """Wrap ``world`` (its FCL objects and stats are shared)."""
        self.world = world

    def clearance_lb(self, pose: Array) -> float:
        """Exact minimum distance (python-fcl ``distance``), 0.0 when touching/colliding."""
        return self.world.clearance(pose)

    def clear_by(self, pose: Array, delta: float) -> tuple[bool, float]:
        """Distance >= delta, by an exact distance query (python-fcl has no cheaper test)."""
        self.world.stats["margin_checks"] += 1
        d = self.world.clearance(pose)
        return d >= delta, d


class CoalBackend:
    """coal (hpp-fcl successor): security-margin collision tests and fast distance bounds."""

    name = "coal"
    methods = ("margin", "advance")
    #: threshold verdicts are trusted only up to this much (mm; GJK tolerance order)
    slack_mm = SLACK_MM

    def __init__(self, world: CollisionWorld, rel_err: float = 0.0) -> None:
        """Build coal OBBRSS models of the world's meshes (same float64 vertices)."""
        import coal

        self._coal = coal
        self.world = world
        self.rel_err = float(rel_err)
        moving = _coal_bvh(coal, world.moving_mesh.vertices, world.moving_mesh.faces)
        self._identity = coal.Transform3s()
        self._pairs: list[tuple[Any, Any]] = []
        # ComputeCollision/ComputeDistance keep raw pointers: hold the models alive here
        self._models = [moving]
        for mesh in world._obstacle_meshes.values():
            obs = _coal_bvh(coal, mesh.vertices, mesh.faces)
            self._models.append(obs)
            self._pairs.append(
                (coal.ComputeCollision(moving, obs), coal.ComputeDistance(moving, obs))
            )
        self._dreq = coal.DistanceRequest(False, self.rel_err, math.inf if rel_err > 0 else 0.0)
        self._req = coal.CollisionRequest()

    def _tf(self, pose: Array) -> Any:
        p = np.asarray(pose, dtype=np.float64)
        return self._coal.Transform3s(quat_to_matrix(p[3:7]), p[:3].copy())

    def clear_by(self, pose: Array, delta: float) -> tuple[bool, float]:
        """One coal collision call per obstacle with ``security_margin = delta``; the
        result's ``distance_lower_bound`` (>= delta when clear) is returned as the bonus."""
        stats = self.world.stats
        stats["margin_checks"] += 1
        lb = self.world.bench_distance_lb(pose)
        if lb < delta:  # the cheap bound is not enough: the exact distance decides
            lb = self.world.bench_distance(pose)
            if lb < delta:
                return False, lb
        tf = self._tf(pose)
        self._req.security_margin = float(delta)
        for collide, _ in self._pairs:
            res = self._coal.CollisionResult()
            if collide(tf, self._identity, self._req, res):
                return False, 0.0
            lb = min(lb, float(res.distance_lower_bound))
        return True, max(lb, delta)

    def near_pairs(self, pose: Array, margin: float, max_pairs: int) -> list[NDArray[np.int64]]:
        """Triangle pairs (moving index, obstacle index) closer than ``margin`` mm, one
        (K, 2) array per obstacle in the world's order (coal collision with
        ``security_margin`` and contacts). ValueError when an obstacle has ``max_pairs``
        or more (the list would be cut short)."""
        req = self._coal.CollisionRequest(self._coal.CollisionRequestFlag.CONTACT, max_pairs)
        req.security_margin = float(margin)
        tf = self._tf(pose)
        out = []
        for collide, _ in self._pairs:
            res = self._coal.CollisionResult()
            collide(tf, self._identity, req, res)
            found = [(c.b1, c.b2) for c in res.getContacts()]
            if len(found) >= max_pairs:
                raise ValueError(f"{len(found)} triangle pairs within {margin} mm (limit)")
            out.append(np.array(found, dtype=np.int64).reshape(-1, 2))
        return out

    def clearance_lb(self, pose: Array) -> float:
        """coal distance (with ``rel_err``: d / (1 + rel_err), a lower bound); 0 in contact."""
        stats = self.world.stats
        stats["clearance_queries"] += 1
        best = self.world.bench_distance(pose)
        if best <= 0.0 or not self.world.is_free(pose):
            return 0.0
        tf = self._tf(pose)
        for _, dist in self._pairs:
            stats["distance_calls"] += 1
            res = self._coal.DistanceResult()
            best = min(best, float(dist(tf, self._identity, self._dreq, res)))
        return max(0.0, best / (1.0 + self.rel_err))


def _coal_bvh(coal: Any, vertices: Array, faces: NDArray[np.int64]) -> Any:
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(faces), len(vertices))
    model.addVertices(np.ascontiguousarray(vertices, dtype=np.float64))
    model.addTriangles(np.ascontiguousarray(faces, dtype=np.int64))
    model.endModel()
    return model


def coal_available() -> bool:
    """True when the optional ``coal`` package imports."""
    try:
        import coal  # noqa: F401
    except ImportError:
        return False
    return True


def make_backend(world: CollisionWorld, name: str | None = None) -> CertifyBackend:
    """Return the backend ``name`` ("fcl" or "coal"); None: DEFAULT_BACKEND if available,
    else "fcl". Raises ValueError for an unknown name, ImportError if coal is missing."""
    if name is None:
        name = DEFAULT_BACKEND if DEFAULT_BACKEND != "coal" or coal_available() else "fcl"
    if name == "fcl":
        return FclBackend(world)
    if name == "coal":
        return CoalBackend(world)
    raise ValueError(f"unknown certification backend {name!r} (use 'fcl' or 'coal')")


# ---------------------------------------------------------------------------------------
# motion checks


class _Motion:
    """A motion a -> b of the world's body: pose at s, bound B, and the query counters."""

    def __init__(self, world: CollisionWorld, a: ArrayLike, b: ArrayLike) -> None:
        self.world = world
        self.a = np.asarray(a, dtype=np.float64).reshape(7)
        self.b = np.asarray(b, dtype=np.float64).reshape(7)
        # a tiny relative pad keeps B an upper bound under rounding
        self.bound = displacement_bound(
            self.a, self.b, world.reference_point, world.radius * (1.0 + 1e-12)
        ) * (1.0 + 1e-12)
        self.checks = 0
        self.queries = 0
        self.min_clearance = math.inf

    def pose(self, s: float) -> Array:
        """The pose at motion parameter s (the exact end poses at s = 0 and 1)."""
        if s <= 0.0:
            return self.a
        if s >= 1.0:
            return self.b
        return interpolate(self.a, self.b, s, self.world.reference_point)

    def poses(self, s: NDArray[np.float64]) -> Array:
        """Poses at an array of parameters (one vectorised interpolation)."""
        out = interpolate(self.a, self.b, s, self.world.reference_point).reshape(-1, 7)
        out[s <= 0.0] = self.a
        out[s >= 1.0] = self.b
        return out

    def collides(self, s: float, pose: Array | None = None) -> bool:
        self.checks += 1
        return not self.world.is_free(self.pose(s) if pose is None else pose)

    def first_collision(self, s: NDArray[np.float64]) -> float | None:
        """The first s (in the given order) whose pose collides, else None."""
        for si, pose in zip(s, self.poses(s), strict=True):
            if self.collides(float(si), pose):
                return float(si)
        return None

    def result(self, free: bool, s: float | None, margin: float = 0.0) -> MotionCheck:
        pose = None if s is None else self.pose(s).copy()
        mc = (
            0.0
            if not free and s is not None and math.isinf(self.min_clearance)
            else self.min_clearance
        )
        return MotionCheck(
            free, s, pose, float(mc), self.checks, self.queries, margin if free else 0.0
        )


def discrete_motion(
    world: CollisionWorld, a: ArrayLike, b: ArrayLike, resolution_mm: float
) -> MotionCheck:
    """Check poses at s = i/n in order, n chosen so that no body point moves more than
    ``resolution_mm`` (mm) between consecutive checks; stops at the first collision."""
    if not resolution_mm > 0.0:
        raise ValueError("resolution_mm must be positive")
    m = _Motion(world, a, b)
    m.min_clearance = math.nan
    n = max(1, math.ceil(m.bound / resolution_mm))
    hit = m.first_collision(np.arange(n + 1) / n)
    return m.result(hit is None, hit)


def _precheck(m: _Motion, resolution_mm: float) -> float | None:
    """Plain collide calls at s = 0, then the interior at the given spacing, then s = 1;
    return the first colliding s found (the smallest among the checked ones) or None."""
    n = max(1, math.ceil(m.bound / resolution_mm)) if resolution_mm > 0 else 1
    order = np.concatenate([[0.0], np.arange(1, n) / n, [1.0]])
    return m.first_collision(order)


def certify_motion(
    world: CollisionWorld,
    a: ArrayLike,
    b: ArrayLike,
    backend: CertifyBackend | None = None,
    method: str | None = None,
    margin: float = 0.0,
    precheck_resolution_mm: float = PRECHECK_RESOLUTION_MM,
    max_queries: int = MAX_QUERIES,
) -> MotionCheck:
    """Prove that every pose of the motion a -> b has distance > ``margin`` (mm) to every
    obstacle, or return the first colliding / uncertifiable pose found.

    ``method``: "advance" or "margin" (default: the backend's first). The result's
    ``free`` is True only with a complete certificate over [0, 1].
    """
    backend = backend if backend is not None else world.backend
    method = method or backend.methods[0]
    m = _Motion(world, a, b)
    hit = _precheck(m, precheck_resolution_mm)
    if hit is not None:
        return m.result(False, hit)
    if method == "advance":
        s_fail = _advance(m, backend.clearance_lb, margin, max_queries)
    elif method == "margin":
        s_fail = _margin_sweep(
            m, backend.clear_by, margin, max_queries, getattr(backend, "slack_mm", 0.0)
        )
    else:
        raise ValueError(f"unknown certification method {method!r}")
    return m.result(s_fail is None, s_fail, margin)


def _advance(
    m: _Motion, dist: Callable[[Array], float], margin: float, max_queries: int
) -> float | None:
    """Conservative advancement from both ends; return the failing s or None (certified)."""

    def measure(s: float) -> float:
        m.queries += 1
        m.checks += 1
        d = dist(m.pose(s))
        m.min_clearance = min(m.min_clearance, d)
        return d - margin

    # invariant: [0, reach_lo] and [reach_hi, 1] are certified free
    d_a = measure(0.0)
    if d_a <= CONTACT_TOL_MM:
        return 0.0
    if m.bound == 0.0:
        return None
    reach_lo = d_a / m.bound * STEP_SAFETY
    d_b = measure(1.0)
    if d_b <= CONTACT_TOL_MM:
        return 1.0
    reach_hi = 1.0 - d_b / m.bound * STEP_SAFETY
    while reach_lo < reach_hi:
        if m.queries >= max_queries:
            return reach_lo
        d = measure(reach_lo)
        if d <= CONTACT_TOL_MM:
            return reach_lo
        reach_lo += d / m.bound * STEP_SAFETY
        if reach_lo >= reach_hi:
            break
        d = measure(reach_hi)
        if d <= CONTACT_TOL_MM:
            return reach_hi
        reach_hi -= d / m.bound * STEP_SAFETY
    return None


#: first threshold (mm above the margin) of the margin sweep
MARGIN_DELTA_MM = 8.0
#: after a passed test the next threshold grows by GROW (up to MAX_DELTA_MM); after a
#: failed one it shrinks by SHRINK. Measured on the 82 motions the planner certified over
#: seeds 1-20 (replayed side by side): 0.89 s against 1.26 s for the earlier fixed
#: 8 / 2 / 0.5 mm refinement levels (3,429 queries against 5,536), same verdicts.
GROW = 1.25
SHRINK = 2.0
MAX_DELTA_MM = 16.0


def _margin_sweep(
    m: _Motion,
    clear_by: Callable[[Array, float], tuple[bool, float]],
    margin: float,
    max_queries: int,
    slack: float = 0.0,
) -> float | None:
    """Sweep [0, 1] left to right with threshold tests of an adaptive size.

    With certified reach r and threshold margin + delta, the test sits at
    c = r + rho (rho = (delta - slack) / B): if the distance at c is at least
    margin + delta (or the backend's larger lower bound lb), every pose within
    (lb - slack - margin) / B of c is clear by the margin, which covers [r, c + that].
    ``slack`` (mm) is the error allowed in the backend's verdicts. A passed test grows
    delta by GROW (up to MAX_DELTA_MM), a failed one shrinks it by SHRINK; a colliding
    test pose, delta near the contact tolerance or the query budget ends the sweep.
    Returns the failing s or None (certified).
    """
    if m.bound == 0.0:
        m.queries += 1
        ok, _ = clear_by(m.a, margin + slack + CONTACT_TOL_MM)
        return None if ok else 0.0
    floor = max(CONTACT_TOL_MM, 2.0 * slack)
    delta = min(MARGIN_DELTA_MM, max(m.bound / 2.0, 1e-3))
    reach = 0.0
    while reach < 1.0:
        c = min(reach + (delta - slack) / m.bound * STEP_SAFETY, 1.0)
        pose = m.pose(c)
        m.queries += 1
        m.checks += 1
        ok, lb = clear_by(pose, margin + delta)
        if ok:
            lb = max(lb, margin + delta) - slack
            m.min_clearance = min(m.min_clearance, lb)
            reach = c + (lb - margin) / m.bound * STEP_SAFETY
            delta = min(delta * GROW, MAX_DELTA_MM)
            continue
        delta /= SHRINK
        if m.collides(c, pose) or delta <= floor or m.queries >= max_queries:
            return c
    return None
