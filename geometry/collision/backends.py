"""Distance backends of the certificate: python-fcl (exact distances) and coal
(security-margin threshold tests, fast distance bounds), behind one small protocol.

Both are built over a world's meshes through ``geometry.collision.queries.WorldQueries``
(the workbench is the world's exact half-space, never a mesh here).
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from geometry.collision.queries import WorldQueries
from geometry.pose import rotation_matrix

Array = NDArray[np.float64]

#: distance error (mm) allowed for coal's threshold tests: a pass at delta certifies
#: distance >= delta - SLACK_MM only
SLACK_MM = 1e-6
#: preferred default backend. Measured by benchmarks/collision.py on the SM-465
#: (2 shared CPUs, load ~4.5): coal's security-margin test costs 30-320 µs against
#: 6,500-6,700 µs for a python-fcl distance; certified motions with coal/margin took
#: 3.1-6.4 ms where python-fcl/advance took 9.2-39 ms (3-6x faster), colliding motions
#: ~0.8-1 ms either way (rejected by the discrete pre-check). python-fcl stays the
#: world's everyday discrete checker and the fallback when coal is not installed.
DEFAULT_BACKEND = "coal"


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

    def __init__(self, world: WorldQueries) -> None:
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

    def __init__(self, world: WorldQueries, rel_err: float = 0.0) -> None:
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
        for mesh in world.obstacle_meshes.values():
            obs = _coal_bvh(coal, mesh.vertices, mesh.faces)
            self._models.append(obs)
            self._pairs.append(
                (coal.ComputeCollision(moving, obs), coal.ComputeDistance(moving, obs))
            )
        self._dreq = coal.DistanceRequest(False, self.rel_err, math.inf if rel_err > 0 else 0.0)
        self._req = coal.CollisionRequest()
        # clear_by's reused objects: one transform and one result (cleared before each call)
        self._collides = [collide for collide, _ in self._pairs]
        self._tf_reused = coal.Transform3s()
        self._res = coal.CollisionResult()
        # this backend's threshold tests in native code for ``certificate._margin_sweep``
        # (``geometry.collision.native.NativeSweep``), when the world has native checks
        checker = getattr(world, "native_checker", None)
        self.native = None if checker is None else checker.sweeper()

    def _place(self, pose: Array) -> Any:
        """The backend's one reused transform set to ``pose``, a (7,) float array (each
        query uses it at once: nothing keeps it across calls)."""
        _, _, _, w, x, y, z = pose.tolist()
        tf = self._tf_reused
        tf.setRotation(rotation_matrix(w, x, y, z))
        tf.setTranslation(pose[:3])
        return tf

    def clear_by(self, pose: Array, delta: float) -> tuple[bool, float]:
        """One coal collision call per obstacle with ``security_margin = delta``; the
        result's ``distance_lower_bound`` (>= delta when clear) is returned as the bonus."""
        world = self.world
        world.stats["margin_checks"] += 1
        pose = np.asarray(pose, dtype=np.float64)
        lb = world.bench_distance_lb(pose)
        if lb < delta:  # the cheap bound is not enough: the exact distance decides
            lb = world.bench_distance(pose)
            if lb < delta:
                return False, lb
        tf = self._place(pose)
        identity, req, res = self._identity, self._req, self._res
        req.security_margin = float(delta)
        for collide in self._collides:
            res.clear()
            if collide(tf, identity, req, res):
                return False, 0.0
            lb = min(lb, res.distance_lower_bound)
        return True, max(lb, delta)

    def near_pairs(self, pose: Array, margin: float, max_pairs: int) -> list[NDArray[np.int64]]:
        """Triangle pairs (moving index, obstacle index) closer than ``margin`` mm, one
        (K, 2) array per obstacle in the world's order (coal collision with
        ``security_margin`` and contacts). ValueError when an obstacle has ``max_pairs``
        or more (the list would be cut short)."""
        req = self._coal.CollisionRequest(self._coal.CollisionRequestFlag.CONTACT, max_pairs)
        req.security_margin = float(margin)
        tf = self._place(np.asarray(pose, dtype=np.float64))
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
        tf = self._place(np.asarray(pose, dtype=np.float64))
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


def make_backend(world: WorldQueries, name: str | None = None) -> CertifyBackend:
    """Return the backend ``name`` ("fcl" or "coal"); None: DEFAULT_BACKEND if available,
    else "fcl". Raises ValueError for an unknown name, ImportError if coal is missing."""
    if name is None:
        name = DEFAULT_BACKEND if DEFAULT_BACKEND != "coal" or coal_available() else "fcl"
    if name == "fcl":
        return FclBackend(world)
    if name == "coal":
        return CoalBackend(world)
    raise ValueError(f"unknown certification backend {name!r} (use 'fcl' or 'coal')")
