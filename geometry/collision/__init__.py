"""The collision world of one moving body, the certificate of its motions, and the release
out of a touching start.

Modules, each importing only those above it (no cycle)::

    meshes       FCL BVHs, manifold3d solids, pose transforms, the WORKBENCH name
    contacts     contact reports (which obstacles, where, how much volume)
    pieces       exact overlaps of a body's pieces (``geometry.solids``) with obstacles
    queries      WorldQueries: the query layer the certificate needs from a world
    backends     python-fcl / coal distance backends over a WorldQueries
    certificate  certified and discrete motion checks over a WorldQueries and a backend
    world        CollisionWorld: builds the world from a scene or meshes, implements
                 the queries, contacts, volumes, pieces and motion checks
    separation   first-order separation at a touching pose (feature pairs, LP twist)
    release      the release out of the touching start and its proof

``from geometry.collision import CollisionWorld`` is the public entry; the names below
are loaded on first use, so importing a submodule does not load python-fcl or trimesh.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from geometry.collision.certificate import MotionCheck
    from geometry.collision.contacts import ContactReport, ObstacleContact, contact_regions
    from geometry.collision.meshes import WORKBENCH, bvh_model, to_manifold
    from geometry.collision.release import (
        FIRST_PART_MM,
        TARGET_CLEARANCE_MM,
        VOLUME_TOL_MM3,
        ReleaseError,
        ReleaseSegment,
        certify_release_motion,
        find_release,
    )
    from geometry.collision.world import DEFAULT_MOVING, CollisionWorld

_PUBLIC = {
    "CollisionWorld": "world",
    "DEFAULT_MOVING": "world",
    "MotionCheck": "certificate",
    "ContactReport": "contacts",
    "ObstacleContact": "contacts",
    "contact_regions": "contacts",
    "WORKBENCH": "meshes",
    "bvh_model": "meshes",
    "to_manifold": "meshes",
    "ReleaseSegment": "release",
    "ReleaseError": "release",
    "find_release": "release",
    "certify_release_motion": "release",
    "FIRST_PART_MM": "release",
    "TARGET_CLEARANCE_MM": "release",
    "VOLUME_TOL_MM3": "release",
}

__all__ = [
    "CollisionWorld",
    "DEFAULT_MOVING",
    "MotionCheck",
    "ContactReport",
    "ObstacleContact",
    "contact_regions",
    "WORKBENCH",
    "bvh_model",
    "to_manifold",
    "ReleaseSegment",
    "ReleaseError",
    "find_release",
    "certify_release_motion",
    "FIRST_PART_MM",
    "TARGET_CLEARANCE_MM",
    "VOLUME_TOL_MM3",
]


def __getattr__(name: str) -> Any:
    """Load a public name from its module on first use."""
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"{__name__}.{module}"), name)
