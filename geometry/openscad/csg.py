"""The CSG tree: plain frozen dataclasses between the OpenSCAD evaluator and the mesh builder.

The evaluator (``geometry.openscad.evaluator``) turns an OpenSCAD program into these nodes, with
every OpenSCAD-level decision already taken (fragment counts resolved from ``$fn``,
``$fa``, ``$fs``; angles in degrees converted to a matrix; colours resolved to RGBA
floats). The builder (``geometry.openscad.mesh_build``) turns them into manifold3d solids and
knows nothing of the language.

Units: millimetres. Matrices are 4x4 row-major tuples of tuples (world = M . local).
``number_problem`` tells whether a node's own numbers may reach the geometry kernels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

from geometry.openscad.limits import COORDINATE_RANGE, MAX_COORDINATE, Where, number_text

Matrix4 = tuple[tuple[float, float, float, float], ...]
RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class SourceRef:
    """Where a node came from: file path, 1-based line and column."""

    file: str
    line: int
    column: int


@dataclass(frozen=True)
class Node:
    """Base class of all CSG nodes; ``src`` points at the OpenSCAD statement."""

    src: SourceRef | None = field(default=None, kw_only=True, compare=False)


# ---- 3D primitives -------------------------------------------------------------------


@dataclass(frozen=True)
class Cube(Node):
    """Axis-aligned box of ``size`` (x, y, z); corner at origin unless ``center``."""

    size: tuple[float, float, float]
    center: bool = False


@dataclass(frozen=True)
class Sphere(Node):
    """OpenSCAD sphere of radius ``r`` with ``fragments`` segments per ring."""

    r: float
    fragments: int


@dataclass(frozen=True)
class Cylinder(Node):
    """OpenSCAD cylinder / cone frustum along +Z from z=0 to h (or centred), ``fragments`` sides.

    Vertex 0 of each ring lies at angle 0 (on +X).
    """

    h: float
    r1: float
    r2: float
    fragments: int
    center: bool = False


@dataclass(frozen=True)
class Polyhedron(Node):
    """Explicit polyhedron: points (x, y, z) and faces as index lists (OpenSCAD winding)."""

    points: tuple[tuple[float, float, float], ...]
    faces: tuple[tuple[int, ...], ...]


# ---- 2D primitives -------------------------------------------------------------------


@dataclass(frozen=True)
class Square(Node):
    """Rectangle of ``size`` (x, y); corner at origin unless ``center``."""

    size: tuple[float, float]
    center: bool = False


@dataclass(frozen=True)
class Circle(Node):
    """Regular ``fragments``-gon of circumradius ``r``, vertex 0 at angle 0."""

    r: float
    fragments: int


@dataclass(frozen=True)
class Polygon(Node):
    """Polygon from ``points``; ``paths`` None means one outline through all points in order.

    Outlines may wind either way; OpenSCAD fills with the even-odd rule.
    """

    points: tuple[tuple[float, float], ...]
    paths: tuple[tuple[int, ...], ...] | None = None


# ---- operations ----------------------------------------------------------------------


@dataclass(frozen=True)
class Group(Node):
    """Implicit union of children. ``module`` names the user module whose instance made it
    (None for plain groups and built-in blocks); body naming uses it."""

    children: tuple[Node, ...]
    module: str | None = None


@dataclass(frozen=True)
class Transform(Node):
    """Affine transform (translate, rotate, scale, mirror, multmatrix) applied to children."""

    matrix: Matrix4
    children: tuple[Node, ...]


@dataclass(frozen=True)
class Color(Node):
    """Colour (RGBA floats in 0..1) for the children; geometry unchanged."""

    rgba: RGBA
    children: tuple[Node, ...]


@dataclass(frozen=True)
class Boolean(Node):
    """``op`` is 'union', 'difference' (first child minus the rest) or 'intersection'."""

    op: str
    children: tuple[Node, ...]


@dataclass(frozen=True)
class Hull(Node):
    """Convex hull of the children (2D or 3D)."""

    children: tuple[Node, ...]


@dataclass(frozen=True)
class LinearExtrude(Node):
    """Extrude the 2D children along +Z by ``height``.

    ``twist`` in degrees, *clockwise* seen from +Z (OpenSCAD). ``slices`` is the count the
    user gave, or None: the builder then applies OpenSCAD 2021.01's default rule, which
    needs the 2D shape (its largest radius) and the special variables ``fn``, ``fa``, ``fs``
    in force at the statement. ``scale`` is the top scale (x, y).
    """

    height: float
    children: tuple[Node, ...]
    twist: float = 0.0
    slices: int | None = None
    scale: tuple[float, float] = (1.0, 1.0)
    center: bool = False
    fn: float = 0.0
    fa: float = 12.0
    fs: float = 2.0


@dataclass(frozen=True)
class RotateExtrude(Node):
    """Revolve the 2D children (x >= 0 half-plane) about Z by ``angle`` degrees.

    The fragment count depends on the shape's largest x, so the builder resolves it from
    ``fn``, ``fa``, ``fs`` (the special variables in force at the statement)."""

    children: tuple[Node, ...]
    angle: float = 360.0
    fn: float = 0.0
    fa: float = 12.0
    fs: float = 2.0


@dataclass(frozen=True)
class Projection(Node):
    """Project 3D children to the XY plane (``cut``: the z = 0 section only)."""

    children: tuple[Node, ...]
    cut: bool = False


@dataclass(frozen=True)
class Empty(Node):
    """No geometry (e.g. an ``if`` whose branch is not taken)."""


def where(node: Node | None) -> Where:
    """Where ``node``'s statement stands: (file, line, column), Nones if unknown."""
    src = getattr(node, "src", None)
    return (src.file, src.line, src.column) if src is not None else (None, None, None)


# ---- numbers the kernels accept ------------------------------------------------------

_NOT_NUMBERS = frozenset(
    {"children", "src", "module", "op", "center", "cut", "faces", "paths", "fragments", "slices"}
)
_ANY_SIZE = frozenset({"twist", "angle", "rgba", "fn", "fa", "fs"})  # finite is enough
_LABELS = {
    "matrix": "transform",
    "rgba": "colour",
    "r": "radius",
    "h": "height",
    "r1": "radius r1",
    "r2": "radius r2",
    "fn": "$fn",
    "fa": "$fa",
    "fs": "$fs",
}


def number_problem(node: Node) -> str | None:
    """What is wrong with the first number among ``node``'s own fields (not its children)
    that may not reach geometry, or None.

    Every number must be finite; lengths, coordinates, transform entries and scale
    factors must also lie within ±``MAX_COORDINATE``.
    """
    for f in fields(node):
        if f.name in _NOT_NUMBERS:
            continue
        bound = math.inf if f.name in _ANY_SIZE else MAX_COORDINATE
        bad = _first_bad(getattr(node, f.name), bound)
        if bad is None:
            continue
        label = _LABELS.get(f.name, f.name)
        if not math.isfinite(bad):
            return f"a non-finite number ({number_text(bad)}) in its {label}"
        return (
            f"{number_text(bad)} in its {label} is beyond the {COORDINATE_RANGE} "
            "the geometry kernels handle"
        )
    return None


def _first_bad(value: Any, bound: float) -> float | None:
    """The first float in ``value`` (a number or nested tuples) not finite or beyond
    ``bound`` in magnitude."""
    stack = [value]
    while stack:
        v = stack.pop()
        if type(v) is float:
            if not (math.isfinite(v) and abs(v) <= bound):
                return v
        elif type(v) is tuple:
            stack.extend(reversed(v))
    return None
