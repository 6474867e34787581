"""OpenSCAD 2021.01's transforms: its degree trigonometry (exact at multiples of 30 and
45 degrees, as ``degree_trig.cc``) and the 4x4 matrices of ``translate``, ``scale``,
``rotate``, ``mirror`` (row-major, world = M . local)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from geometry.openscad import csg

# ---- degree trigonometry (OpenSCAD 2021.01 degree_trig.cc) --------------------------

_SQRT1_2 = 0.70710678118654752440
_SQRT3_4 = 0.86602540378443864676
_SQRT3 = math.sqrt(3.0)


def _normalize_degrees(x: float) -> float:
    if 0.0 <= x < 360.0:
        return x
    if -360.0 <= x < 360.0:
        return x + 360.0
    x = math.fmod(x, 360.0)
    return x + 360.0 if x < 0.0 else x


def sin_degrees(x: float) -> float:
    """sin of x degrees, exact at multiples of 30 and 45 degrees (as OpenSCAD)."""
    if not math.isfinite(x):
        return math.nan
    x = _normalize_degrees(x)
    oppose = x >= 180.0
    if oppose:
        x -= 180.0
    if x > 90.0:
        x = 180.0 - x
    if x < 45.0:
        x = 0.5 if x == 30.0 else math.sin(math.radians(x))
    elif x == 45.0:
        x = _SQRT1_2
    elif x == 60.0:
        x = _SQRT3_4
    else:
        x = math.cos(math.radians(90.0 - x))
    return -x if oppose else x


def cos_degrees(x: float) -> float:
    """cos of x degrees, exact at multiples of 30 and 45 degrees (as OpenSCAD)."""
    if not math.isfinite(x):
        return math.nan
    x = _normalize_degrees(x)
    oppose = x >= 180.0
    if oppose:
        x -= 180.0
    if x > 90.0:
        x = 180.0 - x
        oppose = not oppose
    if x > 45.0:
        x = 0.5 if x == 60.0 else math.sin(math.radians(90.0 - x))
    elif x == 45.0:
        x = _SQRT1_2
    elif x == 30.0:
        x = _SQRT3_4
    else:
        x = math.cos(math.radians(x))
    return -x if oppose else x


def tan_degrees(x: float) -> float:
    """tan of x degrees, exact at multiples of 30 and 45 degrees (±inf at 90 and 270)."""
    if not math.isfinite(x):
        return math.nan
    x = _normalize_degrees(x)
    from_270 = x == 270.0
    if x >= 180.0:
        x -= 180.0  # period 180
    sign = 1.0
    if x > 90.0:
        x, sign = 180.0 - x, -1.0
    if from_270:
        return -math.inf
    special = {0.0: 0.0, 30.0: _SQRT3 / 3.0, 45.0: 1.0, 60.0: _SQRT3, 90.0: math.inf}
    y = special.get(x)
    return sign * (math.tan(math.radians(x)) if y is None else y)


# ---- matrices ------------------------------------------------------------------------

IDENTITY: csg.Matrix4 = (
    (1.0, 0.0, 0.0, 0.0),
    (0.0, 1.0, 0.0, 0.0),
    (0.0, 0.0, 1.0, 0.0),
    (0.0, 0.0, 0.0, 1.0),
)


def _matrix_from_3x3(m: Sequence[Sequence[float]]) -> csg.Matrix4:
    return tuple((float(m[i][0]), float(m[i][1]), float(m[i][2]), 0.0) for i in range(3)) + (
        (0.0, 0.0, 0.0, 1.0),
    )


def translation_matrix(x: float, y: float, z: float) -> csg.Matrix4:
    """4x4 translation."""
    return ((1.0, 0.0, 0.0, x), (0.0, 1.0, 0.0, y), (0.0, 0.0, 1.0, z), (0.0, 0.0, 0.0, 1.0))


def scale_matrix(x: float, y: float, z: float) -> csg.Matrix4:
    """4x4 scale."""
    return ((x, 0.0, 0.0, 0.0), (0.0, y, 0.0, 0.0), (0.0, 0.0, z, 0.0), (0.0, 0.0, 0.0, 1.0))


def euler_matrix(angles: Sequence[float]) -> csg.Matrix4:
    """``rotate([ax, ay, az])`` = Rz·Ry·Rx, built as OpenSCAD 2021.01 does."""
    sx, sy, sz, cx, cy, cz = 0.0, 0.0, 0.0, 1.0, 1.0, 1.0
    if len(angles) >= 3:
        sz, cz = sin_degrees(angles[2]), cos_degrees(angles[2])
    if len(angles) >= 2:
        sy, cy = sin_degrees(angles[1]), cos_degrees(angles[1])
    if len(angles) >= 1:
        sx, cx = sin_degrees(angles[0]), cos_degrees(angles[0])
    return _matrix_from_3x3(
        (
            (cy * cz, cz * sx * sy - cx * sz, cx * cz * sy + sx * sz),
            (cy * sz, cx * cz + sx * sy * sz, -cz * sx + cx * sy * sz),
            (-sy, cy * sx, cx * cy),
        )
    )


def _rescaled(x: float, y: float, z: float) -> tuple[float, float, float]:
    """(x, y, z) divided by its largest magnitude when squaring it would overflow or
    underflow (a direction of any finite size); unchanged otherwise, for OpenSCAD's
    exact rounding."""
    k = max(abs(x), abs(y), abs(z))
    if 1e-150 < k < 1e150 or k == 0.0 or not math.isfinite(k):
        return x, y, z
    return x / k, y / k, z / k


def axis_angle_matrix(a: float, axis: Sequence[float]) -> csg.Matrix4:
    """``rotate(a, v)``: a degrees about axis v (OpenSCAD's ``angle_axis_degrees``)."""
    x, y, z = _rescaled(*(float(c) for c in axis))
    n2 = x * x + y * y + z * z
    if n2 <= 0:
        return IDENTITY
    n = math.sqrt(n2)
    x, y, z = x / n, y / n, z / n
    s, c = sin_degrees(a), cos_degrees(a)
    m = x * x + y * y + z * z
    k = (1 - c) / m
    cxv = (x * k, y * k, z * k)
    ax = (x, y, z)
    rows = [[cxv[i] * ax[j] + (c if i == j else 0.0) for j in range(3)] for i in range(3)]
    ks = s / math.sqrt(m)
    sxv = (x * ks, y * ks, z * ks)
    rows[0][1] -= sxv[2]
    rows[0][2] += sxv[1]
    rows[1][0] += sxv[2]
    rows[1][2] -= sxv[0]
    rows[2][0] -= sxv[1]
    rows[2][1] += sxv[0]
    return _matrix_from_3x3(rows)


def mirror_matrix(x: float, y: float, z: float) -> csg.Matrix4:
    """``mirror(v)``: reflection through the plane with normal v (OpenSCAD 2021.01)."""
    x, y, z = _rescaled(x, y, z)
    if x != 0.0 or y != 0.0 or z != 0.0:
        sn = 1.0 / math.sqrt(x * x + y * y + z * z)
        x, y, z = x * sn, y * sn, z * sn
    return (
        (1 - 2 * x * x, -2 * y * x, -2 * z * x, 0.0),
        (-2 * x * y, 1 - 2 * y * y, -2 * z * y, 0.0),
        (-2 * x * z, -2 * y * z, 1 - 2 * z * z, 0.0),
        (0.0, 0.0, 0.0, 1.0),
    )
