"""The FCL collision world: the moving body against the static bodies and the workbench.

Static bodies are baked into world coordinates once (float64 vertices, OBBRSS BVHs);
the moving body keeps its local-frame BVH and only its transform changes per query.
The workbench is the half-space ``z <= bench_z`` and is handled analytically: the
lowest point of the moving body is a vertex of its convex hull, so its distance to the
bench is exact (``min z of the placed hull vertices - bench_z``).

Touching counts as colliding everywhere: ``is_free`` is False and ``clearance`` is 0.0
at a pose where the body touches an obstacle (distance 0), even when the intersection
volume is 0 mm^3 (see ``contacts``).

A body may be several disjoint pieces moving as one (``geometry.solids``):
every query covers all of them (one BVH over all their triangles, one hull, one
reference point).

Like every mesh-surface checker, a pose with a piece of the body wholly inside an
obstacle, or a piece of an obstacle wholly inside the body (no surfaces crossing), reads
as free; ``piece_overlaps`` finds such pieces by exact volume, and certified motions
starting from a genuine pose can never get there without crossing a surface, which is
caught.

Volumes need closed solids. An open mesh (a triangle soup, as every OMPL.app mesh is) is
checked by its surface only: collisions, distances and certified motions are exact for
surfaces, but it has no inside, so ``contacts`` reports its intersection volume as None
(unknown) and ``piece_overlaps`` skips it; ``open_meshes`` names such bodies.

``workbench=False`` (a scene without a workbench): the half-space stays as a numerical
floor at ``bench_z``, which the caller puts below everything the body can reach, and the
contact and distance reports leave it out.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import fcl
import manifold3d
import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

from geometry.boxes import box_centre
from geometry.collision import native
from geometry.collision.backends import CoalBackend, make_backend
from geometry.collision.certificate import MotionCheck, certify_motion, discrete_motion
from geometry.collision.contacts import ContactReport, ObstacleContact, contact_regions
from geometry.collision.meshes import (
    WORKBENCH,
    bvh_model,
    clean_mesh,
    pose_array,
    pose_transform,
    to_manifold,
)
from geometry.collision.pieces import PieceOverlap, piece_overlaps
from geometry.errors import InputError
from geometry.formats.scene_json import read_scene
from geometry.pose import matrix_to_pose, rotation_rows, rotation_z_row
from geometry.solids import solid_pieces

DEFAULT_MOVING = "primary_shaft_assembly"
#: contact points asked of FCL per obstacle in a contact report
MAX_CONTACTS = 2000

Array = NDArray[np.float64]
#: quaternion components at least this large (or all) keep products of two of them normal
#: (>= 2.2e-308), where scaling by 2 before or after a product gives the same bits
_NO_SUBNORMAL = 1.5e-154


# ---------------------------------------------------------------------------------------
# the world


class CollisionWorld:
    """The moving body's collision queries against the static bodies plus the workbench."""

    def __init__(
        self,
        moving_mesh: trimesh.Trimesh,
        obstacles: dict[str, trimesh.Trimesh],
        bench_z: float | None = None,
        start_pose: ArrayLike | None = None,
        moving_name: str = "moving",
        certify_backend: str | None = None,
        reference_point: ArrayLike | None = None,
        workbench: bool = True,
    ) -> None:
        """Build the world from a local-frame moving mesh and world-frame obstacle meshes.

        ``bench_z`` defaults to the lowest z of all obstacles; ``start_pose`` to identity.
        ``certify_backend`` picks the certified-motion backend ("fcl", "coal" or None
        for the default, see ``geometry.collision.backends.make_backend``). ``reference_point``
        (local mm) overrides the default interpolation reference point, the centre of
        the moving mesh's bounding box; ``radius`` is measured from it. ``workbench``
        False: there is no workbench (``bench_z`` must then be below all reach; the
        reports omit it).
        """
        if WORKBENCH in obstacles:
            raise InputError(f"obstacle name {WORKBENCH!r} is reserved for the workbench")
        if not obstacles and bench_z is None:
            raise InputError("a world needs at least one obstacle or an explicit bench_z")
        self.moving_name = moving_name
        self.moving_mesh = clean_mesh(moving_mesh)
        self._obstacle_meshes = {n: clean_mesh(m) for n, m in obstacles.items()}
        if bench_z is None:
            bench_z = min(float(m.vertices[:, 2].min()) for m in self._obstacle_meshes.values())
        self.bench_z = float(bench_z)
        self.workbench = bool(workbench)
        self.obstacle_names: list[str] = [*self._obstacle_meshes, WORKBENCH]
        verts = self.moving_mesh.vertices
        self.reference_point: Array = (
            box_centre(verts)
            if reference_point is None
            else np.asarray(reference_point, float).reshape(3)
        )
        self.radius = float(np.linalg.norm(verts - self.reference_point, axis=1).max())
        self._radius_pad = self.radius * (1.0 + 1e-12) + 1e-9  # rounding-safe radius
        self._hull_vertices: Array = np.asarray(self.moving_mesh.convex_hull.vertices, float)
        self.start_pose: Array = (
            np.array([0, 0, 0, 1, 0, 0, 0], dtype=np.float64)
            if start_pose is None
            else np.asarray(start_pose, dtype=np.float64).copy()
        )
        self._moving_obj = fcl.CollisionObject(bvh_model(verts, self.moving_mesh.faces))
        self._obstacle_objs = {
            n: fcl.CollisionObject(bvh_model(m.vertices, m.faces))
            for n, m in self._obstacle_meshes.items()
        }
        self._check_order: list[str] = list(self._obstacle_objs)
        self._creq = fcl.CollisionRequest()
        # python-fcl accumulates into a result (``is_collision`` ORed, contacts appended):
        # one is reused while the queries miss and replaced after a hit
        self._cres = fcl.CollisionResult()
        self._tf = fcl.Transform()  # reused: setTransform copies it into the object
        self._ref_floats: list[float] = self.reference_point.tolist()
        self._dreq = fcl.DistanceRequest(enable_nearest_points=True)
        self._manifolds: dict[str, manifold3d.Manifold] = {}
        self._moving_manifold: manifold3d.Manifold | None = None
        self._pieces: dict[str | None, list[manifold3d.Manifold]] = {}  # None: the body
        self._closed: dict[str | None, bool] = {}  # None: the body
        self.stats: dict[str, int] = {
            "collide_calls": 0,
            "distance_calls": 0,
            "pose_checks": 0,
            "clearance_queries": 0,
            "motion_checks": 0,
            "margin_checks": 0,
        }
        mods = native.load()
        # the same verdicts in native code (``geometry.collision.native``), or None
        self._native: native.NativeChecker | None = (
            None
            if mods is None
            else native.NativeChecker(
                mods,
                (verts, self.moving_mesh.faces),
                [(m.vertices, m.faces) for m in self._obstacle_meshes.values()],
                (self.reference_point, self._radius_pad, self.bench_z),
                self.stats,
                self._is_free_here,
            )
        )
        self._backend_name = certify_backend
        self._backend: Any = None
        self._coal: CoalBackend | None = None

    # -- construction ------------------------------------------------------------------

    @classmethod
    def from_meshes(
        cls,
        moving_mesh: trimesh.Trimesh,
        obstacles: dict[str, trimesh.Trimesh],
        bench_z: float | None = None,
        start_pose: ArrayLike | None = None,
        **kwargs: Any,
    ) -> CollisionWorld:
        """Build a world from in-memory meshes (moving: local frame; obstacles: world frame)."""
        return cls(moving_mesh, obstacles, bench_z=bench_z, start_pose=start_pose, **kwargs)

    @classmethod
    def from_scene(
        cls, scene_path: str | Path, moving: str = DEFAULT_MOVING, **kwargs: Any
    ) -> CollisionWorld:
        """Load ``scene.json`` and its STLs; ``moving`` names the moving body.

        Raises InputError for a missing or malformed scene/STL (the checks of
        ``geometry.formats.scene_json.read_scene``) or an unknown body name.
        """
        scene = read_scene(scene_path)
        if moving not in scene.names:
            raise InputError(
                f"moving: {moving!r} is not a body of {scene_path}; "
                f"bodies: {', '.join(scene.names)}"
            )
        obstacles: dict[str, trimesh.Trimesh] = {}
        moving_mesh, start = None, None
        for b in scene.bodies:
            if b.name == moving:
                moving_mesh, start = b.mesh, matrix_to_pose(b.placement)
            else:
                obstacles[b.name] = b.mesh.copy().apply_transform(b.placement)
        assert moving_mesh is not None
        world = cls(moving_mesh, obstacles, start_pose=start, moving_name=moving, **kwargs)
        world.scene_path = Path(scene_path)
        return world

    def obstacle_triangles(self) -> Array:
        """(T, 3, 3) world-frame triangles of every static obstacle (not the workbench,
        which is the half-space below ``bench_z``)."""
        tris = [np.asarray(m.triangles, dtype=np.float64) for m in self._obstacle_meshes.values()]
        return np.concatenate(tris) if tris else np.zeros((0, 3, 3))

    # -- transforms --------------------------------------------------------------------

    def _place(self, pose: ArrayLike) -> tuple[Array, Array]:
        """Set the moving object's transform to ``pose``; return (R, t) (as
        ``meshes.pose_transform``: ``quat_to_matrix``'s bits, from ``rotation_rows``)."""
        p = pose_array(pose)
        rot = np.array(rotation_rows(*p[3:7].tolist()))
        t = p[:3].copy()
        tf = self._tf
        tf.setRotation(rot)
        tf.setTranslation(t)
        self._moving_obj.setTransform(tf)
        return rot, t

    def bench_distance(self, pose: ArrayLike) -> float:
        """Signed distance (mm) from the body's lowest point to the bench top (< 0: below)."""
        rot, t = pose_transform(pose)
        z = self._hull_vertices @ rot[2] + t[2]
        return float(z.min() - self.bench_z)

    def _bench_distance_rt(self, rot: Array, t: Array) -> float:
        return float((self._hull_vertices @ rot[2]).min() + t[2] - self.bench_z)

    def bench_distance_lb(self, pose: ArrayLike) -> float:
        """A cheap lower bound (mm) on ``bench_distance``: the reference point's height above
        the bench minus the body radius (may be far below the exact value, or negative)."""
        p = pose_array(pose)
        # the rotation's last row only (``quat_to_matrix``'s expressions, so the same bits):
        # every certified threshold test (``backends.CoalBackend.clear_by``) starts here
        tz, w, x, y, z = p[2:].tolist()
        row = np.array(rotation_z_row(w, x, y, z))
        return self._bench_distance_lb_z(tz, row)

    def _bench_distance_lb_rt(self, rot: Array, t: Array) -> float:
        return self._bench_distance_lb_z(t[2], rot[2])

    def _bench_distance_lb_z(self, tz: float, row: Array) -> float:
        # every body point lies within ``radius`` of the reference point
        # ``.dot``: the same BLAS dot as ``@``, without the matmul ufunc's dispatch
        return float(tz + row.dot(self.reference_point)) - self._radius_pad - self.bench_z

    def _clear_of_bench(self, pose: list[float], t: Array) -> bool:
        """The bench test of ``is_free`` for a pose as 7 floats (``t``: its position): the
        cheap bound (``_bench_distance_lb_rt`` on ``rotation_rows``' last row, in floats:
        numpy's 3-term dot sums in this order, and a lower bound either way, so the same
        verdict), the hull only when the bound cannot decide."""
        _, _, z, w, qx, qy, qz = pose
        r20, r21, r22 = rotation_z_row(w, qx, qy, qz)
        c0, c1, c2 = self._ref_floats
        lb = z + (r20 * c0 + r21 * c1 + r22 * c2) - self._radius_pad - self.bench_z
        if lb > 0.0:
            return True
        return self._bench_distance_rt(np.array(rotation_rows(w, qx, qy, qz)), t) > 0.0

    # -- discrete queries --------------------------------------------------------------

    def _collides_obstacle(self, name: str) -> bool:
        self.stats["collide_calls"] += 1
        res = self._cres
        hit = fcl.collide(self._moving_obj, self._obstacle_objs[name], self._creq, res) > 0
        if hit or res.is_collision or res.contacts or res.cost_sources:
            self._cres = fcl.CollisionResult()  # a hit accumulated into it: a fresh one
        return hit

    def is_free(self, pose: ArrayLike) -> bool:
        """True when the body at ``pose`` neither touches nor penetrates any obstacle."""
        self.stats["pose_checks"] += 1
        if self._native is not None:
            verdict = self._native.pose_free(pose)
            if verdict is not None:
                return verdict
        return self._is_free_here(pose)

    @property
    def native_checker(self) -> native.NativeChecker | None:
        """The native checks (``geometry.collision.native``; ``is_free``'s verdicts), or
        None when they are off."""
        return self._native

    def _is_free_here(self, pose: ArrayLike) -> bool:
        """``is_free`` in Python (python-fcl and the bench's hull), uncounted."""
        p = pose_array(pose)
        floats = p.tolist()
        _, _, _, w, qx, qy, qz = floats
        tf = self._tf
        if min(abs(w), abs(qx), abs(qy), abs(qz)) >= _NO_SUBNORMAL:
            # FCL turns the quaternion into ``rotation_rows``' matrix (Eigen's
            # toRotationMatrix: the same products with the factor 2 applied first, exact
            # unless a product is subnormal; tested bit for bit), not built here
            tf.setQuatRotation(floats[3:7])
        else:
            tf.setRotation(np.array(rotation_rows(w, qx, qy, qz)))
        t = p[:3]
        tf.setTranslation(t)
        self._moving_obj.setTransform(tf)
        if not self._clear_of_bench(floats, t):
            return False
        order = self._check_order
        for i, name in enumerate(order):
            if self._collides_obstacle(name):
                if i:  # test the last obstacle hit first next time
                    order.insert(0, order.pop(i))
                return False
        return True

    def is_free_batch(self, poses: ArrayLike) -> NDArray[np.bool_]:
        """Vectorised ``is_free`` over an (N, 7) array of poses."""
        p = np.asarray(poses, dtype=np.float64).reshape(-1, 7)
        return np.array([self.is_free(x) for x in p], dtype=bool)

    def obstacle_distances(self, pose: ArrayLike) -> dict[str, float]:
        """Exact distance (mm) to each obstacle; 0.0 for obstacles touched or penetrated."""
        rot, t = self._place(pose)
        out: dict[str, float] = {}
        if self.workbench:
            out[WORKBENCH] = max(0.0, self._bench_distance_rt(rot, t))
        for name in self._obstacle_objs:
            out[name] = 0.0 if self._collides_obstacle(name) else self._distance(name)[0]
        return out

    def _distance(self, name: str) -> tuple[float, Array]:
        """fcl.distance to obstacle ``name`` at the current transform: (d, nearest points)."""
        self.stats["distance_calls"] += 1
        res = fcl.DistanceResult()
        d = fcl.distance(self._moving_obj, self._obstacle_objs[name], self._dreq, res)
        return max(0.0, float(d)), np.array(res.nearest_points, dtype=np.float64)

    def is_clear_by(self, pose: ArrayLike, delta: float) -> bool:
        """True when the body at ``pose`` is at least ``delta`` mm from every obstacle (the
        certification backend's threshold test: coal's security margin, or an exact
        python-fcl distance; verdicts within the backend's ``slack_mm`` of delta may err)."""
        return bool(self.backend.clear_by(np.asarray(pose, dtype=np.float64), float(delta))[0])

    def clearance(self, pose: ArrayLike) -> float:
        """Minimum distance (mm) from the body to any obstacle; 0.0 when touching/colliding."""
        self.stats["clearance_queries"] += 1
        rot, t = self._place(pose)
        best = self._bench_distance_rt(rot, t)
        if best <= 0.0:
            return 0.0
        for name in self._obstacle_objs:
            if self._collides_obstacle(name):
                return 0.0
        for name in self._obstacle_objs:
            best = min(best, self._distance(name)[0])
        return max(0.0, best)

    # -- contacts and volumes ----------------------------------------------------------

    def obstacle_manifold(self, name: str) -> manifold3d.Manifold:
        """The obstacle ``name`` (world frame) as a manifold3d solid, built once; for the
        workbench a large box whose top is the bench."""
        if name not in self._manifolds:
            if name == WORKBENCH:
                lo, hi = self._scene_box()
                size = hi - lo
                box = manifold3d.Manifold.cube(size, center=False).translate(lo)
                self._manifolds[name] = box
            else:
                m = self._obstacle_meshes[name]
                self._manifolds[name] = to_manifold(m.vertices, m.faces)
        return self._manifolds[name]

    def _scene_box(self) -> tuple[Array, Array]:
        """A big box standing for the workbench (top at bench_z) for volume booleans."""
        span = 10.0 * (
            self.radius
            + max(
                (float(np.abs(m.vertices).max()) for m in self._obstacle_meshes.values()),
                default=0.0,
            )
            + abs(self.bench_z)
            + 1.0
        )
        lo = np.array([-span, -span, self.bench_z - span])
        hi = np.array([span, span, self.bench_z])
        return lo, hi

    def is_closed(self, name: str | None = None) -> bool:
        """True when obstacle ``name`` (None or the moving body's name: the body) is a
        closed 2-manifold solid, so volumes with it are defined; the workbench always is."""
        key = None if name in (None, self.moving_name) else name
        if key == WORKBENCH:
            return True
        if key not in self._closed:
            try:
                self._moving_solid() if key is None else self.obstacle_manifold(key)
                self._closed[key] = True
            except InputError:
                self._closed[key] = False
        return self._closed[key]

    @property
    def open_meshes(self) -> list[str]:
        """Names of the bodies (the moving one first) that are open surfaces, not solids:
        they are checked by their surfaces only (no volumes, no pieces inside)."""
        names = [self.moving_name, *self._obstacle_meshes]
        return [n for n in names if not self.is_closed(n)]

    def volume_defined(self, names: list[str]) -> bool:
        """True when the body and every obstacle of ``names`` are closed solids."""
        return self.is_closed(None) and all(self.is_closed(n) for n in names)

    def _moving_solid(self) -> manifold3d.Manifold:
        if self._moving_manifold is None:
            self._moving_manifold = to_manifold(self.moving_mesh.vertices, self.moving_mesh.faces)
        return self._moving_manifold

    def placed_moving_manifold(self, pose: ArrayLike) -> manifold3d.Manifold:
        """The moving body at ``pose`` as a manifold3d solid (double precision)."""
        rot, t = pose_transform(pose)
        return self._moving_solid().transform(np.hstack([rot, t[:, None]]))

    def pieces(self, name: str | None = None) -> list[manifold3d.Manifold]:
        """The disjoint solids (``geometry.solids.solid_pieces``, built once) of obstacle
        ``name`` (world frame) or, for None, of the moving body (local frame)."""
        if name not in self._pieces:
            solid = self._moving_solid() if name is None else self.obstacle_manifold(name)
            self._pieces[name] = solid_pieces(solid)
        return self._pieces[name]

    def piece_overlaps(
        self, pose: ArrayLike, tol_mm3: float, names: list[str] | None = None
    ) -> list[PieceOverlap]:
        """Every (body piece, obstacle piece) pair sharing more than ``tol_mm3`` mm^3 at
        ``pose`` (exact volumes), over the obstacles ``names`` (default: all but the
        workbench, which the hull test sees exactly): a piece wholly inside an obstacle,
        or an obstacle's piece wholly inside the body, included. Open surfaces have no
        pieces: none when the body is open, and open obstacles are skipped (see
        ``open_meshes``)."""
        names = list(self._obstacle_meshes) if names is None else names
        if not self.is_closed(None):
            return []
        names = [n for n in names if self.is_closed(n)]
        rot, t = pose_transform(pose)
        obstacles = {n: self.pieces(n) for n in names}
        return piece_overlaps(self.pieces(), np.hstack([rot, t[:, None]]), obstacles, tol_mm3)

    def intersection_volume(self, pose: ArrayLike, names: list[str] | None = None) -> float:
        """Exact volume (mm^3) of body ∩ obstacles at ``pose`` (manifold3d booleans);
        InputError naming the open surfaces when one is involved (no volume exists)."""
        names = list(self.obstacle_names if names is None else names)
        if not self.volume_defined(names):
            opened = [n for n in [self.moving_name, *names] if not self.is_closed(n)]
            raise InputError(
                f"intersection volume undefined: {', '.join(opened)} "
                f"{'is an open surface' if len(opened) == 1 else 'are open surfaces'}"
            )
        body = self.placed_moving_manifold(pose)
        total = 0.0
        for name in names:
            total += (body ^ self.obstacle_manifold(name)).volume()
        return float(total)

    def penetrating_volume(self, pose: ArrayLike) -> float:
        """Intersection volume (mm^3) with the obstacles FCL reports in contact; 0.0 if none."""
        rot, t = self._place(pose)
        names = [n for n in self._obstacle_objs if self._collides_obstacle(n)]
        if self._bench_distance_rt(rot, t) <= 0.0:
            names.append(WORKBENCH)
        return self.intersection_volume(pose, names) if names else 0.0

    def contacts(self, pose: ArrayLike) -> ContactReport:
        """Per-obstacle contact facts at ``pose``: collision flag, distance, contact points,
        their bounding region, nearest points, exact intersection volume."""
        pose = np.asarray(pose, dtype=np.float64)
        entries = [self._mesh_contact(pose, n) for n in self._obstacle_objs]
        if self.workbench:
            entries.append(self._bench_contact(pose))
        return ContactReport(pose=pose.copy(), obstacles=tuple(entries))

    def _mesh_contact(self, pose: Array, name: str) -> ObstacleContact:
        self._place(pose)
        req = fcl.CollisionRequest(num_max_contacts=MAX_CONTACTS, enable_contact=True)
        res = fcl.CollisionResult()
        self.stats["collide_calls"] += 1
        hit = fcl.collide(self._moving_obj, self._obstacle_objs[name], req, res) > 0
        if not hit:
            d, nearest = self._distance(name)
            return ObstacleContact(name, False, d, 0.0, nearest_points=nearest)
        pts = np.array([c.pos for c in res.contacts], dtype=np.float64).reshape(-1, 3)
        vol = self.intersection_volume(pose, [name]) if self.volume_defined([name]) else None
        return ObstacleContact(
            name,
            True,
            0.0,
            vol,
            len(pts),
            pts,
            pts.min(axis=0) if len(pts) else None,
            pts.max(axis=0) if len(pts) else None,
            regions=contact_regions(pts),
        )

    def _bench_contact(self, pose: Array) -> ObstacleContact:
        rot, t = pose_transform(pose)
        z = self._hull_vertices @ rot.T + t
        d = float(z[:, 2].min() - self.bench_z)
        low = z[np.argmin(z[:, 2])]
        if d > 0.0:
            foot = np.array([low[0], low[1], self.bench_z])
            return ObstacleContact(WORKBENCH, False, d, 0.0, nearest_points=np.stack([low, foot]))
        pts = z[z[:, 2] <= self.bench_z]
        vol: float | None = 0.0
        if d < 0.0:
            vol = self.intersection_volume(pose, [WORKBENCH]) if self.is_closed(None) else None
        return ObstacleContact(
            WORKBENCH,
            True,
            0.0,
            vol,
            len(pts),
            pts,
            pts.min(axis=0),
            pts.max(axis=0),
            regions=contact_regions(pts),
            depth_mm=max(0.0, -d),
        )

    # -- motions -----------------------------------------------------------------------

    @property
    def backend(self) -> Any:
        """The certified-motion backend (built lazily)."""
        if self._backend is None:
            self._backend = make_backend(self, self._backend_name)
        return self._backend

    def near_triangle_pairs(
        self, pose: ArrayLike, margin: float, max_pairs: int = 100_000
    ) -> dict[str, NDArray[np.int64]]:
        """Triangle pairs (moving face index, obstacle face index) closer than ``margin`` mm
        at ``pose``, per obstacle (the workbench excluded): coal's security-margin
        collision, whatever the certification backend is."""
        if self._coal is None:
            self._coal = (
                self.backend if isinstance(self.backend, CoalBackend) else CoalBackend(self)
            )
        found = self._coal.near_pairs(np.asarray(pose, dtype=np.float64), margin, max_pairs)
        return dict(zip(self._obstacle_objs, found, strict=True))

    @property
    def obstacle_meshes(self) -> Mapping[str, trimesh.Trimesh]:
        """The mesh obstacles (world frame, the workbench excluded), in the world's order."""
        return self._obstacle_meshes

    @property
    def hull_vertices(self) -> Array:
        """The moving body's convex-hull vertices (local frame, mm)."""
        return self._hull_vertices

    def obstacle_mesh(self, name: str) -> trimesh.Trimesh:
        """The obstacle ``name``'s mesh in world coordinates (not the workbench)."""
        return self._obstacle_meshes[name]

    def motion_is_free(self, a: ArrayLike, b: ArrayLike, **kwargs: Any) -> MotionCheck:
        """Certified check of the motion a -> b (keyword options: those of
        ``geometry.collision.certificate.certify_motion``)."""
        self.stats["motion_checks"] += 1
        return certify_motion(self, a, b, backend=self.backend, **kwargs)

    def motion_is_free_discrete(
        self, a: ArrayLike, b: ArrayLike, resolution_mm: float
    ) -> MotionCheck:
        """Discrete check: poses spaced so no body point moves more than ``resolution_mm``
        between consecutive checks. Not a proof; ``min_clearance`` is NaN when free."""
        self.stats["motion_checks"] += 1
        return discrete_motion(self, a, b, resolution_mm)


__all__ = ["CollisionWorld", "DEFAULT_MOVING"]
