"""``tree.npz``: both RRT trees of a plan (vertex poses and parent indices), the raw and
the solution path, and the interpolation reference point.

Arrays (``KEYS``): ``start_tree_poses (N, 7)``, ``start_tree_parents (N,)`` (-1 for the
root), ``goal_tree_poses (K, 7)``, ``goal_tree_parents (K,)``, ``raw_path (M, 7)`` and
``solution_path (L, 7)`` (each empty, (0, 7), when the run found no path, else at least
two poses) and ``reference_point (3,)`` (local mm). Poses follow ``path.csv`` and its
quaternion rule (``geometry.formats.poses``). Reading raises
``geometry.errors.InputError`` naming the file and the array.
"""

from __future__ import annotations

import io
import os
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from geometry.errors import InputError
from geometry.formats.atomic import write_bytes_atomic
from geometry.formats.poses import unit_quaternions

Array = NDArray[np.float64]

KEYS = (
    "start_tree_poses",
    "start_tree_parents",
    "goal_tree_poses",
    "goal_tree_parents",
    "raw_path",
    "solution_path",
    "reference_point",
)

__all__ = ["KEYS", "TreeFile", "read_tree", "write_tree"]


@dataclass(frozen=True)
class TreeFile:
    """The arrays of a tree.npz (see the module docstring)."""

    start_poses: Array
    start_parents: NDArray[np.int64]
    goal_poses: Array
    goal_parents: NDArray[np.int64]
    raw_path: Array
    solution_path: Array
    reference_point: Array

    def arrays(self) -> dict[str, NDArray[np.generic]]:
        """The arrays under their file keys (poses float64, parents int64)."""
        return {
            "start_tree_poses": np.asarray(self.start_poses, dtype=np.float64),
            "start_tree_parents": np.asarray(self.start_parents, dtype=np.int64),
            "goal_tree_poses": np.asarray(self.goal_poses, dtype=np.float64),
            "goal_tree_parents": np.asarray(self.goal_parents, dtype=np.int64),
            "raw_path": np.asarray(self.raw_path, dtype=np.float64).reshape(-1, 7),
            "solution_path": np.asarray(self.solution_path, dtype=np.float64).reshape(-1, 7),
            "reference_point": np.asarray(self.reference_point, dtype=np.float64).reshape(3),
        }


def write_tree(path: str | os.PathLike[str], tree: TreeFile) -> None:
    """Write ``tree`` to ``path`` atomically (ValueError when it would not read back)."""
    arrays = tree.arrays()
    _check(arrays, ValueError, "tree")
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    write_bytes_atomic(path, buf.getvalue())


def read_tree(path: str | os.PathLike[str]) -> TreeFile:
    """Read a tree.npz; InputError naming the file and the array for a missing or
    unreadable file, a missing array, a wrong shape, a parent index out of range, a
    non-finite value or a quaternion refused by the rule."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: file not found (run `make plan` first)")
    try:
        with np.load(p, allow_pickle=False) as z:
            missing = [k for k in KEYS if k not in z.files]
            if missing:
                raise InputError(f"{p}: missing arrays {missing}")
            arrays = {k: np.asarray(z[k]) for k in KEYS}
    except (
        OSError,
        ValueError,
        EOFError,
        zipfile.BadZipFile,
        zlib.error,
        NotImplementedError,  # a corrupted member's compression method
        MemoryError,  # a corrupted array header's shape
    ) as exc:
        raise InputError(f"{p}: cannot read: {exc or type(exc).__name__}") from exc
    _check(arrays, InputError, str(p))
    for key in ("start_tree_poses", "goal_tree_poses", "raw_path", "solution_path"):
        a = arrays[key].astype(np.float64)
        a[:, 3:] = unit_quaternions(a[:, 3:], str(p), lambda i, key=key: f"{key}[{i}]")
        arrays[key] = a
    return TreeFile(
        start_poses=arrays["start_tree_poses"],
        start_parents=arrays["start_tree_parents"].astype(np.int64),
        goal_poses=arrays["goal_tree_poses"],
        goal_parents=arrays["goal_tree_parents"].astype(np.int64),
        raw_path=arrays["raw_path"],
        solution_path=arrays["solution_path"],
        reference_point=arrays["reference_point"].astype(np.float64).reshape(3),
    )


def _check(arrays: dict[str, NDArray[np.generic]], error: type[Exception], name: str) -> None:
    """Raise ``error`` (message starting with ``name``) for any malformed array."""
    for side in ("start", "goal"):
        poses = arrays[f"{side}_tree_poses"]
        parents = arrays[f"{side}_tree_parents"]
        if poses.ndim != 2 or poses.shape[1] != 7 or len(poses) == 0:
            raise error(f"{name}: {side}_tree_poses is empty or not (N, 7): {poses.shape}")
        if parents.shape != (len(poses),) or not np.issubdtype(parents.dtype, np.integer):
            raise error(
                f"{name}: {side}_tree_parents shape {parents.shape} ({parents.dtype}), "
                f"expected ({len(poses)},) integers"
            )
        if np.any(parents >= len(poses)) or np.any(parents < -1):
            raise error(f"{name}: {side}_tree_parents has out-of-range indices")
    for key in ("raw_path", "solution_path"):
        a = arrays[key]
        if a.ndim != 2 or a.shape[1] != 7 or len(a) == 1:
            raise error(f"{name}: {key} must be (M, 7) with M = 0 or M >= 2, got {a.shape}")
    ref = arrays["reference_point"]
    if ref.shape != (3,):
        raise error(f"{name}: reference_point shape {ref.shape}, expected (3,)")
    for key in KEYS:
        a = arrays[key]
        if not np.issubdtype(a.dtype, np.number) or not np.all(np.isfinite(a)):
            raise error(f"{name}: {key} has non-finite or non-numeric values")
