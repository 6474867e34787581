"""The native checks (``cpp/*.cpp``): loaded, self-checked, or off.

Two modules: ``_motion_check`` (the planner's discrete checks: FCL BVHs, python-fcl's
verdicts) and ``_margin_sweep`` (the certificate's margin sweep: coal, ``CoalBackend``'s
threshold tests). ``load()`` returns both when they are built (``make native``), agree
with the Python arithmetic bit for bit (``self_check``: random motions through
``geometry.pose.MotionSamples`` and ``MotionInterpolator`` and the bench bound, whose
numpy reductions and sines depend on numpy's build and the CPU) and are not turned off by
``SM465_NATIVE=0``; else None, and ``status()`` says why. ``NativeChecker`` is one
world's native BVHs: ``CollisionWorld`` makes one when the modules load; its verdicts are
``is_free``'s (the tests compare them pose by pose near contact) and the poses it cannot
decide as ``is_free`` does come back to Python.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.collision import native_build
from geometry.pose import (
    MotionInterpolator,
    MotionSamples,
    reference_point_world,
    rotation_z_row,
)

#: environment switch: "0" turns the native checks off (the Python checks run)
ENV_SWITCH = "SM465_NATIVE"
SELF_CHECK_MOTIONS = 60
#: the most steps a native discrete check takes (motion_check.cpp's limit); past it the
#: Python check runs (and meets its own memory limits)
MAX_STEPS = 1 << 24

_state: dict[str, Any] = {}


@dataclass(frozen=True)
class NativeModules:
    """The two loaded modules."""

    motion: ModuleType
    sweep: ModuleType


def _import(name: str, path: str) -> ModuleType:
    loader = importlib.machinery.ExtensionFileLoader(name, path)
    spec = importlib.util.spec_from_file_location(name, path, loader=loader)
    assert spec is not None
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def self_check(mods: Any, motions: int = SELF_CHECK_MOTIONS, seed: int = 0) -> str:
    """Compare the modules' poses and bench bound with the Python arithmetic on random
    motions (general, nearly equal and opposite-sign quaternions, 2 to 40 steps); return
    "" when every bit agrees, else what differed."""
    rng = np.random.default_rng(seed)
    ref = rng.normal(size=3) * 50.0
    for i in range(motions):
        a, b = rng.normal(size=7) * 100.0, rng.normal(size=7) * 100.0
        a[3:] /= np.linalg.norm(a[3:])
        b[3:] /= np.linalg.norm(b[3:])
        if i % 3 == 1:  # nearly equal orientations: the slerp's linear branch
            b[3:] = a[3:] + rng.normal(size=4) * 1e-9
            b[3:] /= np.linalg.norm(b[3:])
        if i % 5 == 2:
            b[3:] = -b[3:]
        n = int(rng.integers(2, 41))
        ca, cb = reference_point_world(a, ref), reference_point_world(b, ref)
        ours = np.array(mods.motion.samples(a, b, None, None, n, ref))
        first = MotionSamples(a, b, n, ref, ca, cb)
        batch = MotionSamples(a, b, n, ref, ca, cb)
        batch.pose(1)
        for poses in ([first.pose(k) for k in range(1, n)], [batch.pose(k) for k in range(1, n)]):
            if not np.array_equal(ours, np.array(poses)):
                return f"motion {i} ({n} steps): a pose's bits differ from MotionSamples'"
        s = float(rng.uniform(0.0, 1.0))
        line = MotionInterpolator(a, b, ref, ca, cb).floats(s)[0]
        if list(mods.sweep.line_pose(a, b, ca, cb, ref, s)) != line:
            return f"motion {i} at s = {s}: a pose's bits differ from MotionInterpolator's"
        pad, bench = float(rng.uniform(1.0, 300.0)), float(rng.normal() * 100.0)
        row = np.array(rotation_z_row(*a[3:].tolist()))  # CollisionWorld.bench_distance_lb
        if mods.sweep.bench_lb(a, ref, pad, bench) != float(a[2] + row.dot(ref)) - pad - bench:
            return f"motion {i}: the bench bound's bits differ from bench_distance_lb's"
    return ""


def load() -> NativeModules | None:
    """The self-checked native modules, or None (``status()`` says why); loaded once."""
    if "modules" in _state:
        return _state["modules"]
    mods, why = None, ""
    if os.environ.get(ENV_SWITCH, "1") == "0":
        why = f"off ({ENV_SWITCH}=0)"
    else:
        paths = native_build.module_paths()
        if not all(p.is_file() for p in paths.values()):
            why = "not built (make native)"
        else:
            try:
                loaded = {name: _import(name, str(p)) for name, p in paths.items()}
                mods = NativeModules(loaded["_motion_check"], loaded["_margin_sweep"])
            except ImportError as exc:
                why = f"does not load: {exc}"
            if mods is not None:
                why = self_check(mods)
                if why:
                    mods, why = None, f"off: {why}"
    _state["modules"], _state["status"] = mods, why or "on"
    return mods


def status() -> str:
    """ "on", or why the native checks are off (after ``load()``)."""
    load()
    return str(_state["status"])


def reset() -> None:
    """Forget the loaded modules (tests switch ``SM465_NATIVE``)."""
    _state.clear()


@contextmanager
def switched(on: bool) -> Iterator[None]:
    """Within: ``SM465_NATIVE`` set on or off and the modules loaded afresh (worlds built
    inside get the native checks or not); the switch and the loader as they were after."""
    old = os.environ.get(ENV_SWITCH)
    os.environ[ENV_SWITCH] = "1" if on else "0"
    reset()
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(ENV_SWITCH, None)
        else:
            os.environ[ENV_SWITCH] = old
        reset()


def world_status(world: Any) -> str:
    """ "on" when ``world`` checks natively, else why not ("off" for a world without them
    while the modules are on, e.g. a test's stand-in)."""
    if getattr(world, "native_checker", None) is not None:
        return "on"
    why = status()
    return "off" if why == "on" else why


Table = tuple[NDArray[np.float64], NDArray[np.int32]]


class NativeChecker:
    """One world's moving body and obstacles as native BVHs, with the bench bound.

    ``pose_status`` / ``motion_status``: 0 free, 1 blocked, 2 undecided (Python's
    ``is_free`` decides that pose); see ``motion_check.cpp``. ``sweeper()``: the same
    meshes for the certificate's margin sweep.
    """

    max_steps = MAX_STEPS

    def __init__(
        self,
        mods: NativeModules,
        moving: tuple[NDArray[np.float64], NDArray[np.int64]],
        obstacles: Sequence[tuple[NDArray[np.float64], NDArray[np.int64]]],
        bench: tuple[ArrayLike, float, float],
        stats: dict[str, int],
        decide: Callable[[Any], bool],
    ) -> None:
        """Native BVHs of the moving mesh (local frame) and each obstacle (world frame),
        as (vertices, faces); ``bench``: the bench bound's reference point, padded radius
        and bench height; ``stats``: the world's counters (pose checks and FCL calls are
        added); ``decide``: the world's Python verdict on a pose handed back."""
        self._mods = mods
        self._moving = _table(*moving)
        self._obstacles = [_table(verts, faces) for verts, faces in obstacles]
        self._ref = np.asarray(bench[0], np.float64).copy()
        self._pad, self._bench = float(bench[1]), float(bench[2])
        self._stats, self._decide = stats, decide
        world = mods.motion.world_new(*self._moving, self._ref, self._pad, self._bench)
        for table in self._obstacles:
            mods.motion.add_obstacle(world, *table)
        self._world = world
        self._sweeper: NativeSweep | None = None
        pose_status, motion_status = mods.motion.pose_status, mods.motion.motion_status
        self.pose_status = lambda pose: pose_status(world, pose)
        self.motion_status = lambda a, b, ca, cb, n, pos: motion_status(world, a, b, ca, cb, n, pos)

    def pose_free(self, pose: ArrayLike) -> bool | None:
        """The verdict on one pose (True: free), or None when Python must decide it (near
        the bench, a non-finite pose, not 7 floats); its FCL calls are counted."""
        try:
            status, calls = self.pose_status(pose)
        except (TypeError, ValueError):  # not 7 floats: the Python check says why
            return None
        self._stats["collide_calls"] += calls
        return None if status == 2 else status == 0

    def motion_free(
        self,
        a: ArrayLike,
        b: ArrayLike,
        ca: ArrayLike | None,
        cb: ArrayLike | None,
        n: int,
        skip_end: bool,
    ) -> tuple[bool, int]:
        """The discrete check of a -> b at ``n`` steps (b first unless ``skip_end``, then
        the samples in bisection order; ``ca``/``cb`` the ends' world reference points or
        None; ``MotionValidator.discrete``'s poses): (every checked pose free, poses
        checked). A pose handed back (the bench's hull test) is decided in Python; the
        pose checks and FCL calls are counted."""
        motion_status, stats = self.motion_status, self._stats
        pos = 1 if skip_end else 0
        checked_all = 0
        while True:
            status, pos, checked, calls, pose = motion_status(a, b, ca, cb, n, pos)
            checked_all += checked
            stats["collide_calls"] += calls
            stats["pose_checks"] += checked
            if status != 2:
                return status == 0, checked_all
            if not self._decide(pose):
                return False, checked_all
            pos += 1

    def sweeper(self) -> NativeSweep:
        """The certificate's native margin sweep over the same meshes (built once)."""
        if self._sweeper is None:
            self._sweeper = NativeSweep(
                self._mods.sweep, self._moving, self._obstacles, self._ref, self._pad, self._bench
            )
        return self._sweeper


class NativeSweep:
    """``certificate._margin_sweep``'s threshold tests in native code (``margin_sweep.cpp``:
    coal models of the world's meshes, ``CoalBackend.clear_by``'s tests)."""

    def __init__(
        self,
        module: ModuleType,
        moving: Table,
        obstacles: Sequence[Table],
        reference_point: NDArray[np.float64],
        radius_pad: float,
        bench_z: float,
    ) -> None:
        """The coal models of the moving mesh and the obstacles (``_table`` arrays)."""
        world = module.world_new(*moving, list(obstacles), reference_point, radius_pad, bench_z)
        sweep = module.sweep
        self.run: Callable[..., tuple[int, float, float, float, int, float, Any]] = (
            lambda ends, motion, constants, state: sweep(world, ends, motion, constants, state)
        )


def _table(verts: NDArray[np.float64], faces: NDArray[np.int64]) -> Table:
    return (
        np.ascontiguousarray(verts, dtype=np.float64),
        np.ascontiguousarray(faces, dtype=np.int32),
    )
