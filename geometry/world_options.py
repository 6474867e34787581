"""The ``[world]`` table of a problem file: the workbench, open meshes, the reference point.

::

    [world]
    workbench = true              # false: no workbench (OMPL.app problems have none)
    # workbench_z_mm = -12.5      # its top (default: the lowest point of the static bodies)
    open_meshes = "surface"       # or "error": refuse bodies that are not closed solids
    reference_point = "bbox"      # the body point the bounds constrain and the motion
                                  # between two poses moves straight: "bbox" (centre of
                                  # the moving mesh's bounding box), "origin" (its local
                                  # frame's origin: OMPL.app's robot frame) or [x, y, z]

Open meshes (``"surface"``): a body that is not a closed solid (a triangle soup) is
checked by its surface only: collisions, distances and certified motions; no volumes,
so a pose with a piece wholly inside such a body, or touching told from penetrating,
cannot be seen. plan.json and the messages say which bodies were checked that way.

A scene that is an OMPL.app ``.cfg`` defaults to OMPL.app's conventions
(``OMPLAPP_WORLD``: no workbench, the robot frame's origin as reference point).

``WorldOptions`` is plain data; ``read_world_options`` validates a TOML table (an
``InputError`` naming the key and value), ``to_json``/``from_json`` round-trip it
through plan.json (``world``), so verify and render rebuild the same world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from geometry.errors import InputError

__all__ = [
    "OMPLAPP_WORLD",
    "OPEN_MESH_POLICIES",
    "WORLD_KEYS",
    "WorldOptions",
    "defaults_for_scene",
    "read_world_options",
]

OPEN_MESH_POLICIES = ("surface", "error")
REFERENCE_NAMES = ("bbox", "origin")
WORLD_KEYS = ("workbench", "workbench_z_mm", "open_meshes", "reference_point")


@dataclass(frozen=True)
class WorldOptions:
    """How the world is built: ``workbench`` on or off and its top ``workbench_z`` (mm;
    None: the static bodies' lowest point), the ``open_meshes`` policy, and the
    ``reference_point`` ("bbox", "origin" or a local point in mm)."""

    workbench: bool = True
    workbench_z: float | None = None
    open_meshes: str = "surface"
    reference_point: str | tuple[float, float, float] = "bbox"

    def __post_init__(self) -> None:
        if self.open_meshes not in OPEN_MESH_POLICIES:
            raise ValueError(f"open_meshes must be one of {OPEN_MESH_POLICIES}")
        if isinstance(self.reference_point, str) and self.reference_point not in REFERENCE_NAMES:
            raise ValueError(f"reference_point must be one of {REFERENCE_NAMES} or a point")
        if self.workbench_z is not None and not self.workbench:
            raise ValueError("workbench_z needs workbench = true")

    def reference_point_local(self) -> tuple[float, float, float] | None:
        """The local reference point (mm): None for "bbox" (the world's default, the
        centre of the moving mesh's bounding box), else the point."""
        if self.reference_point == "bbox":
            return None
        if self.reference_point == "origin":
            return (0.0, 0.0, 0.0)
        x, y, z = (float(c) for c in self.reference_point)
        return (x, y, z)

    def to_json(self) -> dict[str, Any]:
        """The options as plan.json's ``world`` object."""
        ref = self.reference_point
        return {
            "workbench": self.workbench,
            "workbench_z_mm": self.workbench_z,
            "open_meshes": self.open_meshes,
            "reference_point": ref if isinstance(ref, str) else [float(c) for c in ref],
        }

    @classmethod
    def from_json(cls, data: Any, where: str) -> WorldOptions:
        """The options of plan.json's ``world`` object (InputError naming ``where``)."""
        if not isinstance(data, dict):
            raise InputError(f"{where} must be an object, got {data!r}")
        table = {k: v for k, v in data.items() if k in WORLD_KEYS and v is not None}
        return read_world_options(where, table)


#: the world of an OMPL.app problem: no workbench, surfaces only, the robot frame's origin
OMPLAPP_WORLD = WorldOptions(workbench=False, open_meshes="surface", reference_point="origin")


def defaults_for_scene(scene: Any) -> WorldOptions:
    """The defaults of a scene source: OMPL.app's conventions for a ``.cfg``, else ours."""
    return OMPLAPP_WORLD if str(scene).lower().endswith(".cfg") else WorldOptions()


def _bool(src: str, key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise InputError(f"{src}: world.{key} must be true or false, got {value!r}")
    return value


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def read_world_options(src: str, table: Any, defaults: WorldOptions | None = None) -> WorldOptions:
    """Validate a ``[world]`` table of ``src`` into WorldOptions (keys not given keep
    ``defaults``' values); InputError naming the key and value."""
    base = WorldOptions() if defaults is None else defaults
    if not isinstance(table, dict):
        raise InputError(f"{src}: [world] must be a table, got {table!r}")
    for k in table:
        if k not in WORLD_KEYS:
            raise InputError(
                f"{src}: unknown key 'world.{k}' (allowed: {', '.join(sorted(WORLD_KEYS))})"
            )
    bench = _bool(src, "workbench", table["workbench"]) if "workbench" in table else base.workbench
    z = base.workbench_z if bench else None
    if "workbench_z_mm" in table:
        z = table["workbench_z_mm"]
        if not _finite(z):
            raise InputError(f"{src}: world.workbench_z_mm must be a finite number, got {z!r}")
        if not bench:
            raise InputError(f"{src}: world.workbench_z_mm = {z!r} needs world.workbench = true")
        z = float(z)
    policy = table.get("open_meshes", base.open_meshes)
    if policy not in OPEN_MESH_POLICIES:
        raise InputError(
            f"{src}: world.open_meshes must be one of {OPEN_MESH_POLICIES}, got {policy!r}"
        )
    ref: Any = table.get("reference_point", base.reference_point)
    if isinstance(ref, list):
        if len(ref) != 3 or not all(_finite(c) for c in ref):
            raise InputError(
                f'{src}: world.reference_point must be "bbox", "origin" or 3 finite '
                f"numbers, got {ref!r}"
            )
        ref = tuple(float(c) for c in ref)
    elif not (isinstance(ref, tuple) or ref in REFERENCE_NAMES):
        raise InputError(
            f'{src}: world.reference_point must be "bbox", "origin" or [x, y, z], got {ref!r}'
        )
    return WorldOptions(bench, z, policy, ref)
