"""Collision benchmark on the transmission: µs per discrete check, clearance query and
certified motion, python-fcl and coal side by side. Prints a table and writes JSON.

Usage: python -m benchmarks.collision [--scene build/scene.json] [--out bench/collision.json]
                                         [--repeat 5] [--poses 300]
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import fcl
import numpy as np

from geometry.arguments import ArgumentParser
from geometry.collision import CollisionWorld
from geometry.collision.backends import CoalBackend, FclBackend, coal_available
from geometry.collision.certificate import certify_motion
from geometry.formats.atomic import write_text_atomic
from geometry.formats.jsonio import json_text
from geometry.pose import (
    make_pose,
    pose_from_reference,
    quat_multiply,
    reference_point_world,
)


def time_us(fn: Callable[[], Any], repeat: int) -> float:
    """Median wall time of ``fn()`` in µs over ``repeat`` runs (after one warm-up)."""
    fn()
    runs = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        runs.append((time.perf_counter() - t) * 1e6)
    return statistics.median(runs)


def per_call_us(fn: Callable[[Any], Any], items: list[Any]) -> float:
    """Mean µs of ``fn(item)`` over the items."""
    t = time.perf_counter()
    for it in items:
        fn(it)
    return (time.perf_counter() - t) * 1e6 / max(1, len(items))


def sample_poses(world: CollisionWorld, n: int, seed: int = 1) -> dict[str, list]:
    """Pose sets: free in the case near the start (lifted 5-20 mm, turned <= 3 degrees),
    free above the case (random orientation), colliding (random in the case)."""
    rng = np.random.default_rng(seed)
    c0 = reference_point_world(world.start_pose, world.reference_point)
    sets: dict[str, list] = {"free in the case": [], "free above the case": [], "colliding": []}
    for _ in range(100 * n):
        if all(len(v) >= n for v in sets.values()):
            break
        kind = rng.integers(3)
        if kind == 0:
            c = c0 + rng.uniform((-5.0, -5.0, 5.0), (5.0, 5.0, 20.0))
            axis = rng.normal(size=3)
            ang = rng.uniform(0.0, math.radians(3.0))
            dq = np.concatenate(
                [[math.cos(ang / 2)], math.sin(ang / 2) * axis / np.linalg.norm(axis)]
            )
            q = quat_multiply(dq, world.start_pose[3:7])
        else:
            lo, hi = (
                ((-100, -60, 500), (100, 60, 700))
                if kind == 1
                else ((-120, -70, 60), (120, 70, 300))
            )
            c = rng.uniform(lo, hi)
            q = rng.normal(size=4)
        p = pose_from_reference(c, q / np.linalg.norm(q), world.reference_point)
        free = world.is_free(p)
        name = (
            "colliding"
            if not free
            else ("free in the case" if kind == 0 else "free above the case" if kind == 1 else None)
        )
        if name is not None and len(sets[name]) < n:
            sets[name].append(p)
    return sets


def transmission_motions(world: CollisionWorld) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Named motions on the SM-465 (poses relative to the start)."""
    s = world.start_pose

    def up(dz: float, dx: float = 0.0) -> np.ndarray:
        p = s.copy()
        p[0] += dx
        p[2] += dz
        return p

    far_a = make_pose((-100.0, 0.0, 700.0), s[3:])
    far_b = make_pose((100.0, 60.0, 800.0), (0.9, 0.1, 0.4, 0.1))
    return {
        "free short (lift 6 -> 10 mm, near contact)": (up(6.0), up(10.0)),
        "free long (lifted 10 mm, 25 mm along -x)": (up(10.0), up(10.0, dx=-25.0)),
        "free long (far above the case, 250 mm + turn)": (far_a, far_b),
        "colliding short (lift 10 -> 0 at x-3)": (up(10.0), up(0.0, dx=-3.0)),
        "colliding long (lifted 10 -> assembled height, -30 mm x)": (up(10.0), up(0.0, dx=-30.0)),
    }


def bench(scene: Path, repeat: int, n_poses: int) -> dict[str, Any]:
    """Run every measurement; return the results dict."""
    world = CollisionWorld.from_scene(scene, certify_backend="fcl")
    sets = sample_poses(world, n_poses)
    out: dict[str, Any] = {
        "scene": str(scene),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "load_average": os.getloadavg()[0],
        "poses": {k: len(v) for k, v in sets.items()},
    }
    obs = (
        world._obstacle_objs["case"]
        if "case" in world._obstacle_objs
        else next(iter(world._obstacle_objs.values()))
    )
    req = fcl.CollisionRequest()

    def raw_collide(p: np.ndarray) -> None:
        world._place(p)
        fcl.collide(world._moving_obj, obs, req, fcl.CollisionResult())

    out["discrete_us"] = {f"is_free, {k}": per_call_us(world.is_free, v) for k, v in sets.items()}
    out["discrete_us"].update(
        {f"raw fcl.collide (case only), {k}": per_call_us(raw_collide, v) for k, v in sets.items()}
    )
    free_sets = {k: v for k, v in sets.items() if k != "colliding"}
    fb = FclBackend(world)
    q: dict[str, float] = {
        f"fcl distance (exact), {k}": per_call_us(fb.clearance_lb, v) for k, v in free_sets.items()
    }
    backends: dict[str, Any] = {"fcl": fb}
    if coal_available():
        cb = CoalBackend(world)
        backends["coal"] = cb
        for k, v in free_sets.items():
            q[f"coal distance (exact), {k}"] = per_call_us(cb.clearance_lb, v)
            for delta in (1.0, 5.0):
                q[f"coal clear_by {delta} mm, {k}"] = per_call_us(
                    lambda p, d=delta: cb.clear_by(p, d), v
                )
    out["clearance_us"] = q
    out["motion_us"] = bench_motions(world, backends, repeat)
    return out


def bench_motions(world: CollisionWorld, backends: dict[str, Any], repeat: int) -> dict[str, Any]:
    """µs per certified motion for every backend x method, plus the discrete check."""
    res: dict[str, Any] = {}
    for name, (a, b) in transmission_motions(world).items():
        row: dict[str, Any] = {}
        for bname, be in backends.items():
            for method in ("advance", "margin"):
                check = certify_motion(world, a, b, backend=be, method=method)
                us = time_us(
                    lambda a=a, b=b, be=be, m=method: certify_motion(
                        world, a, b, backend=be, method=m
                    ),
                    repeat,
                )
                row[f"{bname}/{method}"] = {
                    "us": us,
                    "free": check.free,
                    "queries": check.distance_queries,
                    "checks": check.checks,
                }
        disc = world.motion_is_free_discrete(a, b, 1.0)
        row["discrete 1 mm"] = {
            "us": time_us(lambda a=a, b=b: world.motion_is_free_discrete(a, b, 1.0), repeat),
            "free": disc.free,
            "checks": disc.checks,
        }
        res[name] = row
    return res


def print_report(out: dict[str, Any]) -> None:
    """Print the measurements as aligned tables."""
    for section in ("discrete_us", "clearance_us"):
        print(f"\n{section}:")
        for k, v in out[section].items():
            print(f"  {k:56s} {v:10.1f} µs")
    print("\ncertified motions (µs, queries, verdict):")
    for name, row in out["motion_us"].items():
        print(f"  {name}")
        for k, v in row.items():
            print(
                f"    {k:16s} {v['us']:10.0f} µs  {v.get('queries', v['checks']):5d} "
                f"{'free' if v['free'] else 'hit'}"
            )


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and save it."""
    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scene", default="build/scene.json")
    ap.add_argument("--out", default="bench/collision.json")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--poses", type=int, default=200)
    args = ap.parse_args(argv)
    out = bench(Path(args.scene), args.repeat, args.poses)
    print_report(out)
    write_text_atomic(args.out, json_text(out, default=float, indent=2) + "\n")
    print(f"\nwritten {args.out}")
    return 0 if all(math.isfinite(v) for v in out["discrete_us"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
