"""First-order separation out of a touching pose: feature pairs, their separating planes,
the twist that leaves every contact at once, and the bound that proves it.

*Feature pairs.* At a pose, every triangle pair (moving triangle A, obstacle triangle B)
closer than ``eps`` mm is listed (coal's security-margin collision), plus one pair per
convex-hull vertex of the body within ``eps`` of the workbench. Each pair gets a
separating plane: a unit normal n (A on its + side) among the separating-axis candidates
of two triangles (both face normals, the nine edge-edge cross products, the six in-plane
edge normals) with the largest gap, and the offset h = max over B of n·b. A is then
clipped to its part within ``reach`` of B (``clip_to_reach``; the rest of A is at least
``reach`` from B); the gap of a point a of that part is n·a - h, and the pair's distance
is at least the smallest gap over the part's corners. A gap below
-GAP_TOL_MM means the triangles cross (the body penetrates); gaps within GAP_TOL_MM of 0
count as touching (rounding of the coordinates); a gap just below 0 costs a contact travel
of at most |gap| / normal speed, which the proof states.

*Twists.* Motions follow the interpolation convention (``geometry.pose.interpolate``:
reference point c linear, orientation slerp, i.e. a constant rotation about a fixed world
axis). Per mm of body-point travel (the displacement bound |Δc| + R·θ, R the body radius)
a motion has reference-point velocity v and angular velocity ω, |v| + R|ω| = 1; vertex a
moves at first order with V(a) = v + ω × (a - c), its *normal speed* in a pair is n·V(a).

*The bound.* After travel t, with φ = t·|ω| and q(φ) = φ²/2 + φ³/6,

    n·a(t) >= n·a + t·n·V(a) - q(φ)·R,

so a listed pair keeps distance >= min over the corners a of A's clipped part of
(gap + t·n·V(a)) - q(φ)·R, the rest of A keeps >= reach - t, and every pair not listed (at
least eps >= reach away at t = 0) keeps >= eps - t. The minimum L(t) of
these lower bounds is concave in t, so L(t1) > 0 proves that the distance is > 0 at every
pose of (t0, t1], t0 = t1·max(0, -L(0)) / (L(t1) - L(0)): with L(0) >= 0 (gaps >= 0) the
motion leaves every contact from its first instant.

*The twist.* ``separating_twist`` solves a small LP (scipy's HiGHS): maximise
z = min over listed pair vertices of (gap + T·n·V(a)), the predicted clearance after a
horizon of T mm, with |v|_1 + R|ω|_1 <= 1. z > 0 forces every touching pair's normal
speeds to be >= z / T > 0; nearer pairs weigh more than farther ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.collision.meshes import WORKBENCH, bvh_model
from geometry.collision.world import CollisionWorld
from geometry.pose import quat_multiply, quat_to_matrix, reference_point_world

Array = NDArray[np.float64]

#: vertex gaps (mm) within this of 0 count as touching; below -GAP_TOL_MM the pair crosses
#: (float32 STL coordinates of a model built touching round to about this)
GAP_TOL_MM = 1e-5
#: the coal query radius exceeds the stated eps by this much (mm; coal's distance error)
QUERY_PAD_MM = 1e-6
#: LP optima (mm of predicted clearance per mm of horizon) at or below this: no twist
MIN_RATE = 1e-9
#: most triangle pairs listed per obstacle
MAX_PAIRS = 100_000
#: moving triangles are clipped to their part within this (mm) of the obstacle triangle
REACH_MM = 0.05


class SeparationError(ValueError):
    """The pose is not a touching pose (two triangles cross: the body penetrates)."""


@dataclass(frozen=True)
class FeaturePairs:
    """The feature pairs within ``eps_mm`` of a pose, each with its separating plane.

    ``names[k]``: the obstacle of pair k; ``faces[k]``: (moving face, obstacle face), -1
    for the workbench's; ``normals`` (P, 3) unit, pointing from the obstacle to the body;
    ``vertices`` (P, K, 3): world points spanning the moving triangle's part within
    ``reach_mm`` of the obstacle triangle (a hull vertex repeated for the workbench), the
    rest of it being at least ``reach_mm`` away; ``gaps`` (P, K): each point's height over
    the plane.
    """

    eps_mm: float
    reach_mm: float
    names: tuple[str, ...]
    faces: NDArray[np.int64]
    normals: Array
    vertices: Array
    gaps: Array

    def __len__(self) -> int:
        return len(self.names)

    @property
    def gap(self) -> Array:
        """Per pair, the smallest vertex gap: a lower bound on the pair's distance (mm)."""
        return self.gaps.min(axis=1) if len(self) else np.zeros(0)

    @property
    def touching(self) -> NDArray[np.bool_]:
        """Pairs whose gap is 0 within GAP_TOL_MM."""
        return self.gap <= GAP_TOL_MM

    def summary(self) -> dict[str, Any]:
        """JSON-ready counts: pairs and touching pairs, in all and per obstacle."""
        per: dict[str, dict[str, int]] = {}
        for name, touch in zip(self.names, self.touching.tolist(), strict=True):
            rec = per.setdefault(name, {"pairs": 0, "touching": 0})
            rec["pairs"] += 1
            rec["touching"] += int(touch)
        return {
            "within_mm": self.eps_mm,
            "reach_mm": self.reach_mm,
            "pairs": len(self),
            "touching": int(self.touching.sum()),
            "obstacles": per,
        }


def feature_pairs(
    world: CollisionWorld, pose: ArrayLike, eps_mm: float, reach_mm: float = REACH_MM
) -> FeaturePairs:
    """List the feature pairs of ``world`` within ``eps_mm`` (mm) at ``pose`` with their
    separating planes, each moving triangle clipped to its part within ``reach_mm`` of
    the obstacle triangle (``clip_to_reach``); SeparationError when two triangles cross
    (the body penetrates)."""
    pose = np.asarray(pose, dtype=np.float64)
    rot = quat_to_matrix(pose[3:7])
    placed = world.moving_mesh.vertices @ rot.T + pose[:3]
    tri = placed[world.moving_mesh.faces]
    reach = min(reach_mm, eps_mm)
    names: list[str] = []
    faces, normals, points, gaps = [], [], [], []
    for name, pairs in world.near_triangle_pairs(pose, eps_mm + QUERY_PAD_MM, MAX_PAIRS).items():
        if not len(pairs):
            continue
        mesh = world.obstacle_mesh(name)
        a = tri[pairs[:, 0]]
        b = np.asarray(mesh.vertices)[np.asarray(mesh.faces)[pairs[:, 1]]]
        n, h = separating_planes(a, b)
        full = (np.einsum("pij,pj->pi", a, n) - h[:, None]).min(axis=1)  # whole triangles
        worst = int(np.argmin(full))
        if full[worst] < -GAP_TOL_MM:
            raise SeparationError(
                f"the body penetrates {name} (triangles {pairs[worst].tolist()} cross by "
                f"{-full[worst]:.3g} mm)"
            )
        weights, near = clip_to_reach(a, b, reach)
        vertex_gaps = np.einsum("pij,pj->pi", a, n) - h[:, None]
        names += [name] * int(near.sum())
        faces.append(pairs[near])
        normals.append(n[near])
        # the points and their gaps as the same convex combinations of a's vertices, so
        # that vertices exactly in the plane give points exactly in it
        points.append(np.einsum("pkv,pvj->pkj", weights[near], a[near]))
        gaps.append(np.einsum("pkv,pv->pk", weights[near], vertex_gaps[near]))
    hull = world.hull_vertices @ rot.T + pose[:3]
    low = hull[hull[:, 2] - world.bench_z <= eps_mm]
    if len(low):
        names += [WORKBENCH] * len(low)
        faces.append(np.full((len(low), 2), -1, dtype=np.int64))
        normals.append(np.tile([0.0, 0.0, 1.0], (len(low), 1)))
        points.append(np.repeat(low[:, None, :], CLIP_POINTS, axis=1))
        gaps.append(np.repeat(low[:, 2:3] - world.bench_z, CLIP_POINTS, axis=1))
    if not names:
        return FeaturePairs(
            eps_mm,
            reach,
            (),
            np.zeros((0, 2), np.int64),
            np.zeros((0, 3)),
            np.zeros((0, CLIP_POINTS, 3)),
            np.zeros((0, CLIP_POINTS)),
        )
    return FeaturePairs(
        eps_mm,
        reach,
        tuple(names),
        np.vstack(faces),
        np.vstack(normals),
        np.vstack(points),
        np.vstack(gaps),
    )


#: points per clipped triangle: its 3 vertices, the 4 box corners, 12 edge crossings
CLIP_POINTS = 19


def clip_to_reach(a: Array, b: Array, reach: float) -> tuple[Array, NDArray[np.bool_]]:
    """For triangle pairs a, b (P, 3, 3): barycentric weights (P, CLIP_POINTS, 3) over a's
    vertices of points among which are all the corners of the part of triangle a that can
    be within ``reach`` of triangle b (a clipped to the box around b's projection onto a's
    plane, grown by ``reach``; every other point of a is at least ``reach`` from b, as
    projection is 1-Lipschitz), padded by repeats; and which pairs have such a part at
    all. Degenerate triangles a keep their 3 vertices."""
    p = len(a)
    o = a[:, 0]
    normal = np.cross(a[:, 1] - o, a[:, 2] - o)
    scale = np.maximum(np.abs(a).max(axis=(1, 2)), 1.0)
    flat = np.linalg.norm(normal, axis=1) > 1e-12 * scale**2
    u = _unit(a[:, 1] - o)
    w = np.cross(_unit(normal), u)

    def plane(x: Array) -> Array:  # (P, M, 3) -> (P, M, 2) in a's (u, w) frame
        d = x - o[:, None]
        return np.stack([np.einsum("pij,pj->pi", d, u), np.einsum("pij,pj->pi", d, w)], axis=2)

    a2, b2 = plane(a), plane(b)
    lo = b2.min(axis=1) - reach
    hi = b2.max(axis=1) + reach
    tol = 1e-9 * scale[:, None, None]

    def in_box(q: Array) -> NDArray[np.bool_]:
        return np.all((q >= lo[:, None] - tol) & (q <= hi[:, None] + tol), axis=2)

    corners = np.stack(
        [lo, np.stack([hi[:, 0], lo[:, 1]], 1), hi, np.stack([lo[:, 0], hi[:, 1]], 1)], axis=1
    )
    # barycentric weights of the box corners; a corner is in a when all are >= 0
    t1, t2 = a2[:, 1] - a2[:, 0], a2[:, 2] - a2[:, 0]
    det = t1[:, 0] * t2[:, 1] - t1[:, 1] * t2[:, 0]
    det = np.where(flat, det, 1.0)
    r = corners - a2[:, :1]
    l1 = (r[..., 0] * t2[:, None, 1] - r[..., 1] * t2[:, None, 0]) / det[:, None]
    l2 = (t1[:, None, 0] * r[..., 1] - t1[:, None, 1] * r[..., 0]) / det[:, None]
    corner_w = np.stack([1.0 - l1 - l2, l1, l2], axis=2)
    weights = [np.broadcast_to(np.eye(3), (p, 3, 3)), corner_w]
    ok = [in_box(a2), np.all(corner_w >= -1e-9, axis=2)]
    # a's edges i -> i+1 against the box's four lines (x = lo, x = hi, y = lo, y = hi)
    edge = np.roll(a2, -1, axis=1) - a2
    ends = np.roll(np.eye(3), -1, axis=0) - np.eye(3)  # weights of vertex i+1 minus i
    for axis, bound in ((0, lo), (0, hi), (1, lo), (1, hi)):
        den = edge[..., axis]
        moving = np.abs(den) > 1e-12 * scale[:, None]
        t = (bound[:, None, axis] - a2[..., axis]) / np.where(moving, den, 1.0)
        weights.append(np.eye(3)[None] + t[..., None] * ends[None])
        q = a2 + t[..., None] * edge
        ok.append(moving & (t >= -1e-12) & (t <= 1.0 + 1e-12) & in_box(q))
    wts = np.concatenate(weights, axis=1)
    keep = np.concatenate(ok, axis=1)
    near = keep.any(axis=1) | ~flat
    keep[~flat] = False
    keep[~flat, :3] = True
    first = np.argmax(keep, axis=1)
    return np.where(keep[..., None], wts, wts[np.arange(p), first][:, None, :]), near


def separating_planes(a: Array, b: Array) -> tuple[Array, Array]:
    """For triangle pairs a (moving), b (obstacle), (P, 3, 3), outward-wound: a separating
    plane per pair, as unit normals (P, 3) oriented from b to a and offsets h (P,) (max
    over b of n·b).

    The candidate axis (both orientations) with the largest gap wins. Among ties (touching
    pairs), an orientation that agrees with the solids wins: one that does not point into
    b (n·n_b >= 0) nor out of a's far side (n·n_a <= 0); a face plane shared by two
    triangles lying side by side in it fails that, the plane through their common edge
    passes. Then b's face normal, a's, the edge-edge axes, the in-plane axes, in order.
    """
    ea = np.roll(a, -1, axis=1) - a
    eb = np.roll(b, -1, axis=1) - b
    na = _unit(np.cross(ea[:, 0], ea[:, 1]))
    nb = _unit(np.cross(eb[:, 0], eb[:, 1]))
    axes = np.concatenate(
        [
            nb[:, None],
            na[:, None],
            np.cross(ea[:, :, None, :], eb[:, None, :, :]).reshape(-1, 9, 3),
            np.cross(na[:, None, :], ea),
            np.cross(nb[:, None, :], eb),
        ],
        axis=1,
    )
    # any unit axis gives a valid bound; only (near-)zero ones (parallel edges, degenerate
    # triangles) are left out
    size = np.maximum(
        np.linalg.norm(ea, axis=2).max(axis=1), np.linalg.norm(eb, axis=2).max(axis=1)
    )
    norm = np.linalg.norm(axes, axis=2)
    usable = norm > 1e-12 * np.maximum(size, 1.0)[:, None] ** 2
    usable[:, :2] = np.linalg.norm(axes[:, :2], axis=2) > 0.5
    axes = axes / np.where(usable, norm, 1.0)[..., None]
    axes = np.concatenate([axes, -axes], axis=1)  # both orientations
    usable = np.concatenate([usable, usable], axis=1)
    gap = np.einsum("pkj,paj->pka", axes, a).min(axis=2) - np.einsum("pkj,pbj->pkb", axes, b).max(
        axis=2
    )
    gap = np.where(usable, gap, -np.inf)
    tied = gap >= gap.max(axis=1, keepdims=True) - GAP_TOL_MM
    agrees = (np.einsum("pkj,pj->pk", axes, nb) >= -1e-9) & (
        np.einsum("pkj,pj->pk", axes, na) <= 1e-9
    )
    pick = tied & (agrees | ~np.any(tied & agrees, axis=1, keepdims=True))
    n = axes[np.arange(len(a)), np.argmax(pick, axis=1)]
    return n, (np.einsum("pj,pbj->pb", n, b)).max(axis=1)


def _unit(v: Array) -> Array:
    """Rows of v scaled to unit length (zero rows stay zero)."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0.0, n, 1.0)


class NearDistance:
    """Exact python-fcl distance between the listed pairs' triangles: the moving body's
    listed faces against each obstacle's listed faces (small BVHs, built once), and the
    workbench's exact half-space distance when it is listed. Within ``eps`` of travel of
    the listing pose, the body's distance to everything is min(this, eps - travel)."""

    def __init__(self, world: CollisionWorld, pairs: FeaturePairs) -> None:
        """Build the patches of ``pairs`` (listed at a pose of ``world``)."""
        import fcl

        self.world = world
        names = np.asarray(pairs.names, dtype=object)
        self.bench = bool(np.any(names == WORKBENCH))
        self._request = fcl.DistanceRequest()
        mesh = world.moving_mesh
        self._moving = None
        self._patches = []
        obstacles = [n for n in dict.fromkeys(pairs.names) if n != WORKBENCH]
        if obstacles:
            own = np.unique(pairs.faces[names != WORKBENCH, 0])
            self._moving = fcl.CollisionObject(bvh_model(*_patch(mesh, own)))
        for name in obstacles:
            faces = np.unique(pairs.faces[names == name, 1])
            self._patches.append(
                fcl.CollisionObject(bvh_model(*_patch(world.obstacle_mesh(name), faces)))
            )

    def __call__(self, pose: ArrayLike) -> float:
        """The exact distance (mm) between the patches at ``pose`` (0.0 when touching)."""
        import fcl

        pose = np.asarray(pose, dtype=np.float64)
        best = self.world.bench_distance(pose) if self.bench else math.inf
        if self._moving is not None:
            self._moving.setTransform(fcl.Transform(quat_to_matrix(pose[3:7]), pose[:3]))
            for patch in self._patches:
                d = fcl.distance(self._moving, patch, self._request, fcl.DistanceResult())
                best = min(best, float(d))
        return max(0.0, best)


def _patch(mesh: Any, faces: NDArray[np.int64]) -> tuple[Array, NDArray[np.int64]]:
    """The vertices and re-indexed triangles of ``mesh``'s faces ``faces``."""
    tri = np.asarray(mesh.faces)[faces]
    used, inverse = np.unique(tri, return_inverse=True)
    return np.asarray(mesh.vertices)[used], inverse.reshape(tri.shape)


# ---------------------------------------------------------------------------------------
# twists


@dataclass(frozen=True)
class Twist:
    """A motion per mm of body-point travel: reference-point velocity ``v`` (world, mm/mm)
    and angular velocity ``omega`` (world axis times rad/mm), with |v| + radius·|omega| = 1.
    """

    v: Array
    omega: Array
    radius: float

    @classmethod
    def of_motion(cls, a: ArrayLike, b: ArrayLike, ref: ArrayLike, radius: float) -> Twist:
        """The twist of the interpolated motion a -> b (ValueError for a zero-length one)."""
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        dc = reference_point_world(b, ref) - reference_point_world(a, ref)
        qa, qb = a[3:7], b[3:7]
        if float(qa @ qb) < 0.0:
            qb = -qb
        rel = quat_multiply(qb, np.array([qa[0], -qa[1], -qa[2], -qa[3]]))  # qb * qa^-1
        s = float(np.linalg.norm(rel[1:]))
        angle = 2.0 * math.atan2(s, float(rel[0]))
        w = rel[1:] / s * angle if s > 0.0 else np.zeros(3)
        travel = float(np.linalg.norm(dc)) + radius * float(np.linalg.norm(w))
        if travel <= 0.0:
            raise ValueError("a zero-length motion has no twist")
        return cls(dc / travel, w / travel, radius)

    @property
    def rotation_rate(self) -> float:
        """|omega| (rad per mm of travel)."""
        return float(np.linalg.norm(self.omega))

    def pose(self, start: ArrayLike, ref: ArrayLike, travel: float) -> Array:
        """The pose after ``travel`` mm along the twist from ``start`` (so that the
        interpolated motion start -> pose is this twist's motion)."""
        start = np.asarray(start, dtype=np.float64)
        c = reference_point_world(start, ref) + travel * self.v
        angle = travel * self.rotation_rate
        q = start[3:7]
        if angle > 0.0:
            axis = self.omega / self.rotation_rate
            turn = np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])
            q = quat_multiply(turn, q)
            q = q / np.linalg.norm(q)
        origin = c - quat_to_matrix(q) @ np.asarray(ref, dtype=np.float64)
        return np.concatenate([origin, q])

    def describe(self) -> str:
        """A one-line text: translation direction and the rotation, if any."""
        v = ", ".join(f"{x:.4f}" for x in self.v)
        text = f"translation ({v}) mm per mm of travel"
        if self.rotation_rate > 0.0:
            axis = ", ".join(f"{x:.4f}" for x in self.omega / self.rotation_rate)
            text += f", rotation {math.degrees(self.rotation_rate):.4g} deg/mm about ({axis})"
        else:
            text += ", no rotation"
        return text

    def to_json(self) -> dict[str, Any]:
        """JSON-ready: ``translation`` (mm/mm), ``rotation_axis``, ``rotation_deg_per_mm``."""
        rate = self.rotation_rate
        return {
            "translation": [float(x) for x in self.v],
            "rotation_axis": [float(x) for x in self.omega / rate] if rate > 0 else None,
            "rotation_deg_per_mm": math.degrees(rate),
            "description": self.describe(),
        }


def _speed_rows(pairs: FeaturePairs, center: Array, radius: float) -> tuple[Array, Array]:
    """Per pair vertex (rows P*3): n (for v) and (r x n) / radius (for w = radius·omega)."""
    n = np.repeat(pairs.normals, pairs.vertices.shape[1], axis=0)
    r = pairs.vertices.reshape(-1, 3) - center
    return n, np.cross(r, n) / radius


def normal_speeds(pairs: FeaturePairs, twist: Twist, center: ArrayLike) -> Array:
    """n·V(a) (mm per mm of travel) for every pair point, shape (P, K)."""
    n, m = _speed_rows(pairs, np.asarray(center, dtype=np.float64), twist.radius)
    return (n @ twist.v + m @ (twist.omega * twist.radius)).reshape(pairs.gaps.shape)


def separating_twist(
    pairs: FeaturePairs,
    center: ArrayLike,
    radius: float,
    horizon_mm: float,
    rotation: bool = True,
) -> tuple[Twist, float] | None:
    """The twist maximising the predicted clearance after ``horizon_mm`` of travel (the
    LP of the module docstring) and that clearance z (mm, per the LP's L1 normalisation);
    None when no twist gives z > 0 (some touching pair cannot be left at first order).
    ``rotation=False`` restricts the twist to translations."""
    from scipy.optimize import linprog

    if not len(pairs):
        return None
    n, m = _speed_rows(pairs, np.asarray(center, dtype=np.float64), radius)
    t = float(horizon_mm)
    gaps = pairs.gaps.reshape(-1)
    # |n·V| <= 2 per unit of the normalisation, so z <= 2T and a row with gap > 4T can
    # never bind; repeated points (padding, shared vertices) give repeated rows
    rows = np.unique(np.hstack([n, m, gaps[:, None]])[gaps <= 4.0 * t], axis=0)
    n, m, gaps = rows[:, :3], rows[:, 3:6], rows[:, 6]
    # x = [v+, v-, w+, w-, z]; rows: z - T (n·v + m·w) <= gap
    a_ub = np.hstack([-t * n, t * n, -t * m, t * m, np.ones((len(n), 1))])
    a_ub = np.vstack([a_ub, np.r_[np.ones(12), 0.0]])
    b_ub = np.r_[gaps, 1.0]
    bounds = [(0.0, None)] * 6 + [(0.0, None if rotation else 0.0)] * 6 + [(None, None)]
    res = linprog(np.r_[np.zeros(12), -1.0], A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
    if res.status != 0 or res.x[12] <= MIN_RATE * t:
        return None
    x = res.x
    v, w = x[0:3] - x[3:6], x[6:9] - x[9:12]
    size = float(np.linalg.norm(v) + np.linalg.norm(w))
    if not size > 0.0:  # the LP's best is to stay (every listed gap already > 0): no twist
        return None
    return Twist(v / size, w / radius / size, radius), float(x[12])


# ---------------------------------------------------------------------------------------
# the proof


def lower_bound(pairs: FeaturePairs, speeds: Array, twist: Twist, travel: float) -> float:
    """L(travel) of the module docstring (mm): a lower bound on the distance to every
    obstacle after ``travel`` mm along ``twist`` from the pose ``pairs`` was listed at
    (``speeds``: ``normal_speeds`` of the pairs)."""
    phi = travel * twist.rotation_rate
    bend = (phi * phi / 2.0 + phi**3 / 6.0) * twist.radius
    far = pairs.reach_mm - travel
    if not len(pairs):
        return far
    # a touching point never counts as apart: rounding must not prove anything
    gaps = np.where(pairs.gaps <= GAP_TOL_MM, np.minimum(pairs.gaps, 0.0), pairs.gaps)
    near = float((gaps + travel * speeds).min()) - bend
    return min(near, far)


def prove_separation(
    pairs: FeaturePairs, twist: Twist, center: ArrayLike, travel_mm: float
) -> dict[str, Any]:
    """The first-order argument for the first ``travel_mm`` of a motion: the listed pairs'
    normal speeds and the concave bound L. With L(travel_mm) > 0, the distance is > 0 on
    all of (t0, travel_mm], t0 = travel_mm·max(0, -L(0)) / (L(travel_mm) - L(0)) the
    ``contact_travel_mm`` (0 unless rounding left a gap just below 0). Returns a
    JSON-ready dict with ``ok``."""
    speeds = normal_speeds(pairs, twist, center)
    contact = pairs.gaps <= GAP_TOL_MM  # the vertices in contact
    l0 = lower_bound(pairs, speeds, twist, 0.0)
    l1 = lower_bound(pairs, speeds, twist, travel_mm)
    ok = bool(l1 > 0.0)
    return {
        "ok": ok,
        "min_normal_speed": float(speeds[contact].min()) if contact.any() else None,
        "min_normal_speed_near": float(speeds.min()) if len(pairs) else None,
        "first_part_mm": float(travel_mm),
        "lower_bound_mm": float(l1),
        "start_bound_mm": float(l0),
        "contact_travel_mm": travel_mm * max(0.0, -l0) / (l1 - l0) if ok else None,
        **pairs.summary(),
    }
