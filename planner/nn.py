"""Exact nearest neighbours under the SE(3) displacement metric.

The metric is ``d = |delta c| + r * theta`` (``geometry.pose.se3_metric``). Points are embedded as
``e = [c, 2 r q]`` with q canonicalised to ``qw >= 0``. For the sign of q that makes
``q1 . q2 >= 0`` the embedded distance is ``sqrt(|dc|^2 + (4 r sin(theta/4))^2)``, which is
never more than d (``4 sin(theta/4) <= theta`` and ``sqrt(a^2 + b^2) <= a + b``). So once
any candidate at true distance d* is known, every point nearer than d* lies inside the
embedded ball of radius d* around the query or around its sign-flipped twin: a
``cKDTree`` ball query over both signs, re-ranked by the true metric, is exact.

Small sets are scanned by brute force (numpy). Larger ones keep a ``cKDTree`` built over
the first points plus a brute-force buffer of the points added since; the tree is rebuilt
when the buffer exceeds a fraction of the tree size.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from geometry.pose import se3_metric

__all__ = ["NearestNeighbors"]


class NearestNeighbors:
    """Exact nearest-neighbour index over poses, keyed by caller-chosen integer ids."""

    def __init__(
        self,
        radius: float,
        brute_force_max: int = 1500,
        rebuild_fraction: float = 0.25,
        min_buffer: int = 256,
    ) -> None:
        """Index for a body of ``radius`` (mm); brute force until ``brute_force_max`` points."""
        self.radius = float(radius)
        self.brute_force_max = int(brute_force_max)
        self.rebuild_fraction = float(rebuild_fraction)
        self.min_buffer = int(min_buffer)
        self._c = np.empty((256, 3))
        self._ct = np.empty((3, 256))  # the centres by coordinate, for the scan
        self._q = np.empty((256, 4))
        self._ids = np.empty(256, dtype=np.int64)
        self._n = 0
        self._kd: cKDTree | None = None
        self._kd_n = 0  # rows [0, _kd_n) are in the kd-tree; the rest are the buffer
        self.rebuilds = 0

    def __len__(self) -> int:
        """Number of indexed points."""
        return self._n

    def add(self, ident: int, center: ArrayLike, quat: ArrayLike) -> None:
        """Index the pose with reference point ``center`` (world mm) and quaternion ``quat``."""
        if self._n == self._c.shape[0]:
            cap = 2 * self._n
            for name in ("_c", "_q", "_ids"):
                old = getattr(self, name)
                new = np.empty((cap,) + old.shape[1:], dtype=old.dtype)
                new[: self._n] = old[: self._n]
                setattr(self, name, new)
            ct = np.empty((3, cap))
            ct[:, : self._n] = self._ct[:, : self._n]
            self._ct = ct
        q = np.asarray(quat, dtype=np.float64)
        self._c[self._n] = center
        self._ct[:, self._n] = self._c[self._n]
        self._q[self._n] = -q if q[0] < 0 else q
        self._ids[self._n] = ident
        self._n += 1
        buf = self._n - self._kd_n
        if self._n > self.brute_force_max and buf > max(
            self.min_buffer, self.rebuild_fraction * self._kd_n
        ):
            self._build()

    def _embed(self, lo: int, hi: int) -> NDArray[np.float64]:
        return np.hstack([self._c[lo:hi], (2.0 * self.radius) * self._q[lo:hi]])

    def _build(self) -> None:
        self._kd = cKDTree(self._embed(0, self._n))
        self._kd_n = self._n
        self.rebuilds += 1

    def remove_where(self, keep_ids: NDArray[np.bool_]) -> None:
        """Drop every point whose id ``i`` has ``keep_ids[i] == False``; rebuilds the index."""
        keep = keep_ids[self._ids[: self._n]]
        m = int(keep.sum())
        self._c[:m] = self._c[: self._n][keep]
        self._ct[:, :m] = self._c[:m].T
        self._q[:m] = self._q[: self._n][keep]
        self._ids[:m] = self._ids[: self._n][keep]
        self._n = m
        self._kd = None
        self._kd_n = 0
        if self._n > self.brute_force_max:
            self._build()

    def nearest(self, center: ArrayLike, quat: ArrayLike) -> tuple[int, float]:
        """Id and true distance (mm) of the indexed pose nearest to (center, quat)."""
        if self._n == 0:
            raise ValueError("nearest() on an empty index")
        c0 = np.asarray(center, dtype=np.float64)
        q0 = np.asarray(quat, dtype=np.float64)
        lo = self._kd_n if self._kd is not None else 0
        best_i, best_d = -1, np.inf
        if self._n > lo:  # brute-force part (everything when there is no kd-tree)
            d = self._metric_rows(c0, q0, lo, self._n)
            j = int(d.argmin())
            best_i, best_d = lo + j, float(d[j])
        if self._kd is not None:
            e_pos = np.concatenate([c0, 2.0 * self.radius * q0])
            e_neg = np.concatenate([c0, -2.0 * self.radius * q0])
            _, j0 = self._kd.query(e_pos)
            _, j1 = self._kd.query(e_neg)
            cand = np.array([j0, j1], dtype=np.int64)
            d = se3_metric(c0, q0, self._c[cand], self._q[cand], self.radius)
            k = int(np.argmin(d))
            if d[k] < best_d:
                best_i, best_d = int(cand[k]), float(d[k])
            # Every point nearer than best_d lies in one of the two embedded balls.
            r = best_d * (1.0 + 1e-12) + 1e-12
            balls = self._kd.query_ball_point(np.stack([e_pos, e_neg]), r)
            idx = np.fromiter((i for b in balls for i in b), dtype=np.int64)
            if idx.size:
                d = se3_metric(c0, q0, self._c[idx], self._q[idx], self.radius)
                k = int(np.argmin(d))
                if d[k] < best_d:
                    best_i, best_d = int(idx[k]), float(d[k])
        return int(self._ids[best_i]), best_d

    def _metric_rows(
        self, c0: NDArray[np.float64], q0: NDArray[np.float64], lo: int, hi: int
    ) -> NDArray[np.float64]:
        """``se3_metric`` from (c0, q0) to rows lo..hi with its bits, in place on the centres'
        coordinate rows: ``sqrt(dx^2 + dy^2 + dz^2) + r * 2 acos(min(|q . q0|, 1))``."""
        d = self._ct[:, lo:hi] - c0.reshape(3, 1)
        np.multiply(d, d, out=d)
        dist = d[0] + d[1]  # numpy's norm adds a row's squares in this order
        np.add(dist, d[2], out=dist)
        np.sqrt(dist, out=dist)
        ang = self._q[lo:hi] @ q0
        np.abs(ang, out=ang)
        np.minimum(ang, 1.0, out=ang)
        np.arccos(ang, out=ang)
        np.multiply(ang, 2.0 * self.radius, out=ang)  # = r * (2 a): scaling by 2 is exact
        return np.add(dist, ang, out=dist)

    def brute_force(self, center: ArrayLike, quat: ArrayLike) -> tuple[int, float]:
        """Reference answer by a full linear scan (for tests)."""
        c0 = np.asarray(center, dtype=np.float64)
        q0 = np.asarray(quat, dtype=np.float64)
        d = se3_metric(c0, q0, self._c[: self._n], self._q[: self._n], self.radius)
        j = int(np.argmin(d))
        return int(self._ids[j]), float(d[j])
