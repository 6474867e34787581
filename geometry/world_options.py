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

from dataclasses import dataclass, replace
from typing import Any

from geometry.errors import InputError
from geometry.schema import (
    MAX_COORDINATE_MM,
    Choice,
    Flag,
    NameOrPoint,
    Number,
    check_fields,
    declared,
    option,
    read_section,
)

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


@dataclass(frozen=True)
class WorldOptions:
    """How the world is built (``[world]``), each option declared once
    (``geometry.schema``): ``workbench`` on or off and its top ``workbench_z`` (mm; None:
    the static bodies' lowest point), the ``open_meshes`` policy, and the
    ``reference_point`` ("bbox", "origin" or a local point in mm)."""

    workbench: bool = option(
        "workbench", True, Flag(), help="a workbench under the scene (false: none)"
    )
    workbench_z: float | None = option(
        "workbench_z_mm",
        None,
        Number(-MAX_COORDINATE_MM, MAX_COORDINATE_MM),
        unit="mm",
        help="the workbench's top (needs workbench = true)",
        none_means="the lowest point of the static bodies",
    )
    open_meshes: str = option(
        "open_meshes",
        "surface",
        Choice(OPEN_MESH_POLICIES),
        help="a body that is not a closed solid: checked by its surface, or refused",
    )
    reference_point: str | tuple[float, float, float] = option(
        "reference_point",
        "bbox",
        NameOrPoint(REFERENCE_NAMES),
        unit="mm",
        help="the body point the bounds constrain and the motion moves straight: the "
        "centre of the moving mesh's box, its frame's origin, or a local point",
    )

    def __post_init__(self) -> None:
        check_fields(self)
        if self.workbench_z is not None and not self.workbench:
            raise ValueError(
                f"world.workbench_z_mm = {self.workbench_z!r} needs world.workbench = true"
            )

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


#: the [world] table's keys
WORLD_KEYS = tuple(opt.key for _, opt, _ in declared(WorldOptions))


def read_world_options(src: str, table: Any, defaults: WorldOptions | None = None) -> WorldOptions:
    """Validate a ``[world]`` table of ``src`` into WorldOptions (keys not given keep
    ``defaults``' values; without a workbench, no workbench top); InputError naming the
    file, the key and the value."""
    base = WorldOptions() if defaults is None else defaults
    kwargs = read_section(WorldOptions, table, src, "world")
    if not kwargs.get("workbench", base.workbench) and "workbench_z" not in kwargs:
        kwargs["workbench_z"] = None
    try:
        return replace(base, **kwargs)
    except ValueError as e:  # the workbench top without a workbench
        raise InputError(f"{src}: {e}") from None
