"""What the world can check, said truthfully: open surfaces, the workbench, a touching start.

A closed solid has an inside; an open mesh (a triangle soup) only has a surface. With an
open body or obstacle, collisions, distances and certified motions are still exact (they
are surface queries), but a volume cannot be computed: touching cannot be told from
penetrating, and a piece wholly inside another body is not seen. ``surface_note`` says
so in one line, ``world_record`` writes it into plan.json (``world``), and
``check_start_contact`` refuses a colliding start with a message that claims only what
was measured (the workbench's depth is exact for any body: it is a half-space).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from geometry.collision.meshes import WORKBENCH
from geometry.errors import InputError
from geometry.scene_sources import source_kind

if TYPE_CHECKING:
    from geometry.collision import CollisionWorld
    from geometry.collision.contacts import ContactReport
    from planner.problem import Problem
    from planner.world_setup import BuiltWorld

__all__ = ["SURFACE_CHECKS", "check_start_contact", "surface_note", "world_record"]

#: what is checked on an open surface
SURFACE_CHECKS = "their surfaces only (collisions, distances and certified motions)"
#: what cannot be checked there
NOT_CHECKED = (
    "no volumes: touching is not told from penetrating, and a piece wholly inside "
    "another body is not seen"
)


def _are(names: list[str]) -> str:
    return f"{', '.join(names)} {'is an open surface' if len(names) == 1 else 'are open surfaces'}"


def surface_note(world: CollisionWorld) -> str | None:
    """One line on the open surfaces of ``world`` (None when every body is a solid)."""
    opened = world.open_meshes
    if not opened:
        return None
    return f"{_are(opened)} (not closed solids): checked by {SURFACE_CHECKS}; {NOT_CHECKED}"


def check_start_contact(world: CollisionWorld, report: ContactReport) -> None:
    """InputError for a colliding start that no release can leave: below the workbench
    top (by its exact depth), penetrating a solid (by its exact volume), or touching an
    open surface (which cannot be told from penetrating it). Returns when the start only
    touches solids (or the bench top), which the release may leave."""
    from geometry.collision.release import VOLUME_TOL_MM3

    if world.workbench and WORKBENCH in report.colliding:
        depth = report.get(WORKBENCH).depth_mm or 0.0
        if depth > 0.0:
            raise InputError(
                f"start: the body reaches {depth:.6g} mm below the workbench top "
                f"(z = {world.bench_z:.6g} mm): it penetrates the workbench"
            )
    meshes = [n for n in report.colliding if n != WORKBENCH]
    if not world.volume_defined(report.colliding):
        opened = [n for n in [world.moving_name, *meshes] if not world.is_closed(n)]
        raise InputError(
            f"start: the body's surface meets {', '.join(report.colliding)}; {_are(opened)}, "
            "so touching cannot be told from penetrating and no release out of a touching "
            "start is planned: move the start clear of it"
        )
    vol = report.intersection_volume_mm3
    if vol is not None and vol > VOLUME_TOL_MM3:
        raise InputError(
            f"start: the body penetrates {', '.join(meshes or report.colliding)} "
            f"(intersection volume {vol:.6g} mm^3)"
        )


def world_record(problem: Problem, built: BuiltWorld) -> dict[str, Any]:
    """plan.json's ``world``: the options, the scene source and its kind, the workbench
    top used (None: no workbench), the open surfaces and what was checked on them."""
    world = built.world
    opened = world.open_meshes
    return {
        **problem.world.to_json(),
        "scene_source": str(built.scene.path),
        "scene_kind": source_kind(built.scene.path),
        "bodies": [b.name for b in built.scene.bodies],
        "workbench_top_mm": world.bench_z if world.workbench else None,
        "open_surfaces": opened,
        "surface_only": bool(opened),
        "checked_on_open_surfaces": SURFACE_CHECKS if opened else None,
        "not_checked": NOT_CHECKED if opened else None,
    }
