"""The SM-465 model as a hand-written CSG tree (what the evaluator must produce).

Independent of the OpenSCAD interpreter, so the mesh builder and the scene can be tested
on the real model's geometry on their own.
"""

from __future__ import annotations

import math

import numpy as np

from geometry.openscad import csg

GEAR = (1.0, 1.0, 1.0, 0.95)
COLLAR = (0.6, 0.6, 0.8, 0.85)
RING = (0xC4 / 255, 0xBA / 255, 0x21 / 255, 1.0)
CASE = (0.5, 0.5, 1.0, 0.45)
GRAY = (128 / 255, 128 / 255, 128 / 255, 1.0)


def fragments(r: float, fn: float = 0.0, fs: float = 2.0, fa: float = 12.0) -> int:
    """OpenSCAD's fragment count."""
    if fn > 0:
        return max(int(fn), 3)
    return int(math.ceil(max(min(360.0 / fa, r * 2 * math.pi / fs), 5)))


def matrix(m: np.ndarray) -> csg.Matrix4:
    """numpy 4x4 -> csg matrix."""
    return tuple(tuple(float(x) for x in row) for row in m)


def translate(v, *children: csg.Node) -> csg.Transform:
    """translate(v) children."""
    m = np.eye(4)
    m[:3, 3] = v
    return csg.Transform(matrix(m), children)


def rotation(a) -> np.ndarray:
    """OpenSCAD rotate([x, y, z]) = Rz.Ry.Rx as a 4x4."""
    x, y, z = (math.radians(t) for t in a)
    rx = np.array([[1, 0, 0], [0, math.cos(x), -math.sin(x)], [0, math.sin(x), math.cos(x)]])
    ry = np.array([[math.cos(y), 0, math.sin(y)], [0, 1, 0], [-math.sin(y), 0, math.cos(y)]])
    rz = np.array([[math.cos(z), -math.sin(z), 0], [math.sin(z), math.cos(z), 0], [0, 0, 1]])
    m = np.eye(4)
    m[:3, :3] = rz @ ry @ rx
    return np.round(m, 15)


def rotate(a, *children: csg.Node) -> csg.Transform:
    """rotate(a) children."""
    return csg.Transform(matrix(rotation(a)), children)


def tooth_points(n: int, radii) -> tuple[tuple[float, float], ...]:
    """Vertex i at angle 360 i / n, radius radii[i % len]."""
    pts = []
    for i in range(n):
        a = math.radians(360 * i / n)
        r = radii[i % len(radii)]
        pts.append((r * math.cos(a), r * math.sin(a)))
    return tuple(pts)


def gear(r: float, twist: float) -> csg.Node:
    prof = csg.Polygon(tooth_points(100, [0.9 * r, r, r, 0.9 * r]))
    inner = csg.Group((prof,), module="tooth_profile")
    ext = csg.LinearExtrude(height=25, children=(inner,), twist=twist)
    return csg.Group(
        (csg.Color(GEAR, (ext,)),), module="helical_gear" if twist else "straight_gear"
    )


def synchro_ring(r: float) -> csg.Node:
    prof = csg.Group(
        (csg.Polygon(tooth_points(200, [r, 0.95 * r, 0.95 * r, r])),), module="tooth_profile"
    )
    return csg.Group(
        (csg.Color(RING, (csg.LinearExtrude(height=8, children=(prof,)),)),), module="synchro_ring"
    )


def cyl(h, r1, r2=None, center=False) -> csg.Cylinder:
    r2 = r1 if r2 is None else r2
    return csg.Cylinder(h=h, r1=r1, r2=r2, fragments=fragments(max(r1, r2)), center=center)


def collar(r: float) -> csg.Node:
    body = (
        cyl(10.5, 0.9 * r, r),
        translate((0, 0, 10.5), cyl(9, 0.8 * r)),
        translate((0, 0, 19.5), cyl(10.5, r, 0.9 * r)),
    )
    return csg.Group((csg.Color(COLLAR, body),), module="collar")


def shaft(length: float = 330, r: float = 18) -> csg.Node:
    hole = 0.1 * length
    diff = csg.Boolean(
        "difference",
        (
            cyl(length, r),
            translate((0, 0, -0.01), cyl(hole, 9)),
            translate((0, 0, length + 0.01 - hole), cyl(hole, 9)),
        ),
    )
    return csg.Group((csg.Color(GRAY, (diff,)),), module="shaft")


def primary() -> csg.Node:
    parts = [shaft()]
    for z, part in [
        (20, synchro_ring(45)),
        (28, collar(60)),
        (58, synchro_ring(45)),
        (66, gear(45, 15)),
        (91, gear(53, 15)),
        (116, synchro_ring(48)),
        (124, gear(60, 0)),
        (149, collar(60)),
        (179, synchro_ring(48)),
        (187, gear(65, 15)),
    ]:
        parts.append(translate((0, 0, z), part))
    return csg.Group(tuple(parts), module="primary_shaft_assembly")


def secondary() -> csg.Node:
    parts = [shaft()]
    for z, part in [
        (38, gear(50, 15)),
        (101, gear(40, 0)),
        (134, gear(62, 15)),
        (159, gear(70, 15)),
        (275, gear(70, 15)),
    ]:
        parts.append(translate((0, 0, z), part))
    return csg.Group(tuple(parts), module="secondary_shaft_assembly")


def end_plate(x: float) -> csg.Node:
    bores = csg.Group(
        tuple(
            translate((x, 0, z), rotate((0, 90, 0), cyl(27, 40, center=True)))
            for z in (227.5, 112.5)
        ),
        module="bore_pair",
    )
    diff = csg.Boolean(
        "difference", (translate((x, 0, 150), csg.Cube((25, 210, 325), center=True)), bores)
    )
    return csg.Group((diff,), module="end_plate")


def side_plate(y: float) -> csg.Node:
    diff = csg.Boolean(
        "difference",
        (
            translate((0, y, 162.49), csg.Cube((280, 25, 300), center=True)),
            translate((-70, y, 102.49), csg.Cube((98, 30, 135), center=True)),
        ),
    )
    return csg.Group((diff,), module="side_plate")


def case() -> csg.Node:
    body = (
        csg.Cube((280, 210, 25), center=True),
        end_plate(152.49),
        end_plate(-152.49),
        side_plate(-92.5),
        side_plate(92.5),
    )
    return csg.Group((csg.Color(CASE, body),), module="case")


MAIN_PLACEMENT = translate((-85, 0, 227.5)).matrix
COUNTER_PLACEMENT = None


def assembled() -> tuple[csg.Node, ...]:
    """The top-level nodes of scad/sm465_assembled.scad."""
    return (
        translate((-85, 0, 227.5), rotate((0, 90, 0), primary())),
        translate((165, 0, 112.5), rotate((0, 90, 180), secondary())),
        case(),
    )
